"""The motions as drawn: sampled joint paths, where the robot's frames go along them, the
straight-line seed and the kernel support times."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..optimizer import PlannerOptions, make_kernel
from ..problem import Problem
from ..result import PlanResult
from ..robot import Robot
from ..trajectory import KernelTrajectory
from .colors import SEED_COLOR, Color

END_EFFECTOR_FRAME = "panda_hand_tcp"
TRACE_SAMPLES = 200

TraceSource = Callable[..., np.ndarray] | np.ndarray
Overlay = tuple[str, Color, TraceSource]


def joint_path(source: TraceSource, n: int = TRACE_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Times on [0, 1] and arm configurations (T, D) of a trajectory callable or an array.

    A callable is sampled at n uniform times (`traj(t) -> (len(t), D)`); an array holds
    uniform samples of the whole motion from start to goal.
    """
    if callable(source):
        t = np.linspace(0.0, 1.0, n)
        Q = np.asarray(source(t), dtype=float)
    else:
        Q = np.asarray(source, dtype=float)
        if Q.ndim != 2 or len(Q) < 2:
            raise ValueError(f"a trace needs a (T, D) array with T >= 2, got shape {Q.shape}")
        t = np.linspace(0.0, 1.0, len(Q))
    if not np.all(np.isfinite(Q)):
        raise ValueError("trace configurations contain NaN or infinite values")
    return t, Q


def frame_positions(robot: Robot, Q: np.ndarray, frame: str = END_EFFECTOR_FRAME) -> np.ndarray:
    """World positions (T, 3) of a robot frame along arm configurations Q (T, 7)."""
    model = robot.model
    data = model.createData()
    fid = model.getFrameId(frame)
    if fid >= model.nframes:
        raise ValueError(f"the robot has no frame {frame!r}")
    out = np.empty((len(Q), 3))
    for k, q in enumerate(robot.full_configuration(np.atleast_2d(Q))):
        pin.framesForwardKinematics(model, data, q)
        out[k] = data.oMf[fid].translation
    return out


def joint_positions(robot: Robot, Q: np.ndarray) -> np.ndarray:
    """World positions (T, njoints, 3) of every joint origin along Q (T, 7)."""
    model = robot.model
    data = model.createData()
    out = np.empty((len(Q), model.njoints, 3))
    for k, q in enumerate(robot.full_configuration(np.atleast_2d(Q))):
        pin.forwardKinematics(model, data, q)
        out[k] = [m.translation for m in data.oMi]
    return out


def straight_line(problem: Problem) -> KernelTrajectory:
    """The planner's seed: the straight line in joint space from start to goal, in the
    default planner's kernel with no support yet."""
    kernel = make_kernel(problem, PlannerOptions())
    return KernelTrajectory.straight(problem.start, problem.goal, kernel)


def seed_overlay(problem: Problem) -> Overlay:
    """The straight-line seed as an overlay, in grey, to compare the plan with."""
    return ("straight-line seed", SEED_COLOR, straight_line(problem))


def support_times(result: PlanResult) -> np.ndarray:
    """Distinct times at which the optimizer placed kernel centres (sorted)."""
    if result.support_points:
        times = np.array([t for t, _ in result.support_points], dtype=float)
    else:
        times = np.asarray(result.trajectory.times, dtype=float)
    return np.unique(np.round(times, 9))
