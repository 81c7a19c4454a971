"""OMPL's RRT-Connect on rkhs-planner's own collision model: a baseline and a seed generator.

States are checked against the same exact meshes as the dense check: the batched body-sphere
lower bounds clear most pairs, and only the pairs whose bound is not positive are tested
exactly by coal. Motions are checked by a batched validator at states at most `resolution`
rad apart (Euclidean, hence also per joint). The path that comes out is judged like every
other planner's output: `CollisionChecker.check` on its piecewise-linear interpolation.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from .errors import PlanningInputError
from .kernels import MatrixKernel
from .optimizer import project
from .problem import Problem
from .result import PlanResult
from .settings import MOTION_CHUNK as CHUNK
from .settings import MOTION_FIRST_CHUNK as FIRST_CHUNK
from .settings import MOTION_RESOLUTION as RESOLUTION
from .settings import N_VIA
from .trajectory import KernelTrajectory, PolylineTrajectory
from .trajectory import arc_times as arc_times  # re-exported for the planner's users
from .validation import ENDPOINT_TOL, CollisionChecker, ValidationReport


@dataclass
class SamplingResult:
    """What RRT-Connect returned and the dense check's verdict on it.

    `solved`: OMPL found an exact path; `success`: it also passes the dense mesh check.
    `status` is "success", "collision", "invalid_trajectory" or "no_path".
    """

    success: bool
    solved: bool
    status: str
    message: str
    waypoints: np.ndarray  # (N, 7) the returned (simplified) path
    raw_waypoints: np.ndarray  # (N0, 7) the path before simplification
    joint_names: tuple[str, ...]
    planning_time: float  # setup, search and simplification (s); not the dense check
    timings: dict[str, float] = field(default_factory=dict)
    validation: ValidationReport | None = None
    state_checks: int = 0
    motion_checks: int = 0
    seed: int = 0

    @property
    def trajectory(self) -> PolylineTrajectory:
        """The path as the polyline through its waypoints."""
        return PolylineTrajectory(self.waypoints)

    @property
    def length(self) -> float:
        """Joint-space (Euclidean) length of the path (rad)."""
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())

    def to_plan_result(self) -> PlanResult:
        """The same kind of result as the RKHS planner's, with a PolylineTrajectory.

        A search that found nothing becomes status "stopped" on the straight segment.
        """
        status = "stopped" if self.status == "no_path" else self.status
        return PlanResult(
            success=self.success,
            status=status,
            message=self.message,
            trajectory=self.trajectory,  # type: ignore[arg-type]
            joint_names=self.joint_names,
            timings=dict(self.timings),
            planning_time=self.planning_time,
            validation=self.validation,
        )


class StateChecker:
    """OMPL's judge of states and straight motions: the planner's own state check
    (`CollisionChecker.first_collision`), counting the states and motions it is asked."""

    def __init__(self, checker: CollisionChecker, resolution: float = RESOLUTION):
        self.checker = checker
        self.resolution = resolution
        self.states = 0
        self.motions = 0

    def batch_free(self, Q: np.ndarray) -> bool:
        """True if every state of Q is collision-free (stops at the first collision)."""
        self.states += len(Q)
        return self.checker.first_collision(Q) is None

    def state_free(self, q: np.ndarray) -> bool:
        """Whether state q is collision-free."""
        return self.batch_free(np.asarray(q, dtype=float)[None])

    def motion_free(self, q1: np.ndarray, q2: np.ndarray) -> bool:
        """States from q1 (excluded) to q2 (included) at most `resolution` apart."""
        self.motions += 1
        n = max(1, int(np.ceil(np.linalg.norm(q2 - q1) / self.resolution)))
        k = np.arange(1, n + 1)
        # q2 first, then coarse to fine (dyadic order), as OMPL's discrete validator does
        k = np.concatenate([[n], k[:-1][np.argsort(-(k[:-1] & -k[:-1]), kind="stable")]])
        Q = q1 + np.multiply.outer(k / n, q2 - q1)
        # a small first batch: most colliding motions are caught by their coarsest states
        cuts = [0, *range(FIRST_CHUNK, len(Q), CHUNK), len(Q)]
        return all(self.batch_free(Q[a:b]) for a, b in zip(cuts[:-1], cuts[1:], strict=True))


def _values(state, dim: int) -> np.ndarray:
    return np.array([state[j] for j in range(dim)])


class _MotionValidator(ob.MotionValidator):
    """OMPL motion validator that hands straight motions to StateChecker.motion_free."""

    def __init__(self, si, states: StateChecker, dim: int):
        super().__init__(si)
        self._states = states
        self._dim = dim

    def checkMotion(self, s1, s2) -> bool:  # noqa: N802 (OMPL's name)
        return self._states.motion_free(_values(s1, self._dim), _values(s2, self._dim))


def _space(problem: Problem) -> ob.RealVectorStateSpace:
    robot = problem.robot
    space = ob.RealVectorStateSpace(robot.dof)
    bounds = ob.RealVectorBounds(robot.dof)
    for j in range(robot.dof):
        bounds.setLow(j, float(robot.lower[j]))
        bounds.setHigh(j, float(robot.upper[j]))
    space.setBounds(bounds)
    return space


def _state(space: ob.RealVectorStateSpace, q: np.ndarray):
    s = space.allocState()
    for j, v in enumerate(q):
        s[j] = float(v)
    return s


def _seed_ompl(seed: int) -> None:
    """Silence OMPL and reseed every RNG it creates from here on."""
    ou.setLogLevel(ou.LOG_NONE)
    ou.noOutputHandler()
    ou.RNG.setSeed(int(seed))


def _install_checks(si, states: StateChecker, dim: int) -> _MotionValidator:
    """Make `states` OMPL's judge of states and motions in `si`; keep the returned
    validator alive as long as `si`."""
    si.setStateValidityChecker(lambda s: states.state_free(_values(s, dim)))
    validator = _MotionValidator(si, states, dim)
    si.setMotionValidator(validator)
    return validator


def shortened(
    problem: Problem, waypoints: np.ndarray, checker: CollisionChecker, seed: int = 1
) -> np.ndarray:
    """The path through `waypoints` with OMPL's vertex reduction applied (vertices
    dropped wherever the straight motion that replaces them is free under the same
    checks as RRT-Connect's): a sampler's or an optimizer's path keeps detours it no longer
    needs. Deterministic for a given `seed`."""
    _seed_ompl(seed)
    dim = problem.robot.dof
    space = _space(problem)
    si = ob.SpaceInformation(space)
    validator = _install_checks(si, StateChecker(checker), dim)
    si.setup()
    path = og.PathGeometric(si)
    for q in np.asarray(waypoints, dtype=float):
        path.append(_state(space, q))
    og.PathSimplifier(si).reduceVertices(path)
    out = _path_waypoints(path, dim)
    del path, validator, si, space  # OMPL objects before the Python state they call into
    return out


def _path_waypoints(path, dim: int) -> np.ndarray:
    return np.array([_values(s, dim) for s in path.getStates()])


def rrt_connect(
    problem: Problem,
    time_limit: float | None = 10.0,
    seed: int = 1,
    simplify: bool = True,
    resolution: float = RESOLUTION,
    simplify_time: float = 0.0,
    checker: CollisionChecker | None = None,
    max_states: int | None = None,
) -> SamplingResult:
    """Plan with OMPL's RRT-Connect in joint space, then simplify and run the dense check.

    The search ends at `time_limit` s (None: no limit) or, if given, after `max_states`
    state checks, whichever comes first; at least one of them must be given.
    Deterministic for a given `seed` (> 0) when it ends before `time_limit` and
    `simplify_time` is 0 (simplify until OMPL's simplifier stops improving): a budget of
    states, unlike one of time, holds whatever the machine's load.
    """
    if seed <= 0:
        raise PlanningInputError(f"OMPL seeds must be positive, got {seed}")
    if not (
        (time_limit is None or time_limit > 0)
        and (time_limit, max_states) != (None, None)
        and resolution > 0
        and simplify_time >= 0
        and (max_states is None or max_states > 0)
    ):
        raise PlanningInputError(
            f"impossible settings: time_limit={time_limit}, resolution={resolution}, "
            f"simplify_time={simplify_time}, max_states={max_states}"
        )
    t0 = time.perf_counter()
    robot = problem.robot
    checker = checker or CollisionChecker(robot, problem.scene)
    states = StateChecker(checker, resolution)
    for what, q in (("start", problem.start), ("goal", problem.goal)):
        free, pair = checker.state_is_free(q)
        if not free:
            raise PlanningInputError(f"{what} configuration is in collision ({pair})")

    _seed_ompl(seed)
    dim = robot.dof
    space = _space(problem)
    setup = og.SimpleSetup(space)
    si = setup.getSpaceInformation()
    validator = _install_checks(si, states, dim)
    setup.setStartAndGoalStates(_state(space, problem.start), _state(space, problem.goal))
    setup.setPlanner(og.RRTConnect(si))
    setup.setup()
    timings = {"setup": time.perf_counter() - t0}

    t1 = time.perf_counter()
    if max_states is None:
        stop = ob.timedPlannerTerminationCondition(float(time_limit))
    else:
        stop = ob.PlannerTerminationCondition(lambda: states.states >= max_states)
        if time_limit is not None:
            timed = ob.timedPlannerTerminationCondition(float(time_limit))
            stop = ob.plannerOrTerminationCondition(stop, timed)
    status = setup.solve(stop)
    timings["search"] = time.perf_counter() - t1
    solved = setup.haveExactSolutionPath()
    raw = waypoints = np.vstack([problem.start, problem.goal])
    if solved:
        raw = waypoints = _path_waypoints(setup.getSolutionPath(), dim)
        if simplify:
            t2 = time.perf_counter()
            setup.simplifySolution(float(simplify_time))
            timings["simplify"] = time.perf_counter() - t2
            waypoints = _path_waypoints(setup.getSolutionPath(), dim)
    planning_time = time.perf_counter() - t0
    del setup, validator, si, space, stop  # OMPL objects before the Python state they call into

    report = None
    if solved:
        t3 = time.perf_counter()
        report = checker.check(PolylineTrajectory(waypoints))
        timings["validation"] = time.perf_counter() - t3
        if report.ok:
            result_status, message = "success", ""
        elif report.collision_time is not None:
            result_status, message = "collision", report.reason
        else:
            result_status, message = "invalid_trajectory", report.reason
    else:
        result_status = "no_path"
        budget = [f"{time_limit:g} s"] if time_limit is not None else []
        budget += [f"{max_states} state checks"] if max_states is not None else []
        message = f"RRT-Connect found no path in {' or '.join(budget)} ({status})"
    return SamplingResult(
        success=bool(report is not None and report.ok),
        solved=bool(solved),
        status=result_status,
        message=message,
        waypoints=waypoints,
        raw_waypoints=raw,
        joint_names=robot.joint_names,
        planning_time=planning_time,
        timings=timings,
        validation=report,
        state_checks=states.states,
        motion_checks=states.motions,
        seed=int(seed),
    )


def via_points(waypoints: np.ndarray, n_via: int = N_VIA) -> tuple[np.ndarray, np.ndarray]:
    """`n_via` times evenly spaced on [0, 1] and the polyline's points there (arc-length
    timing, so the via points are evenly spaced along the path; ends included)."""
    t = np.linspace(0.0, 1.0, max(2, n_via))
    return t, PolylineTrajectory(waypoints)(t)


def kernel_seed(
    problem: Problem, waypoints: np.ndarray, kernel: MatrixKernel, n_via: int = N_VIA
) -> KernelTrajectory:
    """The minimum-norm kernel trajectory through a sampling planner's path.

    The path is timed by cumulative joint-space length and resampled at `n_via` evenly
    spaced via points (`via_points`); the seed is the straight line plus the smallest RKHS
    correction meeting every via point in every joint (start and goal included). Evenly
    spaced, not the path's own vertices: a simplified path has 2 to 10 vertices, and between
    vertices that far apart in time a Gaussian interpolant sags back towards the straight
    line. It is a seed: it may cut the polyline's corners, and it is neither collision- nor
    limit-checked here.
    """
    W = np.asarray(waypoints, dtype=float)
    if W.ndim != 2 or W.shape[1] != problem.robot.dof or len(W) < 2:
        raise PlanningInputError(f"waypoints must be (N >= 2, {problem.robot.dof}), got {W.shape}")
    goal = W[-1] if problem.goal_set and problem.goal_reached(W[-1]) else problem.goal
    ends = max(np.abs(W[0] - problem.start).max(), np.abs(W[-1] - goal).max())
    if ends > ENDPOINT_TOL:
        raise PlanningInputError(f"waypoints miss start or goal by {ends:.2e} rad")
    W = np.vstack([problem.start, W[1:-1], goal])
    t, V = via_points(W, n_via)
    dim = W.shape[1]
    times = np.repeat(t, dim)
    joints = np.tile(np.arange(dim), t.size)
    straight = KernelTrajectory.straight(problem.start, goal, kernel)
    # each via time holds each joint once, so the Gram matrix is definite: Cholesky where
    # it is well conditioned (`solve_gram`), as it is at N_VIA evenly spaced times
    return project(straight, times, joints, V.reshape(-1), definite=True)
