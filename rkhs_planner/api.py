"""The short way in: load a problem from files, plan it (one call, four methods)."""

from __future__ import annotations

import dataclasses
import time
import warnings
from functools import cache
from pathlib import Path

import numpy as np

from .attached import attach
from .errors import PlanningInputError, PlanningTimeLimit, PlanningWarning
from .problem import DEFAULT_REQUEST, DEFAULT_SCENE, Problem, load_request, time_limit_seconds
from .robot import DEFAULT_FINGER, load_panda
from .scene import load_scene
from .threads import one_blas_thread


def load_problem(
    scene: str | Path = DEFAULT_SCENE,
    request: str | Path = DEFAULT_REQUEST,
    finger: float | None = None,
    time_limit: float | None = None,
) -> Problem:
    """A Problem from a MoveIt planning-scene file and a motion-plan-request file.

    The finger opening is the request's start state's (panda_finger_joint1/2), else the
    URDF default; a `finger` given here overrides it, with a PlanningWarning when the
    request says otherwise. The problem's time limit is the request's allowed_planning_time
    or `time_limit` (s), whichever is shorter; a pose goal's IK counts in it (what the IK
    leaves is the plan's), and PlanningTimeLimit says when the IK ran out of it."""
    req = load_request(request, load_panda(DEFAULT_FINGER))
    if finger is None:
        finger = DEFAULT_FINGER if req.finger is None else req.finger
    elif req.finger is not None and abs(req.finger - finger) > 1e-9:
        warnings.warn(
            f"finger opening {finger:g} m overrides the request's {req.finger:g} m",
            PlanningWarning,
            stacklevel=2,
        )
    scene_ = load_scene(scene)
    robot = attach(load_panda(finger), req.held + _scene_held(scene, req.start))
    goal, limit = req.goal, shortest_limit(req.time_limit, time_limit)
    if goal is None:  # a pose goal: the best of k collision-free IK solutions
        goal, spent = timed_pose_goal(robot, scene_, req.start, req.pose_goal, time_limit=limit)
        limit = time_left(limit, spent)
    return Problem(
        robot, scene_, req.start, goal, name=req.name, time_limit=limit, pose_goal=req.pose_goal,
        velocity_scaling=req.velocity_scaling, acceleration_scaling=req.acceleration_scaling,
    )  # fmt: skip


@cache
def warm_up(finger: float = DEFAULT_FINGER) -> None:
    """Plan the counter-top problem once, draw one sphere-sampler path, back its hand
    off its goal (the compiled IK) and measure its spheres' scene distances there (a pose
    goal's repair), with the Panda's fingers at `finger`, once per process.
    The first plan in a process loads numba's compiled kernels from its on-disk cache as
    it first calls them (compiles them, on a fresh machine) and imports the last resorts'
    modules: about 0.1-0.3 s that are not that plan's own, which would count in its
    planning time and run past a short time limit (`rkhs-plan` calls this first). Plans
    are the same with or without it. Best effort: a counter-top problem these fingers
    cannot plan only leaves the loading to the first plan."""
    from . import sampling  # noqa: F401  (the last resorts' RRT-Connect: OMPL, ~30 ms to import)
    from .sphere_rrt import sphere_rrt_connect

    try:
        with warnings.catch_warnings():  # the counter-top's own fingers are 0.04
            warnings.simplefilter("ignore", PlanningWarning)
            problem = load_problem(finger=finger)
        plan(problem)
        sphere_rrt_connect(problem)
        problem.robot.retreat(problem.goal, 0.01)
        centres = problem.robot.sphere_centers(problem.goal[None])[0]  # a pose goal's repair
        problem.scene.sphere_distances(centres, problem.robot.spheres.radius)
    except PlanningInputError:
        return


def timed_pose_goal(
    robot, scene, start, goal, goal_set: bool = False, time_limit: float | None = None
) -> tuple[np.ndarray, float]:
    """`pose_goal_configuration` within `time_limit` (s; None: none) and the seconds its
    IK took, which count as planning; PlanningTimeLimit also where the IK found a solution
    but left no time to plan to it (a plan would only pay its set-up past the limit)."""
    t0 = time.perf_counter()
    deadline = None if time_limit is None else t0 + time_limit
    q = pose_goal_configuration(robot, scene, start, goal, goal_set, deadline)
    spent = time.perf_counter() - t0
    if time_limit is not None and spent >= time_limit:
        raise PlanningTimeLimit(
            f"time limit reached by the pose goal's IK ({spent * 1e3:.1f} ms of "
            f"{time_limit * 1e3:.1f}): no time left to plan"
        )
    return q, spent


def shortest_limit(*limits: float | None) -> float | None:
    """The shortest of the time limits given (None: none), checked as seconds."""
    given = [time_limit_seconds(x) for x in limits if x is not None]
    return min(given) if given else None


def time_left(limit: float | None, spent: float) -> float | None:
    """What a time limit (s; None: none) leaves for the plan after `spent` s of IK: a pose
    request's allowed_planning_time holds for the IK and the plan together."""
    return None if limit is None else max(limit - spent, 1e-6)


def _scene_held(scene: str | Path, start: np.ndarray) -> tuple:
    """The held objects of a scene file's robot_state.attached_collision_objects."""
    from .attached import parse_attached
    from .yamlio import read_yaml

    state = read_yaml(scene, "scene").get("robot_state") or {}
    if not isinstance(state, dict):
        raise PlanningInputError("scene 'robot_state' must be a mapping")
    return parse_attached(
        state.get("attached_collision_objects"),
        load_panda(DEFAULT_FINGER),
        start,
        "robot_state.attached_collision_objects",
    )


@one_blas_thread
def pose_goal_configuration(
    robot, scene, start, goal, goal_set: bool = False, deadline: float | None = None
) -> np.ndarray:
    """The collision-free IK solution of a pose goal nearest the start (`ik_solutions`),
    or PlanningInputError when there is none (an unreachable or blocked pose). For a goal
    set (`goal_set`), where no solution is free, the nearest colliding one: the optimizer
    slides the goal out of collision along the pose's self-motion. The IK stops at
    `deadline` (a time.perf_counter() value) with the best solution found by then, or
    PlanningTimeLimit where there is none yet."""
    from .optimizer.clock import is_past
    from .pose_goal import ik_solutions
    from .validation import CollisionChecker

    checker = CollisionChecker(robot, scene)
    start = robot.check_configuration(start, "start")
    found = ik_solutions(
        robot, goal, start, free=lambda q: checker.state_is_free(q)[0], scene=scene,
        deadline=deadline,
    )  # fmt: skip
    if not found and goal_set and not is_past(deadline):
        found = ik_solutions(robot, goal, start, deadline=deadline)
    if not found and is_past(deadline):
        raise PlanningTimeLimit(
            f"time limit reached during the pose goal's IK: no collision-free solution of "
            f"{goal.frame}'s pose found yet"
        )
    if not found:
        raise PlanningInputError(
            f"pose goal of {goal.frame} is unreachable: no collision-free IK solution "
            "within the joint limits"
        )
    return found[0]


def plan_to_pose(
    problem_or_scene,
    start=None,
    frame: str = "panda_hand",
    pose=None,
    *,
    robot=None,
    position_tolerance: float = 1e-3,
    axis_tolerance: float = 0.01,
    goal_set: bool = False,
    **plan_options,
):
    """Plan from `start` until `frame` is at `pose` (a pinocchio SE3 or (position,
    quaternion x y z w)): the collision-free IK solution nearest the start
    (`pose_goal_configuration`), then `plan`. Give a Problem (its robot, scene and start)
    or a Scene with `start` (and optionally `robot`, default the Panda at 0.04 m fingers).
    The tolerances (m, rad about each axis) are what the IK must meet; `plan_options` go
    to `plan`. With `goal_set` the plan's end may slide along the configurations that meet
    the pose (`Problem.goal_set`) instead of staying at the IK solution. PlanningInputError
    for an unknown frame, a bad pose or tolerance, or an unreachable pose."""
    import pinocchio as pin

    from .pose_goal import PoseGoal
    from .scene import Scene, placement

    if isinstance(problem_or_scene, Problem):
        problem = problem_or_scene
        robot, scene = problem.robot, problem.scene
        start = problem.start if start is None else start
    elif isinstance(problem_or_scene, Scene):
        scene, robot = problem_or_scene, robot or load_panda(DEFAULT_FINGER)
        if start is None:
            raise PlanningInputError("plan_to_pose needs a start configuration with a Scene")
    else:
        raise PlanningInputError("plan_to_pose takes a Problem or a Scene")
    if not robot.model.existFrame(frame):
        raise PlanningInputError(f"pose goal names unknown link {frame!r}")
    tolerances = np.array([position_tolerance, axis_tolerance], dtype=float)
    if not np.all(np.isfinite(tolerances)) or np.any(tolerances <= 0):
        raise PlanningInputError(
            f"pose tolerances must be positive, got {position_tolerance}, {axis_tolerance}"
        )
    if pose is None:
        raise PlanningInputError("plan_to_pose needs a pose (SE3 or position, quaternion)")
    R, p = placement(pose, "pose")
    goal = PoseGoal.at(frame, pin.SE3(R, p), position_tolerance, axis_tolerance)
    start = robot.check_configuration(start, "start")
    within = shortest_limit(
        getattr(problem_or_scene, "time_limit", None), plan_options.get("time_limit")
    )
    q, spent = timed_pose_goal(robot, scene, start, goal, goal_set, within)
    name = getattr(problem_or_scene, "name", "")
    limit = time_left(getattr(problem_or_scene, "time_limit", None), spent)
    problem = Problem(
        robot, scene, start, q, name=name, time_limit=limit, pose_goal=goal, goal_set=goal_set,
        velocity_scaling=getattr(problem_or_scene, "velocity_scaling", 1.0),
        acceleration_scaling=getattr(problem_or_scene, "acceleration_scaling", 1.0),
    )  # fmt: skip
    if plan_options.get("time_limit") is not None:
        plan_options["time_limit"] = time_left(plan_options["time_limit"], spent)
    return plan(problem, **plan_options)


METHODS = ("multistart", "single", "chomp", "rrtconnect")


@one_blas_thread
def plan(
    problem: Problem,
    options=None,
    *,
    method: str = "multistart",
    multistart=None,
    time_limit: float | None = None,
    seed=None,
    callback=None,
    rrt_time: float | None = None,
    warm_start=None,
    refine=None,
):
    """Plan problem.start -> problem.goal; every method returns a PlanResult whose success
    means the motion as written passed the dense check and the continuous certificate.

    - "multistart" (default): the robust planner, many seeds then the last resorts
      (`multistart.plan_multistart` with `last_resort_seeds`); `multistart` holds its
      MultiStartOptions.
    - "single": the paper's single run from the straight line (or `seed`), `callback`
      after each iteration (`optimizer.plan`).
    - "chomp": the CHOMP baseline through the same optimizer (`chomp_options`).
    - "rrtconnect": OMPL's RRT-Connect with path simplification, `rrt_time` s at most.
      The multi-start's RRT-Connect last resort is budgeted in state checks instead
      (`settings.RRT_STATES`), so that its plans do not depend on the machine's load;
      `rrt_time=0` turns it off.

    `options` are the PlannerOptions of the RKHS methods. `time_limit` (s; and the
    request's allowed_planning_time, whichever is shorter) cuts any method short.
    `warm_start` (a previous PlanResult, or its trajectory alone, same start and goal)
    replans from it after the scene changed: the multi-start tries it first (its own seeds
    are not even made when it passes), and where it passes, unchanged
    (`multistart.is_previous_plan`) or repaired by a few steps near it, the result is not
    refined again: the previous plan was refined when made, and a replan is for speed. A
    PlanResult is the better warm start: it knows the scene it was certified in, and a
    mesh check that the moved objects would fail is spared (`Schedule.warm_start`).

    `refine` (RefineOptions, True or False) shortens a certified plan's motion time
    (`refine.shorten`) within the same time limit: on by default for "multistart", off for
    the paper's single run and the baselines unless asked for."""
    from .multistart import WARM_START
    from .optimizer import deadline_after
    from .refine import RefineOptions, shorten

    t0 = time.perf_counter()
    result = _dispatch(problem, options, method, multistart, time_limit, seed, callback,
                       rrt_time, warm_start)  # fmt: skip
    if method == "multistart" and warm_start is None and _budgets_spent(problem, result):

        def again(other: Problem, limit: float | None):
            return _dispatch(other, options, method, multistart, limit, seed, callback,
                             rrt_time, None)  # fmt: skip

        result, problem = _other_pose_solutions(problem, result, t0, time_limit, again)
    if refine is None:
        refine = method == "multistart"
    if not isinstance(refine, bool | RefineOptions):
        raise PlanningInputError(f"refine must be RefineOptions, True or False, got {refine!r}")
    if refine is False or not result.success:
        return result
    if result.seed_kind == WARM_START:  # the previous plan, refined when first made, or
        return result  # repaired near it: replanning is for speed
    refine = RefineOptions() if refine is True else refine
    return shorten(
        problem, result, refine, deadline=deadline_after(t0, time_limit, problem.time_limit)
    )


def _budgets_spent(problem: Problem, result) -> bool:
    """Whether a plan to a pose goal's IK solution failed after every budget (not cut by
    its time limit), so that another IK solution of the pose may be tried."""
    return (
        not result.success
        and result.status != "time_limit"
        and problem.pose_goal is not None
        and not problem.goal_set
    )


def _other_pose_solutions(problem: Problem, first, t0: float, time_limit, run):
    """Best of k IK solutions, in turn: when the plan to the solution nearest the start
    fails after every budget (a goal the arm can hold but not reach in its tight spot),
    plan to the next of `pose_goal.other_solutions`, within what is left of the time limit,
    until one succeeds. (result, problem): the success and the problem it solved, else the
    first failure, its message saying how many solutions failed."""
    from .optimizer.clock import deadline_after, is_past
    from .pose_goal import other_solutions

    deadline = deadline_after(t0, time_limit, problem.time_limit)
    tried = 1
    robot, scene = problem.robot, problem.scene
    for q in other_solutions(
        robot, scene, problem.start, problem.pose_goal, problem.goal, deadline
    ):
        spent = time.perf_counter() - t0
        if is_past(deadline):
            break
        other = dataclasses.replace(
            problem, goal=q, time_limit=time_left(problem.time_limit, spent)
        )
        result = run(other, time_left(time_limit, spent))
        tried += 1
        result.planning_time = time.perf_counter() - t0
        if result.success:
            result.message = f"IK solution {tried} of the pose (the nearer ones failed)"
            return result, other
        if result.status == "time_limit":
            break
    first.planning_time = time.perf_counter() - t0
    if tried > 1:
        first.message += f"; {tried - 1} other IK solutions of the pose failed too"
    return first, problem


def _dispatch(
    problem, options, method, multistart, time_limit, seed, callback, rrt_time, warm_start
):
    from . import optimizer
    from .multistart import RRT_STATES, RRT_TIME, last_resort_seeds, plan_multistart

    budget = RRT_TIME if rrt_time is None else rrt_time
    if method == "multistart":
        return plan_multistart(
            problem,
            options,
            multistart,
            extra_seeds=lambda planner: last_resort_seeds(planner, RRT_STATES if budget else 0),
            time_limit=time_limit,
            warm_start=warm_start,
        )
    if warm_start is not None:
        raise PlanningInputError("warm_start applies to the multi-start")
    if method == "single":
        return optimizer.plan(problem, options, callback, seed, time_limit)
    if method == "chomp":
        return optimizer.plan(
            problem, options or optimizer.chomp_options(), callback, None, time_limit
        )
    if method == "rrtconnect":
        from .sampling import rrt_connect

        limits = [x for x in (budget, time_limit, problem.time_limit) if x is not None]
        return rrt_connect(problem, time_limit=min(limits)).to_plan_result()
    raise PlanningInputError(f"unknown method {method!r} (choose from {', '.join(METHODS)})")
