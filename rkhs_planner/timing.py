"""Time parameterization of a geometric path under joint velocity, acceleration and jerk limits.

1. The path becomes a smooth quintic spline p(s), s in [0, 1]. A callable path (a
   KernelTrajectory) is sampled by position only and fitted by least squares with its ends
   held: a smooth path is reproduced to ~1e-8 rad, a kinked one (CHOMP's piecewise-linear
   paths) is low-passed on the fewest knots that keep within `max_deviation` of it.
   Waypoints (a sampling planner's polyline) become the control polygon of a B-spline after
   densifying: straight stretches are followed exactly, corners cut within `max_deviation`.
2. TOPP-RA (toppra) finds the time-optimal rest-to-rest scaling s(t) under the velocity and
   acceleration limits. Its path acceleration is bang-bang, so the joint jerk has impulses.
3. Jerk is bounded by a smooth re-timing: s(t) is averaged over a moving window of width w.
   That keeps s monotone, on the same path and at rest at both ends, and makes the path
   acceleration continuous with a bounded rate |s'''| <= 2 max|s''| / w.
4. What the averaging and TOPP-RA's discretization leave over the limits is removed by
   stretching time uniformly by the one factor k that brings every ratio |v|/v_max,
   |a|/a_max (these scale as 1/k and 1/k^2) and |j|/j_max (1/k^3) to at most 1 on a dense
   check grid, which holds both sides of every jerk step.

All derivatives are exact (chain rule on the spline and the piecewise-polynomial scaling), not
finite differences. Between check points everything is smooth, so the limits hold on the
returned grid and any finer one within LIMIT_TOL (relative); the result is verified before it
is returned.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint
from scipy.interpolate import BSpline

if TYPE_CHECKING:
    from .result import PlanResult

# Franka's documented joint limits (the velocity limits are in the URDF: robot.velocity_limit).
PANDA_ACCELERATION_LIMIT = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])  # rad/s^2
PANDA_JERK_LIMIT = np.array([7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0])  # rad/s^3

LIMIT_TOL = 1e-4  # relative: how far a peak ratio may exceed 1 (between check points)
DEFAULT_DT = 1e-3  # s: spacing of the returned grid, the Panda's 1 kHz control rate
DEFAULT_MAX_DEVIATION = 1e-3  # rad (joint-space norm) the timed path may leave the input path
CALLABLE_SAMPLES = 2001  # positions sampled from a callable path for its fit
DEGREE = 5  # quintic splines: p''' is continuous, so jerk is smooth between its steps
MIN_INTERVALS = 8  # knot intervals of the coarsest least-squares fit tried
SMOOTH_GAIN = 16.0  # error reduction per knot doubling that marks a path as smooth
FIT_FLOOR = 1e-8  # rad: a fit this close is exact enough
CHECK_REFINE = 4  # the check grid is at least this many times finer than the returned one
MAX_GRIDPOINTS = 20000  # cap on TOPP-RA's path grid
WINDOWS = (1.0, 1.25, 1.5, 2.0, 3.0)  # averaging widths tried, in units of 2 max(a/j)


class PeakRatios(NamedTuple):
    """Largest |v|/v_max, |a|/a_max and |j|/j_max over all joints and grid times."""

    velocity: float
    acceleration: float
    jerk: float


@dataclass(frozen=True)
class TimedTrajectory:
    """A trajectory in seconds on a dense uniform grid, with exact derivatives there.

    `path_parameter` is s(t), the position along the input path (for a KernelTrajectory its
    normalized time; for waypoints the spline parameter). `path_deviation` (rad) is the
    largest joint-space distance between the timed path and the input path: from the
    polyline for waypoints, from path(s) at the same s for a callable. `optimal_duration`
    is TOPP-RA's time-optimal duration under velocity and acceleration alone,
    `smoothing_window` the averaging width w and `time_scale` the uniform stretch k, so
    duration = k (optimal_duration + w). `evaluator` maps times to (s, q, v, a, j) exactly.
    """

    times: np.ndarray  # (n,) s
    positions: np.ndarray  # (n, D) rad
    velocities: np.ndarray  # (n, D) rad/s
    accelerations: np.ndarray  # (n, D) rad/s^2
    jerks: np.ndarray  # (n, D) rad/s^3
    path_parameter: np.ndarray  # (n,)
    velocity_limit: np.ndarray
    acceleration_limit: np.ndarray
    jerk_limit: np.ndarray
    path_deviation: float = 0.0
    optimal_duration: float = 0.0
    smoothing_window: float = 0.0
    time_scale: float = 1.0
    evaluator: Callable[[np.ndarray], tuple[np.ndarray, ...]] | None = field(
        default=None, repr=False, compare=False
    )

    @property
    def duration(self) -> float:
        """Motion time in seconds."""
        return float(self.times[-1])

    def peak_ratios(self) -> PeakRatios:
        """The largest |v|/v_max, |a|/a_max, |j|/j_max on the grid (each <= 1 + LIMIT_TOL)."""
        return PeakRatios(
            _peak(self.velocities, self.velocity_limit),
            _peak(self.accelerations, self.acceleration_limit),
            _peak(self.jerks, self.jerk_limit),
        )

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(s, q, v, a, j) at times t in seconds; before 0 and after the end it is at rest."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self.evaluator is not None:
            return self.evaluator(t)
        # no exact evaluator (a single state at rest, or rebuilt by hand): interpolate
        cols = (self.positions, self.velocities, self.accelerations, self.jerks)
        s = np.interp(t, self.times, self.path_parameter)
        return (s, *(_interp_rows(t, self.times, c) for c in cols))

    def sample(self, n: int = 100) -> tuple[np.ndarray, np.ndarray]:
        """n uniform times on [0, duration] and the configurations there."""
        t = np.linspace(0.0, self.duration, n)
        return t, self.evaluate(t)[1]

    def to_dict(self, n: int | None = None) -> dict:
        """JSON-ready record in seconds: the returned grid, or n uniform samples."""
        if n is None:
            t, s = self.times, self.path_parameter
            q, v, a = self.positions, self.velocities, self.accelerations
        else:
            t = np.linspace(0.0, self.duration, n)
            s, q, v, a, _ = self.evaluate(t)
        return {
            "time_unit": "s",
            "t": t.tolist(),
            "q": q.tolist(),
            "dq": v.tolist(),
            "ddq": a.tolist(),
            "s": s.tolist(),
            "motion_time_s": self.duration,
            "peak_ratios": self.peak_ratios()._asdict(),
            "limits": {
                "velocity": self.velocity_limit.tolist(),
                "acceleration": self.acceleration_limit.tolist(),
                "jerk": self.jerk_limit.tolist(),
            },
            "path_deviation_rad": self.path_deviation,
            "timing": {
                "method": "toppra (TOPP-RA), moving-average re-timing, uniform time scaling",
                "optimal_duration_s": self.optimal_duration,
                "smoothing_window_s": self.smoothing_window,
                "time_scale": self.time_scale,
            },
        }


def _peak(x: np.ndarray, limit: np.ndarray) -> float:
    return float(np.max(np.abs(x) / limit)) if x.size else 0.0


def _interp_rows(t: np.ndarray, times: np.ndarray, values: np.ndarray) -> np.ndarray:
    if len(times) == 1:
        return np.repeat(values[:1], len(t), axis=0)
    return np.stack([np.interp(t, times, values[:, d]) for d in range(values.shape[1])], axis=1)


class SplinePath(toppra.interpolator.AbstractGeometricPath):
    """A vector-valued scipy BSpline on [0, 1] as a toppra geometric path, with p''' too."""

    def __init__(self, spline: BSpline):
        self._d = [spline] + [spline.derivative(k) for k in range(1, 4)]

    def __call__(self, path_positions, order: int = 0) -> np.ndarray:
        s = np.clip(np.asarray(path_positions, dtype=float), 0.0, 1.0)
        return self._d[order](s)

    @property
    def dof(self) -> int:
        return int(self._d[0].c.shape[1])

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, 1.0])

    @property
    def knots(self) -> np.ndarray:
        """Distinct breakpoints of the spline."""
        return np.unique(self._d[0].t)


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
        B = BSpline.design_matrix(s, knots, DEGREE).tocsc()
        ends = B[:, [0, -1]] @ np.vstack([Q[0], Q[-1]])
        Bi = B[:, 1:-1]  # normal equations: the B-spline basis is well conditioned
        inner = np.linalg.solve((Bi.T @ Bi).toarray(), Bi.T @ (Q - ends))
        spline = BSpline(knots, np.vstack([Q[0], inner, Q[-1]]), DEGREE)
        err = max(
            float(np.linalg.norm(spline(s) - Q, axis=1).max()),
            float(np.linalg.norm(spline(mid) - Q_mid, axis=1).max()),
        )
        fit = (SplinePath(spline), err)
        if err <= FIT_FLOOR:
            return fit
        if prev is not None and err * SMOOTH_GAIN > prev[1]:  # slow: kinked at this scale
            if prev[1] <= max_deviation:
                return prev
            if err <= max_deviation:
                return fit
        prev, intervals = fit, 2 * intervals
    return prev


def polyline_distance(points: np.ndarray, waypoints: np.ndarray, chunk: int = 256) -> np.ndarray:
    """Joint-space distance of each point (n, D) from the polyline through waypoints (m, D)."""
    points, waypoints = np.atleast_2d(points), np.atleast_2d(waypoints)
    a, ab = waypoints[:-1], np.diff(waypoints, axis=0)
    L2 = np.maximum(np.einsum("md,md->m", ab, ab), 1e-300)
    out = np.empty(len(points))
    for i in range(0, len(points), chunk):
        p = points[i : i + chunk, None, :] - a[None]  # (c, m, D)
        u = np.clip(np.einsum("cmd,md->cm", p, ab) / L2, 0.0, 1.0)
        d = p - u[..., None] * ab[None]
        out[i : i + chunk] = np.sqrt(np.einsum("cmd,cmd->cm", d, d).min(axis=1))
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
    h = min(max_deviation, h_max)
    best, count = None, -1
    for _ in range(40):
        control = _densify(waypoints, h)
        spline = SplinePath(BSpline(_clamped_knots(len(control) - DEGREE), control, DEGREE))
        dev = _polyline_deviation(spline, waypoints)
        if dev <= max_deviation:
            if len(control) == count:  # enlarging h no longer changes the control polygon
                break
            best, count = (spline, dev), len(control)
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


def path_gridpoints(
    path: SplinePath, max_error: float = 1e-6, max_step: float = 2e-3
) -> np.ndarray:
    """TOPP-RA's grid on [0, 1]: steps at most max_step and small enough that 0.5 |p''| ds^2
    stays under max_error (toppra's own gridpoint criterion, met in one pass by
    equidistributing the point density it implies). A fine grid matters at tight corners."""
    u = np.linspace(0.0, 1.0, max(20001, 40 * path.knots.size + 1))
    curvature = np.abs(path(u, 2)).max(axis=1)
    density = np.maximum(1.0 / max_step, np.sqrt(curvature / (2.0 * max_error)))
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(u))])
    n = int(min(MAX_GRIDPOINTS, np.ceil(cum[-1])))
    grid = np.interp(np.linspace(0.0, cum[-1], n + 1), cum, u)
    grid[0], grid[-1] = 0.0, 1.0
    return grid


@dataclass(frozen=True)
class _Scaling:
    """TOPP-RA's s(t): piecewise quadratic on its grid, at rest outside [0, T]."""

    knots: np.ndarray  # (N+1,) times of the grid points
    s: np.ndarray  # (N+1,)
    sd: np.ndarray  # (N+1,)
    u: np.ndarray  # (N,) path acceleration on each segment
    integral: np.ndarray  # (N+1,) int_0^knot s dt

    @classmethod
    def from_toppra(cls, grid: np.ndarray, sd: np.ndarray) -> _Scaling:
        ds = np.diff(grid)
        vsum = sd[1:] + sd[:-1]
        if np.any(vsum <= 0.0):
            raise RuntimeError("TOPP-RA's profile stops inside the path")
        dt = 2.0 * ds / vsum
        u = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
        seg = grid[:-1] * dt + sd[:-1] * dt**2 / 2 + u * dt**3 / 6
        return cls(
            np.concatenate([[0.0], np.cumsum(dt)]),
            grid,
            sd,
            u,
            np.concatenate([[0.0], np.cumsum(seg)]),
        )

    @property
    def duration(self) -> float:
        return float(self.knots[-1])

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, ...]:
        """(int s, s, s', s'') at times t (s'' right-continuous)."""
        T = self.duration
        i = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, self.u.size - 1)
        tau = np.clip(t, 0.0, T) - self.knots[i]
        s0, v0, u = self.s[i], self.sd[i], self.u[i]
        s = s0 + v0 * tau + u * tau**2 / 2
        integral = self.integral[i] + s0 * tau + v0 * tau**2 / 2 + u * tau**3 / 6
        before, after = t < 0.0, t > T
        integral = np.where(after, self.integral[-1] + self.s[-1] * (t - T), integral)
        moving = ~before & ~after
        return (
            np.where(before, 0.0, integral),
            np.where(before, self.s[0], np.where(after, self.s[-1], s)),
            np.where(moving, v0 + u * tau, 0.0),
            np.where(moving & (t < T), u, 0.0),
        )


def _smoothed(scaling: _Scaling, w: float, path: SplinePath):
    """q(t) = p(S(t)) with S the average of s over [t - w, t], for t in [0, T + w]."""

    def evaluate(t: np.ndarray) -> tuple[np.ndarray, ...]:
        I1, s1, v1, a1 = scaling(t)
        I0, s0, v0, a0 = scaling(t - w)
        S = (I1 - I0) / w
        Sd, Sdd, Sddd = ((x1 - x0)[:, None] / w for x1, x0 in ((s1, s0), (v1, v0), (a1, a0)))
        p1, p2, p3 = path(S, 1), path(S, 2), path(S, 3)
        v = p1 * Sd
        a = p2 * Sd**2 + p1 * Sdd
        j = p3 * Sd**3 + 3.0 * p2 * Sd * Sdd + p1 * Sddd
        return S, path(S), v, a, j

    return evaluate


def _stretched(evaluate, k: float):
    """The same motion k times slower: t -> k t."""

    def stretched(t: np.ndarray) -> tuple[np.ndarray, ...]:
        S, q, v, a, j = evaluate(np.atleast_1d(np.asarray(t, dtype=float)) / k)
        return S, q, v / k, a / k**2, j / k**3

    return stretched


def _uniform(duration: float, dt: float) -> np.ndarray:
    return np.linspace(0.0, duration, max(2, int(np.ceil(duration / dt)) + 1))


def _check_grid(scaling: _Scaling, w: float, step: float) -> np.ndarray:
    """Uniform times on [0, T + w] plus both sides of every jerk step (TOPP-RA's segment
    boundaries entering and leaving the averaging window)."""
    end = scaling.duration + w
    steps = np.concatenate([scaling.knots, scaling.knots + w])
    t = np.concatenate([_uniform(end, step), steps, steps - 1e-9 * end])
    return np.unique(np.clip(t, 0.0, end))


def _check_limit(limit, dof: int, what: str) -> np.ndarray:
    limit = np.asarray(limit, dtype=float)
    if limit.shape != (dof,) or not np.all(np.isfinite(limit)) or np.any(limit <= 0.0):
        raise ValueError(f"{what} limit must be {dof} positive finite values, got {limit}")
    return limit


def _smooth_path(path, max_deviation: float, samples: int):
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


TINY_MOTION = 1e-4  # rad: start and goal this close are timed by `_minimum_jerk`


def _minimum_jerk(path, q0, q1, vlim, alim, jlim, dt: float) -> TimedTrajectory:
    """Rest to rest along the path with the minimum-jerk profile s = 10 u^3 - 15 u^4 +
    6 u^5, u = t / T: peaks are 15/8 D / T, 10 / sqrt(3) D / T^2 and 60 D / T^3 for a
    straight motion D, so T is the least that keeps each within its limit (D is tiny, so
    the path's bends are below the timing's deviation budget and the line stands in)."""
    D = np.abs(q1 - q0)
    T = max(
        float(np.max(15 / 8 * D / vlim)),
        float(np.max(np.sqrt(10 / np.sqrt(3) * D / alim))),
        float(np.max(np.cbrt(60 * D / jlim))),
        dt,
    )
    times = _uniform(T, dt)
    u = times / T
    s = u**3 * (10 - 15 * u + 6 * u**2)
    ds = u**2 * (30 - 60 * u + 30 * u**2) / T
    dds = u * (60 - 180 * u + 120 * u**2) / T**2
    ddds = (60 - 360 * u + 360 * u**2) / T**3
    delta = q1 - q0
    q = (path(s) if callable(path) else q0 + np.outer(s, delta)).astype(float)
    q[0], q[-1] = q0, q1
    v, a, j = (np.outer(x, delta) for x in (ds, dds, ddds))
    return TimedTrajectory(times, q, v, a, j, s, vlim, alim, jlim, float(D.max()), T)


def time_parameterize(
    path: Callable | np.ndarray,
    velocity_limit,
    acceleration_limit,
    jerk_limit,
    *,
    max_deviation: float = DEFAULT_MAX_DEVIATION,
    samples: int = CALLABLE_SAMPLES,
    dt: float = DEFAULT_DT,
    windows: tuple[float, ...] = WINDOWS,
) -> TimedTrajectory:
    """Time a geometric path rest to rest under per-joint velocity, acceleration, jerk limits.

    `path` is a callable on [0, 1] returning (len(s), D) positions (a KernelTrajectory; only
    positions are used), or an (N, D) array of waypoints joined by straight segments (a
    sampling planner's path). The timed path stays within `max_deviation` rad of it (the
    collision check was done on the input; see `TimedTrajectory.path_deviation`).
    `windows` are the averaging widths tried, in units of 2 max(a_max / j_max) (the time to
    swing the acceleration from -a_max to a_max at full jerk); the fastest result is kept.
    The returned grid is uniform with spacing at most `dt`.
    """
    spline, deviation, start = _smooth_path(path, max_deviation, samples)
    if deviation > max_deviation:
        warnings.warn(
            f"timed path deviates {deviation:.2e} rad from the input, over the "
            f"{max_deviation:.2e} rad budget",
            stacklevel=2,
        )
    dof = start.size
    vlim = _check_limit(velocity_limit, dof, "velocity")
    alim = _check_limit(acceleration_limit, dof, "acceleration")
    jlim = _check_limit(jerk_limit, dof, "jerk")
    if spline is None:  # nothing to move: one state, at rest
        zero = np.zeros((1, dof))
        return TimedTrajectory(
            np.zeros(1), start[None].copy(), zero, zero, zero, np.zeros(1), vlim, alim, jlim
        )
    W = np.asarray(path(np.array([0.0, 1.0])) if callable(path) else path, dtype=float)
    if np.abs(W[-1] - W[0]).max() < TINY_MOTION:  # TOPP-RA is not controllable there
        return _minimum_jerk(path, W[0], W[-1], vlim, alim, jlim, dt)

    grid = path_gridpoints(spline)
    instance = toppra.algorithm.TOPPRA(
        [
            toppra.constraint.JointVelocityConstraint(vlim),
            toppra.constraint.JointAccelerationConstraint(alim),
        ],
        spline,
        gridpoints=grid,
        solver_wrapper="seidel",
    )
    _, sd, _ = instance.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        raise RuntimeError(f"TOPP-RA failed: {instance.problem_data.return_code}")
    scaling = _Scaling.from_toppra(grid, sd)

    best = None
    w0 = 2.0 * float(np.max(alim / jlim))
    for factor in windows:
        w = factor * w0
        evaluate = _smoothed(scaling, w, spline)
        t = _check_grid(scaling, w, min(dt / CHECK_REFINE, w / 32.0))
        _, _, v, a, j = evaluate(t)
        k = max(1.0, _peak(v, vlim), _peak(a, alim) ** 0.5, _peak(j, jlim) ** (1.0 / 3.0))
        if best is None or k * t[-1] < best[0] * best[1]:
            best = (k, t[-1], w, evaluate)
    k, end, w, evaluate = best
    for _ in range(5):  # the output grid may still see a peak the check grid missed
        final = _stretched(evaluate, k)
        times = _uniform(k * end, dt)
        s, q, v, a, j = final(times)
        timed = TimedTrajectory(
            times, q, v, a, j, s, vlim, alim, jlim, deviation, scaling.duration, w, k, final
        )
        ratios = timed.peak_ratios()
        if max(ratios) <= 1.0 + LIMIT_TOL:
            return timed
        v_r, a_r, j_r = ratios
        k *= max(v_r, a_r**0.5, j_r ** (1.0 / 3.0)) * (1.0 + LIMIT_TOL)
    raise RuntimeError(f"time parameterization exceeds a limit: {ratios}")


TIMED_DEVIATIONS = (DEFAULT_MAX_DEVIATION, 2.5e-4, 6e-5)  # rad, tried in turn


@dataclass(frozen=True)
class CertifiedTiming:
    """A timed trajectory whose samples, as written (linear in between), passed the
    collision certificate and the limit check; `certificate` is that check's report and
    `result` the plan whose path was timed (the refined one or, where the plan's own path
    times shorter, the plan before refinement)."""

    timed: TimedTrajectory
    certificate: object  # validation.ValidationReport of the timed samples
    result: PlanResult | None = None


def certified_timing(problem, result: PlanResult, checker=None) -> CertifiedTiming:
    """Time a successful plan under the Panda's limits and certify what is written: the
    timed samples, as a polyline, by the same certificate as the plan. Where the timed
    path (within `max_deviation` of the planned one) is not certified, it is fitted
    closer, each of TIMED_DEVIATIONS in turn; RuntimeError if none is certified.

    A refined plan (`refine.shorten`) is timed both refined and as it was before, and the
    shorter motion is kept (the one before where the refined one does not time within
    its certificate), so refinement never lengthens the motion or loses a success."""
    from .validation import CollisionChecker

    if not result.success:
        raise RuntimeError("only a successful plan is timed")
    checker = checker or CollisionChecker(problem.robot, problem.scene)
    refinement = result.refinement
    if refinement is None or refinement.original is result.trajectory:
        return _certified_timing(problem, result, checker)
    try:
        done = _certified_timing(problem, result, checker)
    except RuntimeError:  # the refined path does not time within its certificate
        done = None
    try:
        before = _certified_timing(problem, result, checker, refinement.original)
    except RuntimeError:
        if done is None:
            raise
        return done
    if done is not None and done.timed.duration <= before.timed.duration:
        return done
    kept = dataclasses.replace(
        result,
        trajectory=refinement.original,
        validation=refinement.original_validation,
        refinement=dataclasses.replace(
            refinement, factor=1.0, proxy_duration_s=refinement.proxy_duration_before_s,
            shortcut=False,
        ),
    )  # fmt: skip
    return dataclasses.replace(before, result=kept)


def _certified_timing(problem, result: PlanResult, checker, path=None) -> CertifiedTiming:
    from .sampling import PolylineTrajectory

    path = result.trajectory if path is None else path
    ends = problem.ends(path)
    if isinstance(path, PolylineTrajectory):  # a sampling planner's path: its vertices
        path = path.coeffs
    reason = ""
    for deviation in TIMED_DEVIATIONS:
        timed = time_parameterize(
            path,
            problem.robot.velocity_limit,
            PANDA_ACCELERATION_LIMIT,
            PANDA_JERK_LIMIT,
            max_deviation=deviation,
        )
        t = timed.times / max(timed.duration, 1e-12)
        Q = timed.positions
        if len(Q) == 1:
            Q, t = np.vstack([Q, Q]), np.array([0.0, 1.0])
        report = checker.check_path(t, Q, *ends)
        if report.ok:
            return CertifiedTiming(timed, report, result)
        reason = report.reason
    raise RuntimeError(f"the timed trajectory is not certified: {reason}")


def timed_result_dict(
    result: PlanResult, timed: TimedTrajectory, n: int | None = None, certificate=None
) -> dict:
    """The plan's JSON record with the samples in seconds (time_unit "s"): the kernel's
    support times stay normalized, and "s" maps each sample back to normalized time. With
    the timed samples' `certificate` (`certified_timing`), its certified clearance."""
    out = result.to_dict()
    out.update(timed.to_dict(n))
    if certificate is not None:
        out["certified_clearance_m"] = float(certificate.certified_clearance)
        out["min_clearance_m"] = float(certificate.min_clearance)
        out["certified"] = "the timed samples as written, linear in between"
    return out


def save_timed_json(
    path: str | Path,
    result: PlanResult,
    timed: TimedTrajectory,
    n: int | None = None,
    certificate=None,
) -> None:
    """Write the timed trajectory file: the plan's record with "t" in seconds, q, dq, ddq,
    "motion_time_s", the peak ratios and the limits used."""
    record = timed_result_dict(result, timed, n, certificate)
    Path(path).write_text(json.dumps(record, indent=1))
