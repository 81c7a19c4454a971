"""Inverse kinematics of one frame pose: damped least squares on pinocchio's pose error."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from .robot import Robot
from .settings import IK_STALL_AFTER as STALL_AFTER
from .settings import IK_STALL_GAIN as STALL_GAIN
from .settings import IK_STALL_SPAN as STALL_SPAN


def damped_least_squares(
    robot: Robot,
    q: np.ndarray,
    target: pin.SE3,
    frame: str,
    done: Callable[[np.ndarray], bool],
    damping: float,
    max_step: float,
    iterations: int,
) -> tuple[np.ndarray, bool] | None:
    """Move `frame` toward `target` from configuration q: each step solves the frame's 6-D
    error log6(M^-1 target) (in the frame's own coordinates) by damped least squares, is
    cut to at most `max_step` rad on every joint and clipped to the joint limits.

    (q, True) once `done(error)`, (q, False) after `iterations` steps; None once the error
    has stalled (after STALL_AFTER steps, less than 1% smaller than STALL_SPAN steps
    before: held at a joint limit)."""
    model = robot.model
    data = model.createData()
    fid = model.getFrameId(frame)
    norms: list[float] = []
    damped = damping * np.eye(6)
    for k in range(iterations):
        pin.computeJointJacobians(model, data, robot.full_configuration(q))  # one kinematics
        pin.updateFramePlacements(model, data)  # pass serves the error and the Jacobian
        err = pin.log6(data.oMf[fid].actInv(target)).vector
        if done(err):
            return q, True
        norms.append(float(np.linalg.norm(err)))
        if k >= STALL_AFTER and norms[-1] > STALL_GAIN * norms[-1 - STALL_SPAN]:
            return None
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL)[:, : robot.dof]
        step = J.T @ np.linalg.solve(J @ J.T + damped, err)
        step *= min(1.0, max_step / max(np.abs(step).max(), 1e-12))
        q = np.clip(q + step, robot.lower, robot.upper)
    return q, False
