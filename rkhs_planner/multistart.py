"""Multi-start: many cheap initial trajectories, optimized from the most promising one on.

A low-dimensional trajectory space makes diverse seeds cheap (the paper's discussion):
a seed is the minimum-RKHS-norm trajectory through a few random via-configurations.
Seeds are scored on a coarse grid by the workspace cost and optimized from the least to
the most penetrating; the first that passes the dense check is returned.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .errors import PlanningInputError
from .optimizer import Planner, PlannerOptions, project
from .problem import Problem
from .result import PlanResult
from .trajectory import KernelTrajectory


@dataclass(frozen=True)
class MultiStartOptions:
    """How many seeds, how they are drawn, and how long to keep trying."""

    n_seeds: int = 32  # random via-point seeds besides the straight line
    via_times: tuple[float, ...] = (0.25, 0.5, 0.75)
    spread: float = 0.7  # standard deviation of via-configurations about the line (rad)
    first_iterations: int = 60  # budget of the straight-line seed
    seed_iterations: int = 60  # budget of each further seed
    time_budget: float = 2.0  # seconds for the whole multi-start (checked between seeds)
    score_samples: int = 24
    sampling_after: int = 8  # via-point seeds tried before the sampling planner's seed
    rng_seed: int = 0

    def __post_init__(self):
        ok = (
            self.n_seeds >= 0
            and self.spread >= 0
            and self.first_iterations >= 0
            and self.seed_iterations >= 0
            and self.time_budget > 0
            and self.score_samples >= 2
            and self.sampling_after >= 0
            and all(0 < t < 1 for t in self.via_times)
        )
        if not ok:
            raise PlanningInputError(f"impossible multi-start settings: {self}")


def via_point_seed(planner: Planner, times: np.ndarray, configurations: np.ndarray):
    """The minimum-norm kernel trajectory through `configurations` (k, D) at `times` (k,)
    that starts and ends where the problem does."""
    D = planner.problem.robot.dof
    line = planner.straight()
    t = np.concatenate([np.repeat([0.0, 1.0], D), np.repeat(times, D)])
    j = np.tile(np.arange(D), 2 + len(times))
    v = np.concatenate([line.start, line.goal, np.asarray(configurations).reshape(-1)])
    return project(line, t, j, v)


def random_seeds(planner: Planner, options: MultiStartOptions) -> list[KernelTrajectory]:
    """Seeds through via-configurations drawn about the straight line, within limits."""
    robot = planner.problem.robot
    rng = np.random.default_rng(options.rng_seed)
    times = np.asarray(options.via_times)
    line = planner.straight()
    base = line(times)
    inside = 0.02
    seeds = []
    for _ in range(options.n_seeds):
        q = base + rng.normal(0.0, options.spread, base.shape)
        q = np.clip(q, robot.lower + inside, robot.upper - inside)
        seeds.append(via_point_seed(planner, times, q))
    return seeds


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
            seeds.append(via_point_seed(planner, times, np.stack([q for _, q in vias])))
        if pre is not None:
            seeds.append(via_point_seed(planner, np.array([1.0 - at]), pre[None]))
    return seeds


def seed_score(planner: Planner, traj: KernelTrajectory, n: int) -> float:
    """Total workspace cost on a coarse grid: how deep a seed starts in collision."""
    t = (np.arange(n) + 0.5) / n
    placements = planner.problem.robot.joint_placements(traj(t))
    costs = planner.workspace.evaluate(t, placements)
    return float(costs.cost.sum())


def plan_multistart(
    problem: Problem,
    options: PlannerOptions | None = None,
    multistart: MultiStartOptions | None = None,
    extra_seeds: Callable[[Planner], Sequence[KernelTrajectory]] | None = None,
) -> PlanResult:
    """Optimize the straight line, then random via-point seeds from the least penetrating
    on, with `extra_seeds(planner)` (a sampling planner's path, say) after the first
    `sampling_after` of them, until one passes the dense check or the time budget is spent
    (the extra seeds run even past the budget: they are the last resort).

    Deterministic for a given `multistart.rng_seed` (the time budget aside: a slower
    machine may stop earlier). On failure the result is the last seed's, with the count.
    """
    multistart = multistart or MultiStartOptions()
    t0 = time.perf_counter()
    planner = Planner(problem, options)
    result = planner.optimize(max_iterations=multistart.first_iterations)
    tried, kind = 1, "straight"
    queue: list[tuple[str, KernelTrajectory]] = []
    if not result.success and multistart.n_seeds:
        seeds = approach_seeds(planner) + random_seeds(planner, multistart)
        scores = [seed_score(planner, s, multistart.score_samples) for s in seeds]
        queue = [(f"via-points #{k}", seeds[k]) for k in np.argsort(scores, kind="stable")]
    at = min(multistart.sampling_after, len(queue))
    extra = [] if extra_seeds is None else [("sampling", None)]
    queue = queue[:at] + extra + queue[at:]
    for label, seed in queue:
        if result.success:
            break
        if label == "sampling":  # runs even past the budget: the last resort
            for traj in extra_seeds(planner):
                result = planner.optimize(traj, max_iterations=multistart.seed_iterations)
                tried, kind = tried + 1, "sampling-planner path"
                if result.success:
                    break
        elif time.perf_counter() - t0 <= multistart.time_budget:
            result = planner.optimize(seed, max_iterations=multistart.seed_iterations)
            tried, kind = tried + 1, label
    result.seeds_tried, result.seed_kind = tried, kind
    if not result.success:
        result.message = f"no seed passed the dense check ({tried} tried); last: {result.message}"
    result.timings["setup"] = planner.setup_time
    result.planning_time = time.perf_counter() - t0
    return result
