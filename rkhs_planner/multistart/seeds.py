"""The multi-start's own seeds: minimum-norm trajectories through random via-configurations,
scored on a coarse grid and ordered by score and excess length."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from ..optimizer import Planner, correction_weights
from ..settings import VIA_INSIDE
from ..trajectory import KernelTrajectory
from .options import MultiStartOptions


@dataclass(frozen=True)
class SeedFamily(Sequence[KernelTrajectory]):
    """Seeds that share the straight line and their support times and differ only in their
    coefficients (n, U, D): each seed is made when asked for, and `values` evaluates them
    all in one kernel product (scoring tens of seeds one by one cost more than optimizing
    the one that wins). With `lead`, member 0 is the line itself (zero coefficients)."""

    line: KernelTrajectory
    times: np.ndarray  # (U,) support times shared by every seed
    coeffs: np.ndarray  # (n, U, D)
    lead: bool = False

    def __len__(self) -> int:
        return len(self.coeffs)

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self)))]
        if not -len(self) <= k < len(self):
            raise IndexError(k)
        k %= len(self)
        if self.lead and k == 0:
            return self.line
        line = self.line
        return KernelTrajectory(line.start, line.goal, line.kernel, self.times, self.coeffs[k])

    def led(self, line: KernelTrajectory) -> SeedFamily:
        """The family with `line` (its own straight line) as member 0."""
        zero = np.zeros((1, *self.coeffs.shape[1:]))
        return SeedFamily(line, self.times, np.concatenate([zero, self.coeffs]), lead=True)

    def values(self, t: np.ndarray) -> np.ndarray:
        """Every seed's configurations at times t, (n, len(t), D)."""
        t = np.asarray(t, dtype=float)
        n, U, D = self.coeffs.shape
        out = np.broadcast_to(self.line(t), (n, t.size, D)).copy()
        if U and n:
            A = self.coeffs.transpose(1, 0, 2).reshape(U, n * D)
            for k, B in self.line.kernel.terms:
                f = k.apply(t, self.times, A).reshape(t.size, n, D) @ B
                out += f.transpose(1, 0, 2)
        return out


def via_point_seeds(planner: Planner, times: np.ndarray, configurations: np.ndarray) -> SeedFamily:
    """For each row of `configurations` (n, k, D), the minimum-norm kernel trajectory through
    those k configurations at `times` (k,) that starts and ends where the problem does
    (`project_all`'s weights, one solve for all, kept as one `SeedFamily`)."""
    configurations = np.asarray(configurations, dtype=float)
    n, k, D = configurations.shape
    line = planner.straight()
    t = np.concatenate([np.repeat([0.0, 1.0], D), np.repeat(times, D)])
    j = np.tile(np.arange(D), 2 + k)
    ends = np.broadcast_to(np.concatenate([line.start, line.goal]), (n, 2 * D))
    targets = np.concatenate([ends, configurations.reshape(n, k * D)], axis=1)
    mu = correction_weights(line, t, j, targets, definite=True)  # the ends and the via times
    support, row = np.unique(t, return_inverse=True)
    coeffs = np.zeros((n, support.size, D))
    coeffs[:, row, j] = mu.T  # each (time, joint) constrained once
    return SeedFamily(line, support, coeffs)


def random_seeds(planner: Planner, options: MultiStartOptions) -> SeedFamily:
    """Seeds through random via-configurations, within limits: `n_seeds` drawn about the
    straight line independently at each via time, then `n_bends` that bend the whole line
    one way, offset delta sin(pi t) with delta ~ N(0, s^2) for s in `bend_spreads`. A bend
    leaves the line smoothly, so its length grows with its size: small bends are the
    shortest seeds that clear an obstacle."""
    robot = planner.problem.robot
    rng = np.random.default_rng(options.rng_seed)
    times = np.asarray(options.via_times)
    base = planner.straight()(times)
    free = base + rng.normal(0.0, options.spread, (options.n_seeds, *base.shape))
    size = np.resize(
        np.repeat(options.bend_spreads, -(-options.n_bends // len(options.bend_spreads))),
        options.n_bends,
    )
    delta = rng.normal(0.0, 1.0, (options.n_bends, 1, base.shape[1])) * size[:, None, None]
    bent = base + delta * np.sin(np.pi * times)[:, None]
    q = np.clip(np.concatenate([free, bent]), robot.lower + VIA_INSIDE, robot.upper - VIA_INSIDE)
    return via_point_seeds(planner, times, q.reshape(-1, *base.shape))


def seed_scores(planner: Planner, Q: np.ndarray) -> np.ndarray:
    """Total workspace cost of each seed from its configurations Q (seeds, n, D) at n
    uniform times on [0, 1] (one batched evaluation): how deep a seed starts in
    collision."""
    k, n, D = Q.shape
    if not k:
        return np.empty(0)
    t = np.tile(np.linspace(0.0, 1.0, n), k)
    costs = planner.workspace.evaluate(t, planner.problem.robot.joint_placements(Q.reshape(-1, D)))
    return costs.cost.reshape(k, -1).sum(axis=1)


def seed_order(
    planner: Planner, seeds: Sequence[KernelTrajectory], options: MultiStartOptions
) -> Iterator[tuple[int, float]]:
    """(index, key) of `seeds` by key = score + length_weight * (length / line length - 1),
    lowest first: the least penetrating, and of those nearly as clear the shortest, whose
    optimized paths stay short. Scores are computed lazily, `score_batch` seeds at a
    time: a seed's length alone bounds its key from below, so seeds far longer than a
    clear one are never scored unless the clear ones fail."""
    t = np.linspace(0.0, 1.0, options.score_samples)
    # (seeds, samples, D), for lengths and scores
    Q = seeds.values(t) if isinstance(seeds, SeedFamily) else np.stack([s(t) for s in seeds])
    bound = _length_keys(planner, Q, options)
    key = np.full(len(seeds), np.inf)
    unscored = list(np.argsort(bound, kind="stable"))
    ready: list[int] = []
    while ready or unscored:
        if unscored and (not ready or bound[unscored[0]] < key[ready[0]]):
            batch, unscored = unscored[: options.score_batch], unscored[options.score_batch :]
            key[batch] = bound[batch] + seed_scores(planner, Q[batch])
            ready = sorted(ready + batch, key=lambda k: (key[k], k))
            continue
        k = ready.pop(0)
        yield k, float(key[k])


def _length_keys(planner: Planner, Q: np.ndarray, options: MultiStartOptions) -> np.ndarray:
    """The length part of each seed's key from its configurations Q (seeds, n, D):
    length_weight times its relative excess length over the line, a lower bound on its
    key."""
    length = np.linalg.norm(np.diff(Q, axis=1), axis=2).sum(axis=1)
    line = max(float(np.linalg.norm(planner.problem.goal - planner.problem.start)), 1e-9)
    return options.length_weight * np.maximum(length / line - 1.0, 0.0)


def clear_line_key(
    planner: Planner, line: KernelTrajectory, options: MultiStartOptions
) -> float | None:
    """The straight line's key in `seed_order` where its score is 0 (no penetration on the
    score grid), else None. A clear line leads the order: its key is then its length part
    alone, the least there is (every other seed is longer), and its index 0 wins ties."""
    Q = line(np.linspace(0.0, 1.0, options.score_samples))[None]
    if seed_scores(planner, Q)[0] != 0.0:
        return None
    return float(_length_keys(planner, Q, options)[0])
