"""The constraints every trajectory of a run meets: its start and goal exactly, its joint
limits on a fine grid, restored after each step by minimum-RKHS-norm corrections (the
KKT solution of the paper's appendix)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..kernels.matrix import solve_gram
from ..settings import (
    ENDS_ROUNDING,
    LIMIT_BLOCKS,
    LIMIT_CHECK_SAMPLES,
    LIMIT_RAMP,
    LIMIT_ROUNDS,
)
from ..settings import LIMIT_TARGET_TOL as LIMIT_TOL
from ..trajectory import KernelTrajectory

_SURELY_INSIDE = 1e-9  # rad: rounding of the bound and of the evaluation, far above both


def project(
    traj: KernelTrajectory,
    times: np.ndarray,
    joints: np.ndarray,
    targets: np.ndarray,
    definite: bool = False,
) -> KernelTrajectory:
    """Minimum-norm correction sum_c K(., t_c) e_{j_c} mu_c with xi_{j_c}(t_c) = target_c
    (`definite`: see `correction_weights`)."""
    return project_all(traj, times, joints, np.asarray(targets)[None], definite)[0]


def project_all(
    traj: KernelTrajectory,
    times: np.ndarray,
    joints: np.ndarray,
    targets: np.ndarray,
    definite: bool = False,
) -> list[KernelTrajectory]:
    """`project` for each row of targets (n, c) at once: the constraints share one Gram
    matrix, so n corrections cost one factorization."""
    c = np.arange(times.size)
    out = []
    for m in correction_weights(traj, times, joints, targets, definite).T:
        coeffs = np.zeros((times.size, traj.dim))
        coeffs[c, joints] = m
        out.append(traj.added(times, coeffs))
    return out


def correction_weights(
    traj: KernelTrajectory,
    times: np.ndarray,
    joints: np.ndarray,
    targets: np.ndarray,
    definite: bool = False,
) -> np.ndarray:
    """The weights mu (c, n) of `project_all`'s minimum-norm corrections, one column per
    row of targets (n, c), from one least-squares solve on the constraints' Gram matrix.

    `definite`: the caller knows the Gram matrix to be positive definite (each time and
    joint constrained once), so `solve_gram` may solve it by Cholesky."""
    residual = targets - traj(times)[np.arange(times.size), joints]
    G = traj.kernel.entries(times, joints)
    if definite:
        return solve_gram(G, residual.T)
    return np.linalg.lstsq(G, residual.T, rcond=None)[0]


@dataclass(frozen=True)
class LimitTargets:
    """What `constrain` holds a problem's trajectories to, computed once: a fine grid of
    interior times, the joint targets there (the limits less the margin, ramped near a
    start or goal on its limit), how far past them a sample may lie, and the
    minimum-norm solve for the 2 D endpoint equalities (their Gram matrix is fixed); and,
    for `may_violate`, the grid cut into LIMIT_BLOCKS blocks: each block's first and last
    time, the straight line's extremes over it, and its tightest targets."""

    grid: np.ndarray  # (G,)
    hi: np.ndarray  # (G, D)
    lo: np.ndarray
    tol_hi: np.ndarray
    tol_lo: np.ndarray
    ends: np.ndarray  # (2 D, 2 D) pseudo-inverse of the endpoint Gram matrix
    block: np.ndarray  # (G,) each grid time's block
    block_first: np.ndarray  # (B,) times
    block_last: np.ndarray
    room_hi: np.ndarray  # (B, D) min over the block of hi - the line
    room_lo: np.ndarray  # (B, D) min over the block of the line - lo

    def may_violate(self, traj: KernelTrajectory) -> np.ndarray | None:
        """(G,) the grid times where traj may lie past a target, from a bound on its
        deformation over each block (`KernelTrajectory.deformation_bound`); elsewhere it is
        surely within them (by _SURELY_INSIDE rad at least), with no evaluation. None where
        there is no such bound (evaluate everywhere)."""
        bound = traj.deformation_bound(self.block_first, self.block_last)
        if bound is None:
            return None
        return _unsure(bound, self.room_hi, self.room_lo, _SURELY_INSIDE)[self.block]


@njit(cache=True)
def _unsure(bound, room_hi, room_lo, margin):
    """(B,) whether the bound (plus margin) reaches either room in some joint."""
    out = np.zeros(bound.shape[0], dtype=np.bool_)
    for b in range(bound.shape[0]):
        for d in range(bound.shape[1]):
            if bound[b, d] + margin > min(room_hi[b, d], room_lo[b, d]):
                out[b] = True
                break
    return out


def limit_targets(traj: KernelTrajectory, lower, upper, margin: float) -> LimitTargets:
    """The targets of `constrain` for trajectories with traj's start, goal and kernel."""
    grid = np.linspace(0.0, 1.0, LIMIT_CHECK_SAMPLES)[1:-1]  # the ends are equalities
    hi = upper - margin * _room(grid, upper - traj.start, upper - traj.goal, margin)
    lo = lower + margin * _room(grid, traj.start - lower, traj.goal - lower, margin)
    ends = traj.kernel.ends_inverse
    block = np.arange(grid.size) * LIMIT_BLOCKS // grid.size
    first = np.searchsorted(block, np.arange(LIMIT_BLOCKS))
    last = np.searchsorted(block, np.arange(LIMIT_BLOCKS), side="right") - 1
    line = traj.seed(grid)
    return LimitTargets(
        grid,
        hi,
        lo,
        np.maximum(0.5 * (upper - hi), LIMIT_TOL),
        np.maximum(0.5 * (lo - lower), LIMIT_TOL),
        ends,
        block,
        grid[first],
        grid[last],
        np.minimum.reduceat(hi - line, first, axis=0),
        np.minimum.reduceat(line - lo, first, axis=0),
    )


def meet_ends(traj: KernelTrajectory, ends_inverse: np.ndarray) -> KernelTrajectory:
    """traj plus the kernel terms at times 0 and 1 that make it meet its start and goal
    exactly (`ends_inverse`: its kernel's `MatrixKernel.ends_inverse`); traj itself where
    it meets them already, to within rounding (ENDS_ROUNDING), so a trajectory that does
    is left as it is."""
    ends = np.array([0.0, 1.0])
    residual = np.concatenate([traj.start, traj.goal]) - traj(ends).reshape(-1)
    if np.abs(residual).max() > ENDS_ROUNDING:
        traj = traj.added(ends, (ends_inverse @ residual).reshape(2, traj.dim))
    return traj


def constrain(traj: KernelTrajectory, targets: LimitTargets) -> KernelTrajectory:
    """Restore start and goal exactly and bring joint-limit violations back inside.

    Active set: the worst time of each run of violation per joint is held at its target
    in `targets` (`limit_targets`: the limit less the margin, less only what a start or
    goal closer to its limit leaves, growing to the full margin within LIMIT_RAMP of it)
    together with the 2 D endpoint equalities; repeated until no sample of the targets'
    grid is more than half its margin past its target, or LIMIT_ROUNDS rounds have passed.

    Each round's minimum-norm correction lies at the active times, so the trajectory is
    evaluated on the grid once: a round adds its correction's values there (grid by
    active set, not grid by support), and the corrections join the expansion at the end.
    """
    traj = meet_ends(traj, targets.ends)
    over, under, on_grid = _excursions(traj, targets)
    bad = (over > targets.tol_hi) | (under > targets.tol_lo)
    if not bad.any():
        return traj
    D, kernel = traj.dim, traj.kernel
    times = np.concatenate([[0.0, 1.0], targets.grid])  # the ends, then the grid
    on_grid = traj(targets.grid) if on_grid is None else on_grid
    Q = np.concatenate([traj(times[:2]), on_grid])
    rows = np.repeat([0, 1], D)  # the active set: rows of `times`, joints, targets
    joints = np.tile(np.arange(D), 2)
    values = np.concatenate([traj.start, traj.goal])
    weights = np.zeros(0)  # the corrections' sum, one weight per active constraint
    for _ in range(LIMIT_ROUNDS - 1):
        new_rows, new_joints, new_values = _worst_of_runs(over, under, bad, targets)
        rows = np.concatenate([rows, new_rows + 2])
        joints = np.concatenate([joints, new_joints])
        values = np.concatenate([values, new_values])
        at = times[rows]
        residual = values - Q[rows, joints]
        mu = solve_gram(kernel.entries(at, joints), residual)
        weights = np.concatenate([weights, np.zeros(mu.size - weights.size)]) + mu
        Q += kernel.apply(times, at, _on_joints(mu, joints, D))
        over, under = Q[2:] - targets.hi, targets.lo - Q[2:]
        bad = (over > targets.tol_hi) | (under > targets.tol_lo)
        if not bad.any():
            break
    return traj.added(times[rows], _on_joints(weights, joints, D))


def _on_joints(weights: np.ndarray, joints: np.ndarray, D: int) -> np.ndarray:
    """(c, D) coefficients e_{j_c} mu_c of the corrections at the active times."""
    coeffs = np.zeros((weights.size, D))
    coeffs[np.arange(weights.size), joints] = weights
    return coeffs


def _worst_of_runs(
    over: np.ndarray, under: np.ndarray, bad: np.ndarray, targets: LimitTargets
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(grid indices, joints, targets) of the worst sample of each run of violation per
    joint that has a sample past its tolerance (`bad`)."""
    viol = np.maximum(over, under)
    new_k, new_j, new_v = [], [], []
    for j in np.flatnonzero(bad.any(axis=0)):
        runs = np.flatnonzero(np.diff(np.concatenate([[0], (viol[:, j] > 0).astype(int), [0]])))
        for a, b in zip(runs[::2], runs[1::2], strict=True):
            if not bad[a:b, j].any():
                continue
            k = a + int(np.argmax(viol[a:b, j]))
            new_k.append(k)
            new_j.append(j)
            new_v.append(targets.hi[k, j] if over[k, j] > 0 else targets.lo[k, j])
    return np.asarray(new_k, dtype=int), np.asarray(new_j, dtype=int), np.asarray(new_v)


def _excursions(
    traj: KernelTrajectory, targets: LimitTargets
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(G, D) how far traj lies above hi and below lo on the grid, evaluated only where
    `may_violate` is unsure: elsewhere it is surely inside both targets, and -inf stands
    for the excursions there (no violation, no run of one); and traj on the grid where it
    was evaluated everywhere (else None)."""
    unsure = targets.may_violate(traj)
    if unsure is None or unsure.all():
        Q = traj(targets.grid)
        return Q - targets.hi, targets.lo - Q, Q
    over = np.full(targets.hi.shape, -np.inf)
    under = np.full(targets.hi.shape, -np.inf)
    if unsure.any():
        Q = traj(targets.grid[unsure])
        over[unsure], under[unsure] = Q - targets.hi[unsure], targets.lo[unsure] - Q
    return over, under, None


def _room(t: np.ndarray, start_room, goal_room, margin: float) -> np.ndarray:
    """Fraction (len(t), D) of the limit margin kept at times t: what the start and goal
    keep from their limits, growing linearly to all of it within LIMIT_RAMP of them."""
    at_start = np.asarray(start_room) / max(margin, 1e-12) + t[:, None] / LIMIT_RAMP
    at_goal = np.asarray(goal_room) / max(margin, 1e-12) + (1.0 - t[:, None]) / LIMIT_RAMP
    return np.clip(np.minimum(at_start, at_goal), 0.0, 1.0)
