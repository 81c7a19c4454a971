"""TOPP-RA's time-optimal path velocities under joint velocity and acceleration limits, as
one compiled pass.

The problem is toppra's own (Pham and Pham, 2018) for `JointVelocityConstraint` and
`JointAccelerationConstraint` on a grid s_0 < ... < s_N: x_i = s'(s_i)^2, u_i the path
acceleration on [s_i, s_{i+1}], x_{i+1} = x_i + 2 ds_i u_i. Stage i bounds x_i by the
velocity limits at s_i and the joint accelerations p' u + p'' x at s_i and (toppra's
interpolation scheme) at s_{i+1}. A backward pass finds the controllable sets K_i of x_i
(the range from which rest at s_N can still be reached); a forward pass from rest takes the
largest u that keeps x_{i+1} in K_{i+1}. toppra does both in Python, with a small LP per
stage through its solver wrapper: about 30 microseconds a grid point here, which made
TOPP-RA most of a timing's cost. Each stage's LP has two unknowns, so here it is solved
compiled: every constraint bounds u by a line in x, and the stage's extent in x is where
the least upper line stays above the greatest lower one, found by Newton steps on their
gap (concave, so the steps approach its roots from one side) in O(m) each. Eliminating u
from every pair of constraints (Fourier-Motzkin, O(m^2)), as this did before, gave the same
x to 9e-14 (relative) on 1360 inputs of a plan's refinement and timing (every 7th sample
problem), and took 105 against 36 microseconds for a refinement's 100-point proxy, 587
against 253 for a timing's grid, one warm process. The result agrees with toppra's
(tests/test_timing.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit

# relative slack by which a stage may miss its constraints and still count as feasible:
# float round-off of the elimination, far below the timing's own resolution (its final
# stretch restores every limit on the output grid exactly)
_SLACK = 1e-9


def path_velocities(
    dp: np.ndarray, ddp: np.ndarray, grid: np.ndarray, velocity_limit, acceleration_limit=None
) -> np.ndarray | None:
    """s'(s_i) (N+1,) of the time-optimal rest-to-rest motion along the grid, given the
    path's first and second derivatives there (N+1, D), under the velocity and (None:
    none) acceleration limits; None if the path is not controllable (no stage admits a
    motion that can still stop at the end)."""
    vlim = np.asarray(velocity_limit, dtype=float)
    alim = np.full(vlim.shape, np.inf) if acceleration_limit is None else acceleration_limit
    alim = np.asarray(alim, dtype=float)
    dp, ddp = np.ascontiguousarray(dp, float), np.ascontiguousarray(ddp, float)
    x = _reachability(dp, ddp, np.ascontiguousarray(grid, float), vlim, alim)
    if not np.all(np.isfinite(x)):
        return None
    return np.sqrt(np.maximum(x, 0.0))


@njit(cache=True)
def _stage(dp, ddp, i, ds, alim, alpha, beta, gamma):
    """Fill the constraints alpha u + beta x <= gamma of stage i; their count."""
    D = alim.size
    m = 0
    for j in range(D):  # acceleration at s_i
        for sign in (1.0, -1.0):
            alpha[m] = sign * dp[i, j]
            beta[m] = sign * ddp[i, j]
            gamma[m] = alim[j]
            m += 1
    for j in range(D):  # at s_{i+1}, with x_{i+1} = x + 2 ds u
        a = dp[i + 1, j] + 2.0 * ds * ddp[i + 1, j]
        for sign in (1.0, -1.0):
            alpha[m] = sign * a
            beta[m] = sign * ddp[i + 1, j]
            gamma[m] = alim[j]
            m += 1
    return m


@njit(cache=True)
def _gap(lines, n_up, n, x):
    """At x, the least upper bound on u minus the greatest lower bound, h(x) (u exists iff
    h(x) >= 0), and the slope of h there (a supergradient: h is concave, a minimum of lines
    minus a maximum of lines). `lines` (2, m): each bound's intercept and slope in x, the
    n_up upper bounds first, then the lower ones up to n."""
    up, up_slope, dn, dn_slope = np.inf, 0.0, -np.inf, 0.0
    p, q = lines[0], lines[1]
    for k in range(n_up):
        value = p[k] + q[k] * x
        if value < up:
            up, up_slope = value, q[k]
    for k in range(n_up, n):
        value = p[k] + q[k] * x
        if value > dn:
            dn, dn_slope = value, q[k]
    return up - dn, up_slope - dn_slope


@njit(cache=True)
def _x_range(alpha, beta, gamma, m, lo, hi, lines):
    """[min x, max x] of {(u, x): alpha u + beta x <= gamma, lo <= x <= hi}; NaNs if empty.
    A constraint without u bounds x alone. Each other bounds u by a line in x (from above
    where alpha > 0, from below where alpha < 0), and x is feasible where the gap h(x)
    between the least upper and the greatest lower line (`_gap`, concave) is at least 0:
    the largest such x is found by Newton steps on h from hi leftwards (each lands at or
    right of the root, h lying below its tangents), the smallest from lo rightwards; a few
    steps of O(m) each, where eliminating u pair by pair takes O(m^2). `lines`: (2, m)
    scratch."""
    n_up = 0
    for k in range(m):  # the upper bounds on u first
        a = alpha[k]
        if a > 1e-14 * (abs(a) + abs(beta[k]) + abs(gamma[k])):
            lines[0, n_up], lines[1, n_up] = gamma[k] / a, -beta[k] / a
            n_up += 1
    n = n_up
    for k in range(m):
        a, b, g = alpha[k], beta[k], gamma[k]
        scale = abs(a) + abs(b) + abs(g)
        if a < -1e-14 * scale:
            lines[0, n], lines[1, n] = g / a, -b / a
            n += 1
        elif abs(a) <= 1e-14 * scale:  # no u: a bound on x alone
            if b > 0.0:
                hi = min(hi, g / b)
            elif b < 0.0:
                lo = max(lo, g / b)
            elif g < -_SLACK * scale:
                return np.nan, np.nan
    if lo > hi:
        if lo - hi > _SLACK * max(1.0, abs(hi)):
            return np.nan, np.nan
        hi = lo
    top = _root(lines, n_up, n, hi, lo, -1.0)
    if top != top:
        return np.nan, np.nan
    bottom = _root(lines, n_up, n, lo, top, 1.0)
    return (top if bottom != bottom else bottom), top


@njit(cache=True)
def _root(lines, n_up, n, x, stop, direction):
    """From x towards `stop` (direction -1: leftwards, +1: rightwards), the first x where
    the gap h is at least 0 (within rounding), by Newton steps; NaN if none before stop."""
    for _ in range(64):
        h, slope = _gap(lines, n_up, n, x)
        if h >= -_SLACK * (1.0 + abs(x)):
            return x
        if slope * direction <= 0.0:  # h only falls further that way
            return np.nan
        step = x - h / slope
        if (step - stop) * direction > 0.0:
            if (step - stop) * direction > _SLACK * (1.0 + abs(stop)):
                return np.nan
            step = stop
        if step == x:
            return np.nan
        x = step
    return np.nan


@njit(cache=True)
def _reachability(dp, ddp, grid, vlim, alim):
    n = grid.size - 1
    D = vlim.size
    xmax = np.empty(n + 1)
    for i in range(n + 1):
        top = np.inf
        for j in range(D):
            if dp[i, j] != 0.0:
                top = min(top, (vlim[j] / dp[i, j]) ** 2)
        xmax[i] = top
    m_max = 4 * D + 2
    alpha, beta, gamma = np.empty(m_max), np.empty(m_max), np.empty(m_max)
    lines = np.empty((2, m_max))
    K = np.zeros((n + 1, 2))  # rest at the end: K_N = [0, 0]
    x = np.full(n + 1, np.nan)
    for i in range(n - 1, -1, -1):
        ds = grid[i + 1] - grid[i]
        m = _stage(dp, ddp, i, ds, alim, alpha, beta, gamma)
        # K_{i+1}: lo <= x + 2 ds u <= hi
        alpha[m], beta[m], gamma[m] = 2.0 * ds, 1.0, K[i + 1, 1]
        alpha[m + 1], beta[m + 1], gamma[m + 1] = -2.0 * ds, -1.0, -K[i + 1, 0]
        lo, hi = _x_range(alpha, beta, gamma, m + 2, 0.0, xmax[i], lines)
        if not (lo == lo and hi == hi):
            return x
        K[i, 0], K[i, 1] = max(lo, 0.0), hi
    if K[0, 0] > _SLACK:  # rest at the start is not controllable
        return x
    x[0] = 0.0
    for i in range(n):
        ds = grid[i + 1] - grid[i]
        m = _stage(dp, ddp, i, ds, alim, alpha, beta, gamma)
        lo_u, hi_u = -np.inf, np.inf
        for k in range(m):
            if alpha[k] > 0.0:
                hi_u = min(hi_u, (gamma[k] - beta[k] * x[i]) / alpha[k])
            elif alpha[k] < 0.0:
                lo_u = max(lo_u, (gamma[k] - beta[k] * x[i]) / alpha[k])
        hi_u = min(hi_u, (K[i + 1, 1] - x[i]) / (2.0 * ds))
        lo_u = max(lo_u, (K[i + 1, 0] - x[i]) / (2.0 * ds))
        u = hi_u if hi_u >= lo_u else lo_u  # round-off: stay controllable
        x[i + 1] = min(max(x[i] + 2.0 * ds * u, K[i + 1, 0]), K[i + 1, 1])
    return x


def rest_to_rest_duration(grid: np.ndarray, sd: np.ndarray) -> float:
    """Seconds along the grid at path velocities sd, each segment at constant path
    acceleration; inf where the motion stops inside the path."""
    vsum = sd[1:] + sd[:-1]
    if np.any(vsum <= 0.0):
        return float("inf")
    return float(np.sum(2.0 * np.diff(grid) / vsum))
