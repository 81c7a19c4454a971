"""Manipulation tasks as chains of certified, timed steps: pick and place.

Each step is a plan of its own (free-space plans by the RKHS multi-start, straight hand
motions by `cartesian.plan_straight`) with the robot as it is in that step (holding the
object or not) and the scene as it is then (the object on the counter, in the hand, or put
down). A step counts only when its timed motion is certified (`timing.certified_timing`);
the first step that fails ends the task with its reason.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .api import plan, pose_goal_configuration
from .attached import HeldObject, attach, held_from_scene, held_in_world
from .cartesian import plan_straight
from .errors import PlanningInputError
from .pose_goal import PoseGoal
from .problem import Problem
from .result import PlanResult
from .robot import Robot
from .scene import Scene, SceneObject
from .settings import GRASP_DEPTH
from .threads import one_blas_thread
from .timing import CertifiedTiming, certified_timing

TCP = "panda_hand_tcp"  # the point between the finger pads
HAND = "panda_hand"
TOUCH_LINKS = ("panda_hand", "panda_leftfinger", "panda_rightfinger")
# Hand orientations tried for a top grasp: z down, then turned about the vertical (rad)
YAWS = (0.0, 0.5 * np.pi, -0.5 * np.pi, np.pi)


@dataclass(frozen=True)
class TaskStep:
    """One step: its name, the robot and scene it moved in, the object it held (if any),
    the plan and its certified timing."""

    name: str
    robot: Robot
    scene: Scene
    held: HeldObject | None
    result: PlanResult
    timing: CertifiedTiming | None

    @property
    def success(self) -> bool:
        """The step was planned and its timed motion certified."""
        return self.result.success and self.timing is not None


@dataclass
class TaskResult:
    """The steps planned, in order; success only if every step is certified and timed."""

    success: bool
    message: str
    steps: list[TaskStep] = field(default_factory=list)
    planning_time: float = 0.0  # s, every step's plan, IK and timing included

    @property
    def motion_time(self) -> float:
        """Seconds of motion over the timed steps."""
        return float(sum(s.timing.timed.duration for s in self.steps if s.timing is not None))

    def table(self) -> str:
        """One line per step: status, planning and motion time, certified clearance."""
        lines = [
            f"{'step':<22} {'status':<10} {'plan (ms)':>10} {'motion (s)':>10} {'clear (mm)':>10}"
        ]
        for s in self.steps:
            motion = s.timing.timed.duration if s.timing is not None else float("nan")
            clear = (
                s.timing.certificate.certified_clearance if s.timing is not None else np.nan
            ) * 1e3
            lines.append(
                f"{s.name:<22} {s.result.status:<10} {s.result.planning_time * 1e3:>10.1f} "
                f"{motion:>10.3f} {clear:>10.2f}"
            )
        return "\n".join(lines)


def top_grasp_pose(part: SceneObject, yaw: float, height: float = 0.0) -> pin.SE3:
    """The TCP pose of a grasp from above: z down, the pads GRASP_DEPTH below the part's
    top (at most to its centre), turned by `yaw` about the vertical, `height` m higher."""
    top = part.translation[2] + part.half_extents[2]
    z = max(top - GRASP_DEPTH, part.translation[2]) + height
    R = pin.utils.rotate("z", yaw) @ np.diag([1.0, -1.0, -1.0])
    return pin.SE3(R, np.array([part.translation[0], part.translation[1], z]))


@one_blas_thread
def pick_and_place(
    scene: Scene,
    start: np.ndarray,
    object_id: str,
    place_xy,
    *,
    robot: Robot,
    approach: float = 0.10,
    lift: float = 0.10,
) -> TaskResult:
    """Pick the upright object `object_id` from above and put it down with its centre at
    `place_xy` (x, y in m; the height it had): to the pre-grasp pose `approach` m above
    the grasp, approach, grasp (the object becomes the hand's, touching the hand and
    fingers only), lift by `lift`, carry to the pre-place pose, place, let go, retreat."""
    t0 = time.perf_counter()
    steps: list[TaskStep] = []
    parts = [o for o in scene.objects if o.name == object_id or o.name.startswith(object_id + "/")]
    if not parts:
        raise PlanningInputError(f"scene has no object {object_id!r}")
    if len(parts) != 1 or parts[0].kind not in ("box", "cylinder"):
        raise PlanningInputError(f"{object_id!r}: a top grasp needs one box or cylinder")
    part = parts[0]
    place = np.asarray(place_xy, dtype=float)
    if place.shape != (2,) or not np.all(np.isfinite(place)):
        raise PlanningInputError(f"place position must be finite (x, y), got {place_xy!r}")
    start = robot.check_configuration(start, "start")
    placed_part = dataclasses.replace(
        part, translation=np.array([place[0], place[1], part.translation[2]])
    )

    def finish(message: str) -> TaskResult:
        ok = not message
        return TaskResult(ok, message, steps, time.perf_counter() - t0)

    def step(name, robot_, scene_, held, result, start_, goal_) -> bool:
        timing = None
        if result.success:
            problem = Problem(robot_, scene_, start_, goal_)
            try:
                timing = certified_timing(problem, result)
            except RuntimeError as exc:
                result.message = f"timing failed: {exc}"
        steps.append(TaskStep(name, robot_, scene_, held, result, timing))
        return steps[-1].success

    def free_plan(name, robot_, scene_, held, q0, target: pin.SE3):
        goal = PoseGoal.at(TCP, target)
        try:
            q1 = pose_goal_configuration(robot_, scene_, q0, goal)
        except PlanningInputError as exc:
            return None, f"{name}: {exc}"
        result = plan(Problem(robot_, scene_, q0, q1, name=name, pose_goal=goal))
        q1 = result.trajectory.goal  # another IK solution where the nearest was unreachable
        if not step(name, robot_, scene_, held, result, q0, q1):
            return None, f"{name}: {result.message}"
        return q1, ""

    def straight(name, robot_, scene_, held, q0, distance, down: bool):
        axis = (0.0, 0.0, 1.0 if down else -1.0)  # the TCP's z points down in a top grasp
        try:
            result = plan_straight(robot_, scene_, q0, distance, TCP, axis)
        except PlanningInputError as exc:
            return None, f"{name}: {exc}"
        q1 = result.trajectory.goal
        if not step(name, robot_, scene_, held, result, q0, q1):
            return None, f"{name}: {result.message}"
        return q1, ""

    reason = ""
    for yaw in YAWS:  # the first hand orientation whose pre-grasp and approach both work
        steps.clear()
        q, reason = free_plan(
            "to pre-grasp", robot, scene, None, start, top_grasp_pose(part, yaw, approach)
        )
        if q is None:
            continue
        q, reason = straight("approach", robot, scene, None, q, approach, down=True)
        if q is not None:
            break
    else:
        return finish(reason)
    held = held_from_scene(robot, q, [part], HAND, TOUCH_LINKS)
    holding, carried_scene = attach(robot, [held]), scene.remove(part.name)
    q, reason = straight("lift", holding, carried_scene, held, q, lift, down=False)
    if q is None:
        return finish(reason)
    target = top_grasp_pose(placed_part, yaw, approach)
    q, reason = free_plan("carry", holding, carried_scene, held, q, target)
    if q is None:
        return finish(reason)
    q, reason = straight("place", holding, carried_scene, held, q, approach, down=True)
    if q is None:
        return finish(reason)
    put = held_in_world(holding, q, held)[0]
    after = Scene(carried_scene.objects + (put,), carried_scene.name)
    q, reason = straight("retreat", robot, after, None, q, approach, down=False)
    return finish(reason if q is None else "")
