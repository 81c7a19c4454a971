"""A planning problem (robot, scene, start, goal) and the MoveIt motion-plan-request loader."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import PlanningInputError
from .robot import FINGER_JOINTS, Robot
from .scene import Scene
from .yamlio import known_fields, read_yaml

PACKAGE_ROOT = Path(__file__).resolve().parent.parent
SCENES_DIR = PACKAGE_ROOT / "scenes"
DEFAULT_SCENE = SCENES_DIR / "countertop" / "scene.yaml"
DEFAULT_REQUEST = SCENES_DIR / "countertop" / "request01.yaml"
MBM_DIR = SCENES_DIR / "mbm_panda"  # the MotionBenchMaker sample (Apache-2.0, see its README)


@dataclass(frozen=True)
class Request:
    """Start and goal arm configurations named by joint, as a motion-plan request holds them."""

    start: np.ndarray
    goal: np.ndarray
    name: str = ""
    time_limit: float | None = None  # allowed_planning_time (s)
    finger: float | None = None  # the start state's panda_finger_joint1 (m), if given
    pose_goal: object = None  # a pose_goal.PoseGoal where the goal is a pose (goal is None)
    held: tuple = ()  # attached.HeldObject of start_state.attached_collision_objects
    velocity_scaling: float = 1.0  # max_velocity_scaling_factor, in (0, 1]
    acceleration_scaling: float = 1.0  # max_acceleration_scaling_factor, in (0, 1]


@dataclass(frozen=True)
class Problem:
    """Everything a plan needs: robot, scene, start and goal (seven arm joints each)."""

    robot: Robot
    scene: Scene
    start: np.ndarray
    goal: np.ndarray
    name: str = ""
    time_limit: float | None = None  # s of wall time a plan may take (None: no limit)
    pose_goal: object = None  # the pose_goal.PoseGoal that `goal` was solved for, if any
    # the goal may slide along the configurations that meet `pose_goal` (a goal set, as in
    # CHOMP's goal-set formulation): `goal` is then only where the optimizer starts
    goal_set: bool = False
    # shares of the robot's velocity and acceleration limits a timed motion may use
    # (MoveIt's max_velocity_scaling_factor and max_acceleration_scaling_factor)
    velocity_scaling: float = 1.0
    acceleration_scaling: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "start", self.robot.check_configuration(self.start, "start"))
        object.__setattr__(self, "goal", self.robot.check_configuration(self.goal, "goal"))
        if self.time_limit is not None:
            object.__setattr__(self, "time_limit", time_limit_seconds(self.time_limit))
        if self.goal_set and self.pose_goal is None:
            raise PlanningInputError("a goal set needs a pose goal")
        for name in ("velocity_scaling", "acceleration_scaling"):
            object.__setattr__(self, name, scaling_factor(getattr(self, name), name))

    def timing_limits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The velocity, acceleration and jerk limits this problem's motion is timed under:
        the robot's (`Robot.timing_limits`), velocity and acceleration scaled by the
        request's factors; the jerk limit is the robot's, as MoveIt's smoothing keeps it."""
        v, a, j = self.robot.timing_limits()
        return v * self.velocity_scaling, a * self.acceleration_scaling, j

    def ends(self, trajectory) -> tuple[np.ndarray, np.ndarray]:
        """The start and goal a trajectory must meet: the problem's; with a goal set the
        trajectory's own end (which `goal_reached` then judges); with a pose goal the
        trajectory's own end where it meets the pose (`api.plan` may have planned to
        another IK solution than `goal`)."""
        if self.goal_set:
            return self.start, trajectory.goal
        if self.pose_goal is not None:
            end = np.asarray(trajectory.goal, dtype=float)
            if np.abs(end - self.goal).max() > 1e-6 and self.pose_goal.met_by(self.robot, end):
                return self.start, end
        return self.start, self.goal

    def goal_reached(self, q: np.ndarray) -> bool:
        """Whether configuration q is an acceptable end: the goal itself, or with a goal set
        any configuration that meets the pose goal."""
        if not self.goal_set:
            return bool(np.abs(np.asarray(q) - self.goal).max() <= 1e-6)
        return self.pose_goal.met_by(self.robot, np.asarray(q, dtype=float))


def request_spec(problem: Problem, held=()) -> dict:
    """A MoveIt motion-plan request for the problem (`parse_request` reads it back): the
    start state with the fingers and the `held` objects (attached.HeldObject, poses in
    the link frame), and the goal as joint constraints."""
    from .scene import object_spec

    robot = problem.robot
    names = list(robot.joint_names) + list(FINGER_JOINTS[: len(robot.fixed_values)])
    state = {
        "joint_state": {
            "name": names,
            "position": [float(v) for v in problem.start] + [float(v) for v in robot.fixed_values],
        }
    }
    if held:
        state["attached_collision_objects"] = [
            {
                "link_name": h.link,
                "touch_links": list(h.touch_links),
                "object": object_spec(h.name, h.parts, h.link),
            }
            for h in held
        ]
    goal = [
        {"joint_name": n, "position": float(v)}
        for n, v in zip(robot.joint_names, problem.goal, strict=True)
    ]
    out = {
        "group_name": "panda_arm",
        "start_state": state,
        "goal_constraints": [{"joint_constraints": goal}],
    }
    if problem.time_limit is not None:
        out["allowed_planning_time"] = float(problem.time_limit)
    if problem.velocity_scaling != 1.0:
        out["max_velocity_scaling_factor"] = float(problem.velocity_scaling)
    if problem.acceleration_scaling != 1.0:
        out["max_acceleration_scaling_factor"] = float(problem.acceleration_scaling)
    return out


def scaling_factor(value, what: str) -> float:
    """A share of a limit in (0, 1]; None and 0 mean 1, as in MoveIt's request."""
    if value is None:
        return 1.0
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
        raise PlanningInputError(f"{what} must be a number in (0, 1], got {value!r}")
    v = float(value)
    if v == 0.0:
        return 1.0
    if not 0.0 < v <= 1.0:
        raise PlanningInputError(f"{what} must be in (0, 1] (0 means 1), got {value!r}")
    return v


def time_limit_seconds(value) -> float:
    """A positive, finite number of seconds, or PlanningInputError."""
    if isinstance(value, bool):
        raise PlanningInputError(f"time limit must be a number of seconds, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise PlanningInputError(f"time limit must be a number of seconds, got {value!r}") from exc
    if not (np.isfinite(v) and v > 0):
        raise PlanningInputError(f"time limit must be positive and finite, got {value!r}")
    return v


def _joint_values(
    names, values, what: str, robot: Robot, required: bool, fingers: dict | None = None
) -> np.ndarray:
    if not isinstance(names, list) or not isinstance(values, list):
        raise PlanningInputError(f"{what}: joint names and positions must be lists")
    if len(names) != len(values):
        raise PlanningInputError(f"{what}: {len(names)} joint names but {len(values)} positions")
    known = set(robot.joint_names) | set(FINGER_JOINTS)
    q = np.full(robot.dof, np.nan)
    seen = set()
    for name, value in zip(names, values, strict=True):
        if name not in known:
            raise PlanningInputError(f"{what}: unknown joint name {name!r}")
        if name in seen:
            raise PlanningInputError(f"{what}: joint {name} is listed twice")
        seen.add(name)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise PlanningInputError(f"{what}: {name} has non-numeric value {value!r}")
        v = float(value)
        if not np.isfinite(v):
            raise PlanningInputError(f"{what}: {name} is {value!r} (NaN or infinite)")
        if name in robot.joint_names:
            q[robot.joint_names.index(name)] = v
        elif fingers is not None:
            fingers[name] = v
    missing = [n for n, v in zip(robot.joint_names, q, strict=True) if np.isnan(v)]
    if missing and required:
        raise PlanningInputError(f"{what}: no value for {', '.join(missing)}")
    return q


# The fields of MoveIt's MotionPlanRequest: any other key is a typo (an
# "allowed_planing_time" would otherwise plan without its limit) or another format.
REQUEST_FIELDS = frozenset({
    "workspace_parameters", "start_state", "goal_constraints", "path_constraints",
    "trajectory_constraints", "reference_trajectories", "pipeline_id", "planner_id",
    "group_name", "num_planning_attempts", "allowed_planning_time",
    "max_velocity_scaling_factor", "max_acceleration_scaling_factor",
    "cartesian_speed_limited_link", "max_cartesian_speed",
})  # fmt: skip
# The Panda's MoveIt groups whose plans move its seven arm joints, the planned ones.
ARM_GROUPS = ("panda_arm", "panda_manipulator")


def parse_request(spec, robot: Robot, name: str = "") -> Request:
    """Start (start_state.joint_state), goal (goal_constraints[0].joint_constraints, or
    a pose goal), allowed_planning_time and the velocity and acceleration scaling factors.
    Unknown fields, a group other than the arm's, and what the planner cannot honour (path
    or trajectory constraints, a Cartesian speed limit) are refused with the reason rather
    than ignored."""
    if not isinstance(spec, dict):
        raise PlanningInputError(f"request {name!r} is not a YAML mapping")
    known_fields(spec, REQUEST_FIELDS, f"request {name!r}")
    group = spec.get("group_name")
    if group not in (None, "", *ARM_GROUPS):
        raise PlanningInputError(
            f"request plans group {group!r}; the planner moves the Panda's arm "
            f"({' or '.join(ARM_GROUPS)})"
        )
    for field in ("path_constraints", "trajectory_constraints"):
        if _has_constraints(spec.get(field)):
            raise PlanningInputError(
                f"request has {field}, which the planner does not support (it plans to the "
                "goal constraints alone)"
            )
    if spec.get("max_cartesian_speed"):
        raise PlanningInputError(
            "request limits a link's Cartesian speed (max_cartesian_speed), which the timing "
            "does not support"
        )
    try:
        js = spec["start_state"]["joint_state"]
        fingers: dict[str, float] = {}
        start = _joint_values(js["name"], js["position"], "start_state", robot, True, fingers)
    except (KeyError, TypeError) as exc:
        raise PlanningInputError(
            "request lacks start_state.joint_state with name and position lists"
        ) from exc
    goals = spec.get("goal_constraints")
    if not isinstance(goals, list) or not goals or not isinstance(goals[0], dict):
        raise PlanningInputError("request lacks goal_constraints with joint_constraints")
    constraints = goals[0].get("joint_constraints")
    pose_goal = None
    if not constraints and goals[0].get("position_constraints"):
        from .pose_goal import parse_pose_goal

        goal, pose_goal = None, parse_pose_goal(goals[0], robot)
    elif not isinstance(constraints, list) or not constraints:
        raise PlanningInputError(
            "request goal_constraints[0] has neither joint_constraints nor a pose goal"
        )
    else:
        try:
            names = [c["joint_name"] for c in constraints]
            values = [c["position"] for c in constraints]
        except (KeyError, TypeError) as exc:
            raise PlanningInputError("each joint constraint needs joint_name and position") from exc
        goal_fingers: dict[str, float] = {}
        goal = _joint_values(names, values, "goal_constraints", robot, True, goal_fingers)
        moved = {k: v for k, v in goal_fingers.items() if abs(v - fingers.get(k, v)) > 1e-9}
        if moved or len(set(goal_fingers.values())) > 1:
            values = ", ".join(f"{k} = {v:g}" for k, v in goal_fingers.items())
            raise PlanningInputError(
                f"goal_constraints move the fingers ({values}); the planner holds both at the "
                "start's opening"
            )
        fingers = {**goal_fingers, **fingers}  # a start without fingers takes the goal's
    limit = spec.get("allowed_planning_time")
    finger = fingers.get(FINGER_JOINTS[0], fingers.get(FINGER_JOINTS[1]))
    if len(set(fingers.values())) > 1:
        values = ", ".join(f"{k} = {v:g}" for k, v in fingers.items())
        raise PlanningInputError(
            f"start_state: the fingers differ ({values}); the planner holds both at one opening"
        )
    limit = None if limit is None else time_limit_seconds(limit)
    from .attached import parse_attached

    held = parse_attached(
        spec["start_state"].get("attached_collision_objects"),
        robot,
        start,
        "start_state.attached_collision_objects",
    )
    scaling = (
        scaling_factor(spec.get(f"max_{kind}_scaling_factor"), f"max_{kind}_scaling_factor")
        for kind in ("velocity", "acceleration")
    )
    return Request(start, goal, name, limit, finger, pose_goal, held, *scaling)


def _has_constraints(value) -> bool:
    """Whether a moveit_msgs/Constraints mapping (or a list of them) constrains anything:
    a name alone, or empty lists, do not."""
    if not value:
        return False
    if isinstance(value, list):
        return any(_has_constraints(v) for v in value)
    if isinstance(value, dict):
        return any(bool(v) for k, v in value.items() if k != "name")
    return True


def load_request(path: str | Path, robot: Robot) -> Request:
    """Read a MoveIt motion-plan-request YAML file."""
    return parse_request(read_yaml(path, "request"), robot, Path(path).stem)
