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
TOPP-RA most of a timing's cost. Each stage's LP has two unknowns, so here the polygon's
extent in x is found by eliminating u from every pair of constraints (Fourier-Motzkin),
compiled; the result agrees with toppra's (tests/test_timing.py).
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
def _x_range(alpha, beta, gamma, m, lo, hi):
    """[min x, max x] of {(u, x): alpha u + beta x <= gamma, lo <= x <= hi}, u eliminated
    pair by pair: an upper bound on u (alpha > 0) and a lower one (alpha < 0) meet where
    x (alpha_l beta_k - alpha_k beta_l) >= alpha_l gamma_k - alpha_k gamma_l. NaNs if empty."""
    lower = np.empty(m, np.int64)  # the constraints that bound u from below, in order
    n_lower = 0
    for k2 in range(m):
        al = alpha[k2]
        if al < -1e-14 * (abs(al) + abs(beta[k2]) + abs(gamma[k2])):
            lower[n_lower] = k2
            n_lower += 1
    for k in range(m):
        a, b, g = alpha[k], beta[k], gamma[k]
        scale = abs(a) + abs(b) + abs(g)
        if abs(a) <= 1e-14 * scale:  # no u: a bound on x alone
            if b > 0.0:
                hi = min(hi, g / b)
            elif b < 0.0:
                lo = max(lo, g / b)
            elif g < -_SLACK * scale:
                return np.nan, np.nan
            continue
        if a < 0.0:
            continue
        for n in range(n_lower):
            k2 = lower[n]
            al = alpha[k2]
            c = al * b - a * beta[k2]
            d = al * g - a * gamma[k2]
            tol = _SLACK * (abs(al * g) + abs(a * gamma[k2]))
            if c > 0.0:
                lo = max(lo, d / c)
            elif c < 0.0:
                hi = min(hi, d / c)
            elif d > tol:
                return np.nan, np.nan
    if lo > hi:
        if lo - hi > _SLACK * max(1.0, abs(hi)):
            return np.nan, np.nan
        hi = lo
    return lo, hi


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
    K = np.zeros((n + 1, 2))  # rest at the end: K_N = [0, 0]
    x = np.full(n + 1, np.nan)
    for i in range(n - 1, -1, -1):
        ds = grid[i + 1] - grid[i]
        m = _stage(dp, ddp, i, ds, alim, alpha, beta, gamma)
        # K_{i+1}: lo <= x + 2 ds u <= hi
        alpha[m], beta[m], gamma[m] = 2.0 * ds, 1.0, K[i + 1, 1]
        alpha[m + 1], beta[m + 1], gamma[m + 1] = -2.0 * ds, -1.0, -K[i + 1, 0]
        lo, hi = _x_range(alpha, beta, gamma, m + 2, 0.0, xmax[i])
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
