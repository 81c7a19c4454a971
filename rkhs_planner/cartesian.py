"""Straight hand motions (approach, retreat, lift): the frame moves along one of its own
axes with its orientation held, solved as a chain of poses by damped least squares, then
certified like any trajectory."""

from __future__ import annotations

import time
from collections.abc import Iterator

import numpy as np
import pinocchio as pin

from .errors import PlanningInputError
from .ik import damped_least_squares
from .result import PlanResult
from .robot import Robot
from .settings import CARTESIAN_MAX_JOINT_STEP as MAX_JOINT_STEP
from .settings import CARTESIAN_POSE_TOL as POSE_TOL
from .settings import CARTESIAN_STEP as STEP
from .settings import (
    REACH_DAMPING,
    REACH_STEP,
    RETREAT_CHAIN_LENGTH,
    RETREAT_CHAIN_STEP,
    RETREAT_CHAIN_TOL,
)
from .threads import one_blas_thread


def reach(
    robot: Robot,
    q: np.ndarray,
    target: pin.SE3,
    frame: str,
    iterations: int = 100,
    tol: float = POSE_TOL,
) -> np.ndarray | None:
    """A configuration near q with `frame` at `target` (within `tol`, the norm of the 6-D
    pose error): damped least squares from q (`ik.damped_least_squares`), in steps of at
    most REACH_STEP rad (grasps sit near wrist singularities, where undamped steps leap),
    held within the joint limits. None if the pose is not reached, or once the error has
    stalled (on the MBM sample no retreat that stalled so went on to converge)."""
    if not robot.model.existFrame(frame):
        return None
    found = damped_least_squares(
        robot,
        np.array(q, dtype=float),
        target,
        frame,
        REACH_DAMPING,
        REACH_STEP,
        iterations,
        pose_tol=tol,
    )
    return found[0] if found is not None and found[1] else None


def _along_axis(
    robot: Robot, q0: np.ndarray, frame: str, axis: np.ndarray, distances, tol: float
) -> Iterator[tuple[float, np.ndarray | None]]:
    """(s, q) for each s of `distances` (m, increasing): q puts `frame` s along the unit
    `axis` (in the frame's own coordinates at q0), orientation held, within `tol`
    (`reach`), solved from the q before; None where that pose is not reached, and then no
    more."""
    M0 = robot.frame_pose(q0, frame)
    q = q0
    for s in distances:
        q = reach(robot, q, M0 * pin.SE3(np.eye(3), s * axis), frame, tol=tol)
        yield s, q
        if q is None:
            return


def retreat_chain(
    robot: Robot,
    q: np.ndarray,
    distance: float = RETREAT_CHAIN_LENGTH,
    step: float = RETREAT_CHAIN_STEP,
    frame: str = "panda_hand_tcp",
) -> np.ndarray:
    """Configurations (N, dof) from q (the first) with `frame` backed off along its own -z
    (the approach axis of a grasp) by `step`, 2 `step`, ... up to `distance`, orientation
    held to RETREAT_CHAIN_TOL, each solved from the one before: the poses reached, in
    order, up to the first that is not (only q where the frame is missing). A cheap,
    loose chain for a sampler's tree; `straight_path` is the exact straight motion."""
    chain = [np.asarray(q, dtype=float)]
    if not robot.model.existFrame(frame):
        return np.array(chain)
    n = int(np.floor(distance / step + 1e-9))
    back = np.array([0.0, 0.0, -1.0])
    for _, found in _along_axis(
        robot, chain[0], frame, back, step * np.arange(1, n + 1), RETREAT_CHAIN_TOL
    ):
        if found is None:
            break
        chain.append(found)
    return np.array(chain)


def straight_path(
    robot: Robot,
    q0: np.ndarray,
    distance: float,
    frame: str = "panda_hand",
    axis=(0.0, 0.0, 1.0),
    step: float = STEP,
) -> np.ndarray:
    """Configurations (N, dof) from q0 that move `frame` `distance` m along `axis` (in the
    frame's own coordinates at q0; +z of panda_hand points out of the palm), orientation
    held, one every `step` m or less. PlanningInputError where a pose is out of reach, past
    a joint limit, or behind a singularity (a joint jump over MAX_JOINT_STEP)."""
    axis = np.asarray(axis, dtype=float)
    if axis.shape != (3,) or not np.all(np.isfinite(axis)) or np.linalg.norm(axis) < 1e-9:
        raise PlanningInputError(f"straight motion axis must be a nonzero 3-vector, got {axis}")
    if not (np.isfinite(distance) and distance > 0 and np.isfinite(step) and step > 0):
        raise PlanningInputError(
            f"straight motion needs a positive distance and step, got {distance}, {step}"
        )
    if not robot.model.existFrame(frame):
        raise PlanningInputError(f"no frame {frame!r} in the robot model")
    q0 = robot.check_configuration(q0, "straight motion start")
    axis = axis / np.linalg.norm(axis)
    n = max(1, int(np.ceil(distance / step)))
    path = [q0]
    distances = np.linspace(0.0, distance, n + 1)[1:]
    for s, q in _along_axis(robot, q0, frame, axis, distances, POSE_TOL):
        if q is None:
            raise PlanningInputError(
                f"{frame} cannot move {distance:g} m straight: the pose {s:.3f} m along is "
                "out of reach within the joint limits"
            )
        if np.abs(q - path[-1]).max() > MAX_JOINT_STEP:
            raise PlanningInputError(
                f"{frame} cannot move {distance:g} m straight: a singularity {s:.3f} m along"
            )
        path.append(q)
    return np.array(path)


@one_blas_thread
def plan_straight(
    problem_or_robot,
    scene=None,
    start: np.ndarray | None = None,
    distance: float = 0.1,
    frame: str = "panda_hand",
    axis=(0.0, 0.0, 1.0),
) -> PlanResult:
    """The straight motion (`straight_path`) as a plan: a PlanResult on the polyline
    through its poses, successful only if that polyline is certified collision-free
    against `scene` (`CollisionChecker.check_path`). Give a Problem (its robot, scene and
    start) or a robot, a scene and a start."""
    from .trajectory import PolylineTrajectory, arc_times
    from .validation import CollisionChecker

    t0 = time.perf_counter()
    if scene is None:
        robot, scene, start = problem_or_robot.robot, problem_or_robot.scene, problem_or_robot.start
    else:
        robot = problem_or_robot
    Q = straight_path(robot, start, distance, frame, axis)
    report = CollisionChecker(robot, scene).check_path(arc_times(Q), Q, Q[0], Q[-1])
    return PlanResult(
        success=report.ok,
        status="success" if report.ok else "collision",
        message=report.reason,
        trajectory=PolylineTrajectory(Q),  # type: ignore[arg-type]
        joint_names=robot.joint_names,
        planning_time=time.perf_counter() - t0,
        validation=report,
        seed_kind="straight hand motion",
    )
