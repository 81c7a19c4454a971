"""The last resorts: seeds found by other means when the multi-start's own seeds fail.

Each is a generator of (kind, trajectory) pairs in the planner's kernel, computed only if
the one before did not solve: a path through a backed-off goal, the sphere sampler's
paths (its covering attempt, its relaxed one and SPHERE_RETRIES fresh relaxed draws), then
(after the multi-start's later rounds) CHOMP's path and OMPL's RRT-Connect's path. The
fresh draws come before the later rounds: at RANGE_SHARE 0.1 a draw takes tens to a few
hundred milliseconds where the later rounds take one or two seconds (see RANGE_SHARE for
the figures). CHOMP comes after the later rounds because it seldom pays where it is
reached: on the 54 sample problems a sweep needed eight seeds or more for, it ran on 16
(those whose sphere paths had failed), failed on 15 at 0.2-0.7 s each and won one
(table_pick 32, which the later rounds solve too: 1.49 s of motion against 1.60); moved
after them, those 54 took 0.86 of the planning time in all. All stop at the planner's
deadline. While one of the sphere sampler's draws is drawn or awaited, the next runs ahead
in a background thread on the other core (settings.SPHERE_PREFETCH); all may run ahead
while the own seeds are still tried (`SphereDraws`, `LastResorts.prepare`, off by
default). They are the same paths in any thread, there when the last resorts come.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import replace

import numpy as np

from ..errors import PlanningInputError
from ..optimizer import Planner, chomp_options
from ..settings import (
    APPROACH_BUDGET,
    APPROACH_DISTANCES,
    APPROACH_SAMPLES,
    CHOMP_ITERATIONS,
    PATH_SAMPLES,
    RELAXED_SHRINK,
    ROOMIER_START,
    RRT_STATES,
    SPHERE_RETRIES,
    SPHERE_SAMPLES,
)
from ..sphere_rrt import SphereDraws
from ..trajectory import KernelTrajectory
from ..validation import CollisionChecker
from .options import MultiStartOptions
from .schedule import LATER_ROUNDS, plan_multistart

# (RNG seed, radius shrink (m), samples) of the sphere sampler's two attempts
_COVERING = (1, 0.0, SPHERE_SAMPLES[0])
_RELAXED = (2, RELAXED_SHRINK, SPHERE_SAMPLES[1])


def waypoint_seeds(
    planner: Planner, iterations: int = CHOMP_ITERATIONS
) -> Iterator[tuple[str, KernelTrajectory]]:
    """CHOMP's path, as a seed in this planner's kernel: the same optimizer with the waypoint
    kernel (`chomp_options`), whose covariant steps move every waypoint at once and make
    the fine corrections near a tight grasp that a Gaussian of width 0.1 cannot. First
    shortened (`sphere_rrt.shortcut_path`: CHOMP keeps detours it no longer needs), then, if that
    did not solve, as it is; none unless CHOMP's trajectory passes the dense check within
    `iterations` (a check that decides but does not measure the exact clearance: the
    seed's own run reports that). See CHOMP_ITERATIONS."""
    from ..sampling import kernel_seed
    from ..sphere_rrt import shortcut_path

    problem = planner.problem
    if planner.late():
        return
    verdict_only = CollisionChecker(problem.robot, problem.scene, exact_below=0.0)
    chomp = Planner(problem, chomp_options(max_iterations=iterations), verdict_only)
    chomp.deadline = planner.deadline
    result = chomp.optimize()
    if not result.success or planner.late():
        return
    _, q = result.trajectory.sample(PATH_SAMPLES)
    short = shortcut_path(problem, q, deadline=planner.deadline)
    if planner.late():
        return
    yield "CHOMP path (shortened)", kernel_seed(problem, short, planner.kernel)
    yield "CHOMP path", kernel_seed(problem, q, planner.kernel)


def approach_path_seeds(
    planner: Planner,
    distances: Sequence[float] = APPROACH_DISTANCES,
    iteration_budget: int = APPROACH_BUDGET,
) -> Iterator[tuple[str, KernelTrajectory]]:
    """Seeds for a tight goal entered along the hand's axis: for each distance, the
    configuration with the hand backed off the goal by that much (`Robot.retreat`); if the
    joint path from it to the goal passes the dense check, a multi-start plans from the
    start to it (its first round only, within `iteration_budget` iterations and the
    planner's deadline, with the covering sphere sampler as its last resort, as the plan's
    own comes after its first seeds: see APPROACH_BUDGET), and that plan joined to the
    approach, refitted in this planner's kernel, is the seed. Reaching a pose in front of
    a shelf slot is far easier than threading the slot; the optimizer then only smooths
    the join. A generator: each distance is tried only if the seed before did not solve,
    and none after a plan to a backed-off pose fails (a farther one is not easier to
    reach)."""
    from ..sampling import kernel_seed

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
                MultiStartOptions(iteration_budget=iteration_budget, explore_share=1.0),
                extra_seeds=lambda other: sphere_path_seeds(other, (_COVERING,)),
                time_limit=planner.remaining(),
            )
        except PlanningInputError:  # the backed-off pose is in collision
            continue
        if not to_pre.success or planner.late():
            return
        path = np.vstack(
            [to_pre.trajectory.sample(PATH_SAMPLES)[1], approach.sample(APPROACH_SAMPLES)[1][1:]]
        )
        yield "approach path", kernel_seed(problem, path, planner.kernel)


def sphere_path_seeds(
    planner: Planner,
    attempts: Sequence[tuple[int, float, int]] | None = None,
    draws: SphereDraws | None = None,
) -> Iterator[tuple[str, KernelTrajectory, float]]:
    """Paths of the compiled RRT-Connect over the body spheres (`sphere_rrt`), for each
    (RNG seed, radius shrink (m), samples) of `attempts`, each refitted in this planner's
    kernel; a search stops after its samples or at the planner's deadline. By default the
    covering spheres, then the relaxed ones (`RELAXED_SHRINK`, another seed; see
    SPHERE_SAMPLES): a narrow way in that the covering spheres close. `draws`, a
    SphereDraws (then `attempts` are its own), may have drawn them ahead. Each seed comes
    with its shrink as the depth its spheres may penetrate by design (`Planner.start`'s
    `grazes`). A generator: each attempt is asked for only if the path before did not
    solve; draws it made itself (no `draws` given) are halted when it is closed or done,
    so a draw started ahead does not outlive the plan."""
    from ..sampling import kernel_seed

    own = draws is None
    draws = draws or SphereDraws(
        planner.problem, attempts or (_COVERING, _RELAXED), planner.deadline
    )
    try:
        for k, (_, shrink, _) in enumerate(draws.attempts):
            if planner.late():
                return
            found = draws[k]
            if planner.late():
                return
            if found.found:
                kind = "sphere RRT path" + (" (relaxed)" if shrink else "")
                yield kind, kernel_seed(planner.problem, found.waypoints, planner.kernel), shrink
    finally:
        if own:
            draws.close()


class LastResorts(Iterator[tuple]):
    """`last_resort_seeds`' seeds, computed lazily in order; `prepare()` (the multi-start
    calls it once its first own seed has failed: `MultiStartOptions.background_draws`)
    starts the sphere sampler's draws in a background thread (SphereDraws), and
    `close()` (the multi-start's end) stops them."""

    def __init__(self, planner: Planner, rrt_states: int, roomier: float):
        retries = [(3 + k, *_RELAXED[1:]) for k in range(SPHERE_RETRIES)]  # fresh RNG seeds
        self.draws = SphereDraws(planner.problem, (_COVERING, _RELAXED, *retries), planner.deadline)
        self._seeds = _last_resorts(planner, self.draws, rrt_states, roomier)

    def __next__(self) -> tuple:
        return next(self._seeds)

    def prepare(self) -> None:
        self.draws.start()

    def close(self) -> None:
        self.draws.close()
        self._seeds.close()


def last_resort_seeds(
    planner: Planner, rrt_states: int = RRT_STATES, roomier: float = ROOMIER_START
) -> LastResorts:
    """(kind, trajectory) seeds for when the planner's own have failed: a path through a
    backed-off goal (`approach_path_seeds`) if the goal is the tight end (the start's body
    spheres are at least `roomier` m farther from the scene), the sphere sampler's paths
    (`sphere_path_seeds`) and SPHERE_RETRIES more relaxed ones, each a fresh draw, then,
    after the later rounds (LATER_ROUNDS), CHOMP's path and RRT-Connect's (its exact mesh
    checks cost seconds; searched for up to `rrt_states` state checks, none if 0). All
    stop at the planner's deadline. Lazy (LastResorts), so each is only computed if the
    one before did not solve, except the sphere sampler's draws once the multi-start has
    them drawn ahead in the background (`LastResorts.prepare`). Pass as
    `plan_multistart(..., extra_seeds=last_resort_seeds)`."""
    return LastResorts(planner, rrt_states, roomier)


def _last_resorts(
    planner: Planner, draws: SphereDraws, rrt_states: int, roomier: float
) -> Iterator[tuple]:
    """The generator behind LastResorts (see `last_resort_seeds`)."""
    from ..sampling import kernel_seed, rrt_connect

    start, goal = planner.workspace.end_clearance
    goal_q = planner.problem.goal
    if start >= goal + roomier:
        yield from approach_path_seeds(planner)
    yield from sphere_path_seeds(planner, draws=draws)
    yield LATER_ROUNDS
    yield from waypoint_seeds(planner)
    goal_free = not planner.problem.goal_set or planner.checker.state_is_free(goal_q)[0]
    if rrt_states > 0 and not planner.late() and goal_free:  # (a goal set's may collide)
        found = rrt_connect(
            planner.problem,
            time_limit=planner.remaining(),
            checker=planner.checker,
            max_states=rrt_states,
        )
        if found.solved and not planner.late():
            yield "RRT-Connect path", kernel_seed(planner.problem, found.waypoints, planner.kernel)
