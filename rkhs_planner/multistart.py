"""Multi-start: many cheap initial trajectories, optimized from the most promising one on.

A low-dimensional trajectory space makes diverse seeds cheap (the paper's discussion):
a seed is the minimum-RKHS-norm trajectory through a few random via-configurations.
Seeds are scored on a coarse grid by the workspace cost and optimized from the least to
the most penetrating; the first that passes the dense check is returned.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from .errors import PlanningInputError
from .optimizer import Planner, PlannerOptions, Run, chomp_options, project_all
from .problem import Problem
from .result import PlanResult
from .trajectory import KernelTrajectory


@dataclass(frozen=True)
class MultiStartOptions:
    """How many seeds, how they are drawn, and how the iterations are shared among them."""

    n_seeds: int = 32  # random via-point seeds besides the straight line
    via_times: tuple[float, ...] = (0.25, 0.5, 0.75)
    spread: float = 0.7  # standard deviation of via-configurations about the line (rad)
    first_quantum: int = 30  # iterations of the straight line before any other seed
    quantum: int = 15  # iterations every other seed gets in the first round
    keep: int = 4  # runs carried into each later round, lowest obstacle cost first
    run_iterations: int = 120  # at most this many iterations for any one run
    time_budget: float = 2.0  # seconds for the whole multi-start (checked between steps)
    explore_share: float = 0.5  # of the budget, for first rounds of new seeds
    score_samples: int = 24
    sampling_after: int = 2  # via-point seeds tried before the sampling planner's seed
    rng_seed: int = 0

    def __post_init__(self):
        ok = (
            self.n_seeds >= 0
            and self.spread >= 0
            and self.quantum >= 1
            and self.first_quantum >= 1
            and self.keep >= 1
            and self.run_iterations >= self.quantum
            and self.time_budget > 0
            and 0 < self.explore_share <= 1
            and self.score_samples >= 2
            and self.sampling_after >= 0
            and all(0 < t < 1 for t in self.via_times)
        )
        if not ok:
            raise PlanningInputError(f"impossible multi-start settings: {self}")


def via_point_seeds(
    planner: Planner, times: np.ndarray, configurations: np.ndarray
) -> list[KernelTrajectory]:
    """For each row of `configurations` (n, k, D), the minimum-norm kernel trajectory through
    those k configurations at `times` (k,) that starts and ends where the problem does."""
    configurations = np.asarray(configurations, dtype=float)
    n, k, D = configurations.shape
    line = planner.straight()
    t = np.concatenate([np.repeat([0.0, 1.0], D), np.repeat(times, D)])
    j = np.tile(np.arange(D), 2 + k)
    ends = np.broadcast_to(np.concatenate([line.start, line.goal]), (n, 2 * D))
    return project_all(line, t, j, np.concatenate([ends, configurations.reshape(n, -1)], axis=1))


def random_seeds(planner: Planner, options: MultiStartOptions) -> list[KernelTrajectory]:
    """Seeds through via-configurations drawn about the straight line, within limits."""
    robot = planner.problem.robot
    rng = np.random.default_rng(options.rng_seed)
    times = np.asarray(options.via_times)
    base = planner.straight()(times)
    inside = 0.02
    q = base + rng.normal(0.0, options.spread, (options.n_seeds, *base.shape))
    q = np.clip(q, robot.lower + inside, robot.upper - inside)
    return via_point_seeds(planner, times, q) if options.n_seeds else []


def approach_seeds(planner: Planner, distances=(0.06, 0.12), at: float = 0.15):
    """Seeds that leave the start and reach the goal straight along the hand's axis: via
    configurations with the hand backed off its start and goal poses, at times `at` and
    1 - `at`. Grasp-like goals with millimetres of clearance are entered this way."""
    robot, problem = planner.problem.robot, planner.problem
    seeds = []
    for d in distances:
        post = robot.retreat(problem.start, d)
        pre = robot.retreat(problem.goal, d)
        vias = [(t, q) for t, q in ((at, post), (1.0 - at, pre)) if q is not None]
        if vias:
            times = np.array([t for t, _ in vias])
            seeds += via_point_seeds(planner, times, np.stack([q for _, q in vias])[None])
        if pre is not None:
            seeds += via_point_seeds(planner, np.array([1.0 - at]), pre[None, None])
    return seeds


def seed_scores(planner: Planner, seeds: Sequence[KernelTrajectory], n: int) -> np.ndarray:
    """Total workspace cost of each seed on a coarse grid (one batched evaluation): how
    deep a seed starts in collision."""
    if not seeds:
        return np.empty(0)
    t = (np.arange(n) + 0.5) / n
    Q = np.concatenate([s(t) for s in seeds])
    costs = planner.workspace.evaluate(
        np.tile(t, len(seeds)), planner.problem.robot.joint_placements(Q)
    )
    return costs.cost.reshape(len(seeds), -1).sum(axis=1)


def plan_multistart(
    problem: Problem,
    options: PlannerOptions | None = None,
    multistart: MultiStartOptions | None = None,
    extra_seeds: Callable[[Planner], Iterable[tuple[str, KernelTrajectory]]] | None = None,
) -> PlanResult:
    """Share iterations among many seeds, first come first served, until one passes the
    dense check.

    First round: the straight line, then random via-point seeds from the least penetrating
    on (with `extra_seeds(planner)`, (kind, trajectory) pairs of paths found otherwise,
    `waypoint_seeds` or a sampling planner's, each anchored, after the first
    `sampling_after`), `quantum` iterations each, while `explore_share` of the time budget
    lasts. A seed that clears at all clears within a few iterations; one that does not is
    usually stuck in a local minimum, so later rounds continue only the `keep` runs of
    lowest obstacle cost, doubling their iterations each round, until the budget is spent.
    The extra seeds run even past the budget: they are the last resort.

    Deterministic for a given `multistart.rng_seed` (the time budget aside: a slower
    machine may stop earlier). On failure the result is the lowest-cost run's.
    """
    ms = multistart or MultiStartOptions()
    t0 = time.perf_counter()
    planner = Planner(problem, options)
    setup = planner.setup_time
    tried: list[tuple[str, Run]] = []

    def attempt(label: str, run: Run, iterations: int) -> bool:
        if not any(r is run for _, r in tried):
            tried.append((label, run))
        planner.advance(run, min(iterations, ms.run_iterations - run.nit))
        return run.status == "success"

    def spent(share: float = 1.0) -> bool:
        return time.perf_counter() - t0 > share * ms.time_budget

    done = attempt("straight", planner.start(), ms.first_quantum)
    queue: list[tuple[str, KernelTrajectory | None]] = []
    if not done and ms.n_seeds:
        seeds = approach_seeds(planner) + random_seeds(planner, ms)
        order = np.argsort(seed_scores(planner, seeds, ms.score_samples), kind="stable")
        queue = [(f"via-points #{k}", seeds[k]) for k in order]
    if extra_seeds is not None:
        at = min(ms.sampling_after, len(queue))
        queue = queue[:at] + [("sampling", None)] + queue[at:]
    for label, seed in queue:
        if done:
            break
        if label == "sampling":  # runs even past the budget: the last resort
            for kind, traj in extra_seeds(planner):  # lazily: each only if the last failed
                if attempt(kind, planner.start(traj, anchored=True), ms.quantum):
                    done = True
                    break
        elif not spent(ms.explore_share):
            done = attempt(label, planner.start(seed), ms.quantum)
    quantum = 2 * ms.quantum
    while not done and not spent():
        alive = [r for _, r in tried if r.status == "running" and r.nit < ms.run_iterations]
        if not alive:
            break
        for run in sorted(alive, key=lambda r: r.obstacle)[: ms.keep]:
            if attempt("", run, quantum) or spent():
                done = run.status == "success"
                break
        quantum *= 2

    if done:
        label, run = next((lab, r) for lab, r in tried if r.status == "success")
    else:
        label, run = min(tried, key=lambda x: (x[1].status != "running", x[1].obstacle))
    result = planner.finish(run)
    result.seeds_tried, result.seed_kind = len(tried), label
    if not result.success:
        result.message = (
            f"no seed passed the dense check ({len(tried)} tried); best: {result.message}"
        )
    result.timings["setup"] = setup
    result.planning_time = time.perf_counter() - t0
    return result


def waypoint_seeds(planner: Planner, iterations: int = 200) -> list[tuple[str, KernelTrajectory]]:
    """CHOMP's path, as a seed in this planner's kernel: the same optimizer with the waypoint
    kernel (`chomp_options`), whose covariant steps move every waypoint at once and make
    the fine corrections near a tight grasp that a Gaussian of width 0.1 cannot. Empty
    unless CHOMP's trajectory passes the dense check within `iterations`."""
    from .sampling import kernel_seed

    result = Planner(planner.problem, chomp_options(max_iterations=iterations)).optimize()
    if not result.success:
        return []
    _, q = result.trajectory.sample(64)
    return [("CHOMP path", kernel_seed(planner.problem, q, planner.kernel))]


def last_resort_seeds(planner: Planner, rrt_time: float = 2.0):
    """CHOMP's path, then RRT-Connect's (searched for up to `rrt_time` s, none if 0), as
    (kind, trajectory) seeds; a generator, so each is only computed if the one before did
    not solve. Pass as `plan_multistart(..., extra_seeds=last_resort_seeds)`."""
    from .sampling import kernel_seed, rrt_connect

    yield from waypoint_seeds(planner)
    if rrt_time > 0:
        found = rrt_connect(planner.problem, time_limit=rrt_time, checker=planner.checker)
        if found.solved:
            yield "RRT-Connect path", kernel_seed(planner.problem, found.waypoints, planner.kernel)
