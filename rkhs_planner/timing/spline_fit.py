"""The geometric path as a smooth quintic spline p(s), s in [0, 1], for TOPP-RA.

A callable path (a KernelTrajectory) is sampled by position only and fitted by least squares
with its ends held: a smooth path is reproduced to ~1e-8 rad, a kinked one (CHOMP's
piecewise-linear paths) is low-passed on the fewest knots that keep within `max_deviation`
of it. Waypoints (a sampling planner's polyline) become the control polygon of a B-spline
after densifying: straight stretches are followed exactly, corners cut within
`max_deviation`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numba import njit
from scipy.interpolate import BSpline
from scipy.linalg import solveh_banded

from ..settings import CALLABLE_SAMPLES, DEFAULT_MAX_DEVIATION, FIT_FLOOR
from ..settings import FIT_MIN_INTERVALS as MIN_INTERVALS
from ..settings import FIT_SMOOTH_GAIN as SMOOTH_GAIN

DEGREE = 5  # quintic splines: p''' is continuous, so jerk is smooth between its steps


class SplinePath:
    """A vector-valued scipy BSpline on [0, 1] as a toppra geometric path, with its third
    derivative too.

    It keeps toppra's geometric-path protocol (`AbstractGeometricPath`: a call with an
    order, `dof`, `path_interval`, `waypoints`, `eval`, `evald`, `evaldd`) without deriving
    from it: importing toppra imports matplotlib's pyplot, about 1.3 s of every fresh
    process, and toppra itself runs only where the compiled pass finds no profile.

    It is evaluated from its Taylor coefficients on each knot interval (`_taylor`,
    compiled), every derivative asked for in one pass (`derivatives`): the timing evaluates
    the path and its first three derivatives at the same thousands of path positions for
    each averaging window, which were four B-spline evaluations."""

    waypoints = None  # toppra's protocol: not a waypoint path

    def __init__(self, spline: BSpline):
        self.spline = spline  # scipy's B-spline it was built from
        breaks = np.unique(spline.t)
        k = spline.k
        taylor = np.stack([spline(breaks[:-1], nu=j) / math.factorial(j) for j in range(k + 1)])
        # derivative m's coefficient of h^(j - m) on each interval: taylor[j] j! / (j - m)!
        falling = np.array([[math.perm(j, m) for j in range(k + 1)] for m in range(4)], float)
        self._breaks = breaks
        self._coef = np.ascontiguousarray(falling[:, :, None, None] * taylor[None])

    def derivatives(self, path_positions, first: int = 0, last: int = 3) -> np.ndarray:
        """(last - first + 1, n, dof): the path's derivatives of orders first..last (0: the
        positions; at most 3) at n positions."""
        s = np.clip(np.asarray(path_positions, dtype=float).reshape(-1), 0.0, 1.0)
        return _taylor(self._breaks, self._coef, s, first, last)

    def __call__(self, path_positions, order: int = 0) -> np.ndarray:
        s = np.asarray(path_positions, dtype=float)
        return self.derivatives(s, order, order)[0].reshape(s.shape + (self.dof,))

    def eval(self, path_positions) -> np.ndarray:
        """Positions p(s) (toppra's protocol)."""
        return self(path_positions, 0)

    def evald(self, path_positions) -> np.ndarray:
        """First derivatives p'(s) (toppra's protocol)."""
        return self(path_positions, 1)

    def evaldd(self, path_positions) -> np.ndarray:
        """Second derivatives p''(s) (toppra's protocol)."""
        return self(path_positions, 2)

    @property
    def dof(self) -> int:
        """Number of joints."""
        return int(self._coef.shape[3])

    @property
    def path_interval(self) -> np.ndarray:
        """The path parameter's range, [0, 1]."""
        return np.array([0.0, 1.0])

    @property
    def knots(self) -> np.ndarray:
        """Distinct breakpoints of the spline."""
        return self._breaks


@njit(cache=True)
def _taylor(breaks, coef, s, first, last):
    """Derivatives first..last (last <= 3) at positions s of the piecewise polynomial whose
    derivative m on interval i (from breaks[i], right-continuous, the last one closed) is
    sum_j coef[m, j, i] h^(j - m), h = s - breaks[i]."""
    n_coef, n_int, dof = coef.shape[1], coef.shape[2], coef.shape[3]
    out = np.empty((last - first + 1, s.size, dof))
    for q in range(s.size):
        i = min(max(np.searchsorted(breaks, s[q], side="right") - 1, 0), n_int - 1)
        h = s[q] - breaks[i]
        for m in range(first, last + 1):
            for d in range(dof):
                acc = coef[m, n_coef - 1, i, d]
                for j in range(n_coef - 2, m - 1, -1):  # Horner in h
                    acc = acc * h + coef[m, j, i, d]
                out[m - first, q, d] = acc
    return out


def _clamped_knots(intervals: int) -> np.ndarray:
    return np.concatenate([np.zeros(DEGREE), np.linspace(0.0, 1.0, intervals + 1), np.ones(DEGREE)])


def fit_callable(
    path: Callable, max_deviation: float = DEFAULT_MAX_DEVIATION, samples: int = CALLABLE_SAMPLES
) -> tuple[SplinePath, float]:
    """A quintic spline close to path(s) on [0, 1], and its largest error |spline(s) - path(s)|.

    Least squares on `samples` positions with the end control points held at path(0) and
    path(1) (so start and goal are met exactly), on 8, 16, 32, ... uniform knot intervals,
    the error checked at the samples and at their midpoints. While each doubling cuts the
    error by SMOOTH_GAIN or more, the path is smooth at that scale and is resolved on, down
    to FIT_FLOOR, at no cost in curvature. A kinked path (CHOMP's piecewise-linear one)
    converges slowly; it keeps the coarsest fit within max_deviation, a low-pass that rounds
    its kinks (or the finest tried if none is). Only positions are used.
    """
    s = np.linspace(0.0, 1.0, samples)
    mid = 0.5 * (s[1:] + s[:-1])
    Q, Q_mid = np.asarray(path(s), dtype=float), np.asarray(path(mid), dtype=float)
    prev, intervals = None, MIN_INTERVALS
    while intervals <= max(MIN_INTERVALS, (samples - 1) // 4):
        knots = _clamped_knots(intervals)
        spline = SplinePath(BSpline(knots, _held_ends_fit(knots, s, Q), DEGREE))
        err = max(
            float(np.linalg.norm(spline(s) - Q, axis=1).max()),
            float(np.linalg.norm(spline(mid) - Q_mid, axis=1).max()),
        )
        fit = (spline, err)
        if err <= FIT_FLOOR:
            return fit
        if prev is not None and err * SMOOTH_GAIN > prev[1]:  # slow: kinked at this scale
            if prev[1] <= max_deviation:
                return prev
            if err <= max_deviation:
                return fit
        prev, intervals = fit, 2 * intervals
    return prev


def _held_ends_fit(knots: np.ndarray, s: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """The control points of the degree-DEGREE B-spline on `knots` nearest Q (N, D) at s
    in least squares, the first and last held at Q[0] and Q[-1]: the normal equations,
    banded (the B-spline basis is well conditioned), built in one compiled pass
    (`_normal_equations`) and solved by banded Cholesky."""
    banded, rhs, first, last = _normal_equations(knots, s, np.ascontiguousarray(Q), DEGREE)
    rhs = rhs[1:-1] - np.outer(first[1:-1], Q[0]) - np.outer(last[1:-1], Q[-1])
    inner = solveh_banded(banded[:, 1:-1], rhs, check_finite=False)
    return np.vstack([Q[0], inner, Q[-1]])


@njit(cache=True)
def _normal_equations(knots, s, Q, p):
    """B^T B in upper banded form (p + 1, n), B^T Q (n, D), and B^T B's first and last
    columns, for the design matrix B (N, n) of the degree-p B-spline basis on `knots` at
    s: each row's p + 1 nonzero values by Cox-de Boor (The NURBS Book, A2.2)."""
    n = knots.size - p - 1
    banded, rhs = np.zeros((p + 1, n)), np.zeros((n, Q.shape[1]))
    first, last = np.zeros(n), np.zeros(n)
    values, left, right = np.empty(p + 1), np.empty(p + 1), np.empty(p + 1)
    for k in range(s.size):
        x = s[k]
        span = min(max(np.searchsorted(knots, x, side="right") - 1, p), n - 1)
        values[0] = 1.0
        for j in range(1, p + 1):
            left[j], right[j] = x - knots[span + 1 - j], knots[span + j] - x
            saved = 0.0
            for r in range(j):
                temp = values[r] / (right[r + 1] + left[j - r])
                values[r] = saved + right[r + 1] * temp
                saved = left[j - r] * temp
            values[j] = saved
        for a in range(p + 1):
            row = span - p + a
            for b in range(a, p + 1):
                col = span - p + b
                product = values[a] * values[b]
                banded[p + row - col, col] += product
                if row == 0:
                    first[col] += product
                if col == n - 1:
                    last[row] += product
            for d in range(Q.shape[1]):
                rhs[row, d] += values[a] * Q[k, d]
    return banded, rhs, first, last


def polyline_distance(points: np.ndarray, waypoints: np.ndarray) -> np.ndarray:
    """Joint-space distance of each point (n, D) from the polyline through waypoints (m, D)."""
    points = np.ascontiguousarray(np.atleast_2d(points), dtype=float)
    waypoints = np.ascontiguousarray(np.atleast_2d(waypoints), dtype=float)
    return _polyline_distance(points, waypoints)


@njit(cache=True)
def _polyline_distance(points: np.ndarray, waypoints: np.ndarray) -> np.ndarray:
    n, D = points.shape
    m = waypoints.shape[0]
    out = np.empty(n)
    for i in range(n):
        best = np.inf
        for k in range(max(m - 1, 1)):
            b = waypoints[min(k + 1, m - 1)]
            a = waypoints[k]
            L2 = 0.0
            dot = 0.0
            for j in range(D):
                ab = b[j] - a[j]
                L2 += ab * ab
                dot += (points[i, j] - a[j]) * ab
            u = min(max(dot / max(L2, 1e-300), 0.0), 1.0)
            d2 = 0.0
            for j in range(D):
                e = points[i, j] - a[j] - u * (b[j] - a[j])
                d2 += e * e
            best = min(best, d2)
        out[i] = math.sqrt(best)
    return out


def _densify(waypoints: np.ndarray, h: float) -> np.ndarray:
    """The waypoints with points inserted so that no segment is longer than h."""
    pts = [waypoints[:1]]
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
        m = max(1, int(np.ceil(np.linalg.norm(b - a) / h)))
        pts.append(a + np.outer(np.arange(1, m + 1) / m, b - a))
    return np.concatenate(pts)


def _polyline_deviation(spline: SplinePath, waypoints: np.ndarray, per_knot: int = 16) -> float:
    """Largest distance of the spline from the polyline: dense samples, then a fine search
    around the worst ones (the distance has kinks at corners, so sampling alone undershoots)."""
    u = np.linspace(0.0, 1.0, per_knot * spline.knots.size + 1)
    d = polyline_distance(spline(u), waypoints)
    du = u[1] - u[0]
    worst = u[np.argsort(d)[-16:]]
    fine = np.clip((worst[:, None] + np.linspace(-du, du, 129)[None]).ravel(), 0.0, 1.0)
    return float(max(d.max(), polyline_distance(spline(fine), waypoints).max()))


def _polyline_spline(waypoints: np.ndarray, h: float) -> tuple[SplinePath, float]:
    """The clamped quintic B-spline on the polyline densified to spacing h, and its
    largest distance from the polyline."""
    control = _densify(waypoints, h)
    spline = SplinePath(BSpline(_clamped_knots(len(control) - DEGREE), control, DEGREE))
    return spline, _polyline_deviation(spline, waypoints)


def fit_polyline(
    waypoints: np.ndarray, max_deviation: float = DEFAULT_MAX_DEVIATION
) -> tuple[SplinePath, float]:
    """A smooth path along the waypoints' polyline, and its largest distance from it.

    The polyline, densified to spacing h, is the control polygon of a clamped quintic
    B-spline, which lies in the convex hull of every six consecutive control points: it runs
    from the first waypoint to the last, follows straight stretches exactly and cuts corners
    without overshoot. The deviation grows with h, so h is the largest that keeps it within
    max_deviation (larger h: rounder corners, faster motion).
    """
    length = float(np.sum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1)))
    h_max = length / (2 * (DEGREE + 1))  # at least 12 control points
    h = h_max  # the roundest, and the cheapest to test: from there down, then back up
    best, count = None, -1
    for _ in range(40):
        spline, dev = _polyline_spline(waypoints, h)
        if dev <= max_deviation:
            if spline.knots.size == count:  # enlarging h no longer changes the control polygon
                break
            best, count = (spline, dev), spline.knots.size
            if h >= h_max or dev >= 0.9 * max_deviation:
                break
            h = min(h_max, h * 0.95 * max_deviation / max(dev, 1e-12))
        elif best is not None:  # the last enlargement overshot: keep the one before
            break
        else:
            h *= min(0.5, 0.9 * max_deviation / dev)
    if best is None:
        raise RuntimeError(f"cannot smooth the polyline within {max_deviation} rad")
    return best


def smooth_path(
    path: Callable | np.ndarray, max_deviation: float, samples: int
) -> tuple[SplinePath | None, float, np.ndarray]:
    """(spline, deviation, start): the spline is None for a path that never moves."""
    if callable(path):
        W = np.asarray(path(np.linspace(0.0, 1.0, 65)), dtype=float)
    else:
        W = np.asarray(path, dtype=float)
    if W.ndim != 2 or len(W) < 2 or not np.all(np.isfinite(W)):
        raise ValueError(f"path must give finite (N >= 2, D) positions, got shape {W.shape}")
    if np.max(np.abs(W - W[0])) <= 1e-12:
        return None, 0.0, W[0]
    if callable(path):
        return (*fit_callable(path, max_deviation, samples), W[0])
    W = W[np.concatenate([[True], np.linalg.norm(np.diff(W, axis=0), axis=1) > 1e-12])]
    return (*fit_polyline(W, max_deviation), W[0])
