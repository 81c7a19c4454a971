"""Multi-start: many cheap initial trajectories, optimized from the most promising one on.

A low-dimensional trajectory space makes diverse seeds cheap (the paper's discussion):
a seed is the minimum-RKHS-norm trajectory through a few random via-configurations, or
the straight line optimized with a bolder step. Seeds are scored on a coarse grid
by the workspace cost, weighted by their excess length, and optimized from the most
promising on; paths found otherwise (an approach through a backed-off goal, CHOMP's,
RRT-Connect's) are the last resorts. The first run that passes the dense check is
returned.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, replace

import numpy as np

from .errors import PlanningInputError, check_field_types
from .optimizer import (
    Planner,
    PlannerOptions,
    Run,
    chomp_options,
    deadline_after,
    project_all,
)
from .problem import Problem
from .result import PlanResult
from .trajectory import KernelTrajectory
from .validation import CollisionChecker

RRT_TIME = 10.0  # RRT-Connect's time limit as the last resort, as when it plans alone (s)


@dataclass(frozen=True)
class MultiStartOptions:
    """How many seeds, how they are drawn, and how the iterations are shared among them.

    Provenance: every value below was set on the five tuning classes (bookshelf_small,
    bookshelf_tall, box, table_pick, table_under_pick; their problems 1-20 at first, then
    1-60) by `scripts/bench_mbm.py`; cage and bookshelf_thin were never tuned on and serve
    as the check (`docs/mbm/summary.md` reports both groups apart). None was chosen for a
    single problem: each trades the cost of a plan that succeeds early against the success
    of the hard ones, as its comment says.
    """

    # random seeds through independent via-configurations: more find more homotopies,
    # each costs one scoring sample set and, if tried, a quantum of iterations
    n_seeds: int = 16
    via_times: tuple[float, ...] = (0.25, 0.5, 0.75)  # normalized times of the via points
    spread: float = 0.7  # rad: standard deviation of the via points about the line
    # seeds bending the whole line one way, shortest first: the usual winners
    n_bends: int = 32
    bend_spreads: tuple[float, ...] = (0.2, 0.35, 0.5, 0.7)  # rad: bend sizes, split evenly
    # seed order: score (m of summed hinge cost) + this * relative excess length; 16 ranks
    # a seed 6% longer as one penetrating about 1 m-sample more (short paths stay short)
    length_weight: float = 16.0
    quantum: int = 15  # iterations a seed gets in the first round: a seed that clears at
    # all cleared within about 10 on the tuning classes; more wastes time on stuck ones
    keep: int = 4  # runs carried into later rounds, lowest obstacle cost first
    run_iterations: int = 120  # most iterations of one run: past ~100 none cleared
    # iterations of all runs together: the search's budget (deterministic, unlike a clock;
    # about 2 s of iterations at ~0.8 ms each, the old time budget)
    iteration_budget: int = 2400
    explore_share: float = 0.5  # of the budget, for first rounds of new seeds
    score_samples: int = 24  # times at which a seed's cost is scored (of [0, 1])
    score_batch: int = 12  # seeds scored at a time, as the order needs them
    # seeds tried before the last resorts: the own seeds' wins fall off after about 4
    last_resort_after: int = 4
    # ... or none if even the best seed's key is above this (m-samples of hinge cost: every
    # seed starts deep in collision, as under a table top)
    hopeless_key: float = 5.0
    # lambdas of bold straight-line runs (the default is 8): which escapes from under a
    # table varies by problem, so four are tried, the one that escaped most often first
    bold_steps: tuple[float, ...] = (1.0, 0.6, 0.8, 1.25)
    bold_quantum: int = 12  # iterations each bold run gets in the first round
    rng_seed: int = 0

    def __post_init__(self):
        check_field_types(self)
        checks = {
            "rng_seed": self.rng_seed >= 0,
            "n_seeds": self.n_seeds >= 0,
            "spread": self.spread >= 0,
            "quantum": self.quantum >= 1,
            "n_bends": self.n_bends >= 0,
            "bend_spreads": len(self.bend_spreads) >= 1 and min(self.bend_spreads) >= 0,
            "length_weight": self.length_weight >= 0,
            "score_batch": self.score_batch >= 1,
            "keep": self.keep >= 1,
            "run_iterations": self.run_iterations >= self.quantum,
            "iteration_budget": self.iteration_budget >= self.quantum,
            "explore_share": 0 < self.explore_share <= 1,
            "score_samples": self.score_samples >= 2,
            "last_resort_after": self.last_resort_after >= 0,
            "hopeless_key": self.hopeless_key >= 0,
            "bold_steps": all(np.isfinite(b) and b > 0 for b in self.bold_steps),
            "bold_quantum": self.bold_quantum >= 1,
            "via_times": all(0 < t < 1 for t in self.via_times),
        }
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            values = ", ".join(f"{k}={getattr(self, k)!r}" for k in bad)
            raise PlanningInputError(f"impossible multi-start settings: {values}")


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
    inside = 0.02
    q = np.clip(np.concatenate([free, bent]), robot.lower + inside, robot.upper - inside)
    return via_point_seeds(planner, times, q) if len(q) else []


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
    Q = np.stack([s(t) for s in seeds])  # (seeds, samples, D), for lengths and scores
    length = np.linalg.norm(np.diff(Q, axis=1), axis=2).sum(axis=1)
    line = max(float(np.linalg.norm(planner.problem.goal - planner.problem.start)), 1e-9)
    bound = options.length_weight * np.maximum(length / line - 1.0, 0.0)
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


def plan_multistart(
    problem: Problem,
    options: PlannerOptions | None = None,
    multistart: MultiStartOptions | None = None,
    extra_seeds: Callable[[Planner], Iterable[tuple[str, KernelTrajectory]]] | None = None,
    time_limit: float | None = None,
    warm_start: KernelTrajectory | None = None,
) -> PlanResult:
    """Share iterations among many seeds, first come first served, until one passes the
    dense check and its certificate.

    `warm_start`, a previous plan's trajectory (the same start and goal, the scene changed
    since), is tried first, anchored: its kernel expansion is the seed, and the norm term
    pulls towards it, not back to the line. Where nothing moved it passes as it is.

    First round: the straight line and the random via-point seeds in `seed_order` (least
    penetrating first, length-weighted), `quantum` iterations each while `explore_share`
    of the iteration budget lasts. Right after the straight line come *bold* runs of it,
    `bold_quantum` iterations each with the larger steps 1/lambda of `bold_steps`, outside
    the count of `last_resort_after`: an arm that starts deep under a table top gets out
    in a few large steps where the default step, tuned for shallow contacts, stalls; which
    step escapes varies from problem to problem, so several are tried.
    `extra_seeds(planner)`, (kind, trajectory) pairs of paths found otherwise
    (`last_resort_seeds`), each anchored, come after the first `last_resort_after` seeds.
    When even the best seed's key exceeds `hopeless_key` (every seed starts deep in
    collision), the bold runs go first of all, the one of lowest obstacle cost then
    gets a second quantum, and then come the extra seeds.

    A seed that clears at all clears within a few iterations; one that does not is usually
    stuck in a local minimum, so later rounds continue only the `keep` runs of lowest
    obstacle cost, doubling their iterations each round, until `iteration_budget`
    iterations (all runs together) are spent.

    Budgets of iterations and seeds decide the search, so it is deterministic for a given
    `multistart.rng_seed`. `time_limit` (s; and the problem's own, the request's
    `allowed_planning_time`, whichever is shorter) may only cut it short, between
    iterations or inside a check: the result then has status "time_limit". On failure the
    result is the lowest-cost run's.
    """
    ms = multistart or MultiStartOptions()
    t0 = time.perf_counter()
    deadline = deadline_after(t0, time_limit, problem.time_limit)
    planner = Planner(problem, options)
    planner.deadline = deadline
    setup = planner.setup_time
    tried: list[tuple[str, Run]] = []
    used = [0]  # iterations of all runs

    def attempt(label: str, run: Run, iterations: int) -> bool:
        if not any(r is run for _, r in tried):
            tried.append((label, run))
        before = run.nit
        planner.advance(run, min(iterations, ms.run_iterations - run.nit))
        used[0] += run.nit - before
        return run.status == "success"

    def spent(share: float = 1.0) -> bool:
        return used[0] > share * ms.iteration_budget or planner.late()

    line = planner.straight()
    own = [line, *random_seeds(planner, ms)]  # ordered by seed_order
    seeds: list[tuple[str, KernelTrajectory, float | None]] = [("straight", line, None)]
    seeds += [(f"via-points #{k}", seed, None) for k, seed in enumerate(own[1:])]
    seeds += [(f"straight (step {step:g})", line, step) for step in ms.bold_steps]
    bolds = range(len(own), len(seeds))
    last_resorts: Iterator[tuple[str, KernelTrajectory]] | None = None

    def last_resort() -> bool:
        """Try the extra seeds, made lazily: each only if the one before failed."""
        nonlocal last_resorts
        if extra_seeds is None:
            return False
        if last_resorts is None:
            last_resorts = iter(extra_seeds(planner))
        for kind, traj in last_resorts:
            if attempt(kind, planner.start(traj, anchored=True), ms.quantum):
                return True
            if planner.late():
                break
        return False

    runs: dict[int, Run] = {}

    def attempt_seed(k: int, iterations: int) -> bool:
        label, seed, step = seeds[k]
        if k not in runs:
            runs[k] = planner.start(None if seed is line else seed, step=step)
        return attempt(label, runs[k], iterations)

    def order() -> Iterator[tuple[int, float]]:
        """`seed_order` of the own seeds, the bold runs (the line's key) after the line."""
        for k, key in seed_order(planner, own, ms):
            yield k, key
            if k == 0:
                yield from ((b, key) for b in bolds)

    done = False
    if warm_start is not None:
        run = planner.start(warm_start, anchored=True)
        run.check_seed = True  # a certified plan whose spheres may still graze: judge it at once
        done = attempt("warm start", run, 2 * ms.quantum)
    tried_own = 0  # seeds tried, the bold runs aside
    for n, (k, key) in enumerate(order() if not done else ()):
        bold = k in bolds
        if n == 0 and key > ms.hopeless_key:  # every seed starts deep in collision
            done = any(attempt_seed(b, ms.bold_quantum) for b in bolds)
            going = [b for b in bolds if b in runs and runs[b].status == "running"]
            if not done and going:  # the closest to clear gets a second quantum
                done = attempt_seed(min(going, key=lambda b: runs[b].obstacle), ms.bold_quantum)
            done = done or last_resort()
        elif tried_own == ms.last_resort_after and not bold:
            done = last_resort()
        if done or planner.late() or (n and spent(ms.explore_share)):
            break
        if k not in runs:
            done = attempt_seed(k, ms.bold_quantum if bold else ms.quantum)
            tried_own += not bold
            if done:
                break
    done = done or (not planner.late() and last_resort())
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
    elif tried:
        label, run = min(tried, key=lambda x: (x[1].status != "running", x[1].obstacle))
    else:  # the time limit came before the first run
        label, run = "straight", planner.start()
    result = planner.finish(run)
    result.seeds_tried, result.seed_kind = len(tried), label
    result.total_iterations = used[0]
    if not result.success:
        if planner.late():
            result.status = "time_limit"
            result.message = (
                f"time limit of {deadline - t0:g} s reached ({len(tried)} seeds tried); "
                f"best: {result.message}"
            )
        else:
            result.message = (
                f"no seed passed the dense check ({len(tried)} tried); best: {result.message}"
            )
    result.timings["setup"] = setup
    result.planning_time = time.perf_counter() - t0
    return result


def waypoint_seeds(
    planner: Planner, iterations: int = 100
) -> Iterator[tuple[str, KernelTrajectory]]:
    """CHOMP's path, as a seed in this planner's kernel: the same optimizer with the waypoint
    kernel (`chomp_options`), whose covariant steps move every waypoint at once and make
    the fine corrections near a tight grasp that a Gaussian of width 0.1 cannot. First
    shortened (`sampling.shortened`: CHOMP keeps detours it no longer needs), then, if that
    did not solve, as it is; none unless CHOMP's trajectory passes the dense check within
    `iterations` (a check that decides but does not measure the exact clearance: the
    seed's own run reports that). 100 iterations, about 2 ms each: on the MBM sample a
    longer CHOMP run cost more than RRT-Connect's path after it."""
    from .sampling import kernel_seed, shortened

    problem = planner.problem
    if planner.late():
        return
    verdict_only = CollisionChecker(problem.robot, problem.scene, exact_below=0.0)
    chomp = Planner(problem, chomp_options(max_iterations=iterations), verdict_only)
    chomp.deadline = planner.deadline
    result = chomp.optimize()
    if not result.success or planner.late():
        return
    _, q = result.trajectory.sample(64)
    short = shortened(problem, q, planner.checker)
    yield "CHOMP path (shortened)", kernel_seed(problem, short, planner.kernel)
    yield "CHOMP path", kernel_seed(problem, q, planner.kernel)


def approach_path_seeds(
    planner: Planner, distances=(0.06, 0.1, 0.15), iteration_budget: int = 600
) -> Iterator[tuple[str, KernelTrajectory]]:
    """Seeds for a tight goal entered along the hand's axis: for each distance, the
    configuration with the hand backed off the goal by that much (`Robot.retreat`); if the
    joint path from it to the goal passes the dense check, a multi-start plans from the
    start to it (within `iteration_budget` iterations and the planner's deadline), and
    that plan joined to the approach, refitted in
    this planner's kernel, is the seed. Reaching a pose in front of a shelf slot is far
    easier than threading the slot; the optimizer then only smooths the join. A generator:
    each distance is tried only if the seed before did not solve, and none after a plan to
    a backed-off pose fails (a farther one is not easier to reach)."""
    from .sampling import kernel_seed

    problem = planner.problem
    for d in distances:
        if planner.late():
            return
        pre = problem.robot.retreat(problem.goal, d)
        if pre is None:
            continue
        approach = KernelTrajectory.straight(pre, problem.goal, planner.kernel)
        if not planner.checker.check(approach, deadline=planner.deadline).ok:
            continue
        try:
            to_pre = plan_multistart(
                replace(problem, goal=pre),
                planner.options,
                MultiStartOptions(iteration_budget=iteration_budget),
                time_limit=planner.remaining(),
            )
        except PlanningInputError:  # the backed-off pose is in collision
            continue
        if not to_pre.success:
            return
        path = np.vstack([to_pre.trajectory.sample(64)[1], approach.sample(16)[1][1:]])
        yield "approach path", kernel_seed(problem, path, planner.kernel)


def sphere_path_seeds(
    planner: Planner, attempts: Sequence[tuple[int, float, int]] | None = None
) -> Iterator[tuple[str, KernelTrajectory]]:
    """Paths of the compiled RRT-Connect over the body spheres (`sphere_rrt`), for each
    (RNG seed, radius shrink (m), samples) of `attempts`, each refitted in this planner's
    kernel; a search stops after its samples or at the planner's deadline. By default the
    covering spheres (1500 samples, about 0.2 s at most), then the relaxed ones
    (`RELAXED_SHRINK`, another seed, 3000 samples): a narrow way in that the covering
    spheres close. A generator: each attempt only if the path before did not solve."""
    from .sampling import kernel_seed
    from .sphere_rrt import RELAXED_SHRINK, SphereModel, sphere_rrt_connect

    if attempts is None:
        attempts = ((1, 0.0, 1500), (2, RELAXED_SHRINK, 3000))
    models: dict[float, SphereModel] = {}
    for seed, shrink, samples in attempts:
        if planner.late():
            return
        if shrink not in models:
            models[shrink] = SphereModel(planner.problem, shrink)
        model = models[shrink]
        found = sphere_rrt_connect(
            planner.problem, seed, samples, deadline=planner.deadline, model=model
        )
        if found.found:
            kind = "sphere RRT path" + (" (relaxed)" if shrink else "")
            yield kind, kernel_seed(planner.problem, found.waypoints, planner.kernel)


def last_resort_seeds(planner: Planner, rrt_time: float = RRT_TIME, roomier: float = 0.05):
    """(kind, trajectory) seeds for when the planner's own have failed: a path through a
    backed-off goal (`approach_path_seeds`) if the goal is the tight end (the start's body
    spheres are at least `roomier` m farther from the scene), the sphere sampler's paths
    (`sphere_path_seeds`), CHOMP's path, then RRT-Connect's (searched for up to
    `rrt_time` s, none if 0; both stop at the planner's deadline). A generator, so each is
    only computed if the one before did not solve. Pass as
    `plan_multistart(..., extra_seeds=last_resort_seeds)`."""
    from .sampling import kernel_seed, rrt_connect

    start, goal = planner.workspace.end_clearance
    goal_q = planner.problem.goal
    if start >= goal + roomier:
        yield from approach_path_seeds(planner)
    yield from sphere_path_seeds(planner)
    yield from waypoint_seeds(planner)
    goal_free = not planner.problem.goal_set or planner.checker.state_is_free(goal_q)[0]
    if rrt_time > 0 and not planner.late() and goal_free:  # (a goal set's may collide)
        limit = min(rrt_time, planner.remaining() or rrt_time)
        found = rrt_connect(planner.problem, time_limit=limit, checker=planner.checker)
        if found.solved:
            yield "RRT-Connect path", kernel_seed(planner.problem, found.waypoints, planner.kernel)
