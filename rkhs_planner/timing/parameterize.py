"""Time parameterization of a geometric path under joint velocity, acceleration and jerk limits.

1. The path becomes a smooth quintic spline p(s), s in [0, 1] (`spline_fit`).
2. TOPP-RA finds the time-optimal rest-to-rest scaling s(t) under the velocity and
   acceleration limits: toppra's problem, solved by the compiled pass of `reachability`
   (toppra itself where that finds no profile). Its path acceleration is bang-bang, so the
   joint jerk has impulses.
3. Jerk is bounded by a smooth re-timing: s(t) is averaged over a moving window of width w.
   That keeps s monotone, on the same path and at rest at both ends, and makes the path
   acceleration continuous with a bounded rate |s'''| <= 2 max|s''| / w.
4. What the averaging and TOPP-RA's discretization leave over the limits is removed by
   stretching time uniformly by the one factor k that brings every ratio |v|/v_max,
   |a|/a_max (these scale as 1/k and 1/k^2) and |j|/j_max (1/k^3) to at most 1 on a dense
   check grid, which holds both sides of every jerk step, then by MARGIN more.

All derivatives are exact (chain rule on the spline and the piecewise-polynomial scaling), not
finite differences. The returned grid is verified (every ratio at most 1) before it is
returned; MARGIN keeps the finite differences of its samples within the limits too. Between
samples everything is smooth, but the exact curve of a sharp-cornered polyline can peak up
to about 1e-3 above a limit between check points (see MARGIN): what a controller is sent,
the samples, stays within.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..settings import JERK_WINDOWS as WINDOWS
from ..settings import TIMING_CHECK_REFINE as CHECK_REFINE
from ..settings import TIMING_LIMIT_TOL as LIMIT_TOL
from ..settings import TIMING_MARGIN as MARGIN
from ..settings import TINY_MOTION
from ..settings import TOPPRA_MAX_ERROR as MAX_ERROR
from ..settings import TOPPRA_MAX_GRIDPOINTS as MAX_GRIDPOINTS
from .reachability import path_velocities
from .spline_fit import CALLABLE_SAMPLES, DEFAULT_MAX_DEVIATION, SplinePath, smooth_path
from .timed import TimedTrajectory, peak_ratio

DEFAULT_DT = 1e-3  # s: spacing of the returned grid, the Panda's 1 kHz control rate


def path_gridpoints(
    path: SplinePath, max_error: float = MAX_ERROR, max_step: float = 2e-3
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


def _toppra_velocities(path: SplinePath, grid, vlim, alim) -> np.ndarray:
    """toppra's own solution of the problem `reachability.path_velocities` solves (imported
    here: importing toppra costs a fresh process about 1.3 s, see `SplinePath`)."""
    import toppra.algorithm
    import toppra.constraint

    instance = toppra.algorithm.TOPPRA(
        [
            toppra.constraint.JointVelocityConstraint(vlim),
            toppra.constraint.JointAccelerationConstraint(alim),
        ],
        path,
        gridpoints=grid,
        solver_wrapper="seidel",
    )
    _, sd, _ = instance.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        raise RuntimeError(f"TOPP-RA failed: {instance.problem_data.return_code}")
    return sd


def _smoothed(scaling: _Scaling, w: float, path: SplinePath):
    """q(t) = p(S(t)) with S the average of s over [t - w, t], for t in [0, T + w]."""

    def evaluate(t: np.ndarray) -> tuple[np.ndarray, ...]:
        I1, s1, v1, a1 = scaling(t)
        I0, s0, v0, a0 = scaling(t - w)
        S = (I1 - I0) / w
        Sd, Sdd, Sddd = ((x1 - x0)[:, None] / w for x1, x0 in ((s1, s0), (v1, v0), (a1, a0)))
        p0, p1, p2, p3 = path.derivatives(S)
        v = p1 * Sd
        a = p2 * Sd**2 + p1 * Sdd
        j = p3 * Sd**3 + 3.0 * p2 * Sd * Sdd + p1 * Sddd
        return S, p0, v, a, j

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
    spline, deviation, start = smooth_path(path, max_deviation, samples)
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
    sd = path_velocities(*spline.derivatives(grid, 1, 2), grid, vlim, alim)
    if sd is None:  # toppra's own LPs decide where the compiled pass finds no profile
        sd = _toppra_velocities(spline, grid, vlim, alim)
    scaling = _Scaling.from_toppra(grid, sd)

    best = None
    w0 = 2.0 * float(np.max(alim / jlim))
    for factor in windows:
        w = factor * w0
        evaluate = _smoothed(scaling, w, spline)
        t = _check_grid(scaling, w, min(dt / CHECK_REFINE, w / 32.0))
        _, _, v, a, j = evaluate(t)
        k = max(
            1.0, peak_ratio(v, vlim), peak_ratio(a, alim) ** 0.5, peak_ratio(j, jlim) ** (1.0 / 3.0)
        )
        if best is None or k * t[-1] < best[0] * best[1]:
            best = (k, t[-1], w, evaluate)
    k, end, w, evaluate = best
    k *= 1.0 + MARGIN  # the peaks between check points and samples stay below the limits
    for _ in range(5):  # the output grid may still see a peak the check grid missed
        final = _stretched(evaluate, k)
        times = _uniform(k * end, dt)
        s, q, v, a, j = final(times)
        timed = TimedTrajectory(
            times, q, v, a, j, s, vlim, alim, jlim, deviation, scaling.duration, w, k, final
        )
        ratios = timed.peak_ratios()
        if max(ratios) <= 1.0:
            return timed
        v_r, a_r, j_r = ratios
        k *= max(v_r, a_r**0.5, j_r ** (1.0 / 3.0)) * (1.0 + LIMIT_TOL)
    raise RuntimeError(f"time parameterization exceeds a limit: {ratios}")
