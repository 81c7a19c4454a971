"""The goal-set step: a pose goal's end slides along the configurations that meet it."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..problem import Problem
from ..settings import GOAL_STEP
from ..trajectory import KernelTrajectory


def slide_goal(
    problem: Problem, data, traj: KernelTrajectory, times: np.ndarray, grads: np.ndarray, lam
) -> KernelTrajectory:
    """The trajectory's end moved along the self-motion that keeps the pose goal (the null
    space of the frame's Jacobian), down the obstacle cost's gradient with respect to the
    end, then put back on the pose by damped least squares. With xi(t) = start + t (goal -
    start) + f(t) and f(1) = 0, that gradient is sum_i t_i g_i over the functional
    gradient's terms (`grads` at `times`); the step is the kernel step's 1 / `lam`, at most
    GOAL_STEP rad. Unchanged where the pose cannot be re-met. `data` is the planner's
    robot data (scratch)."""
    from ..cartesian import reach

    robot = problem.robot
    goal = problem.pose_goal
    g = times @ grads
    q = traj.goal
    model, pin_data = robot.model, data.data
    fid = model.getFrameId(goal.frame)
    J = pin.computeFrameJacobian(model, pin_data, robot.full_configuration(q), fid, pin.LOCAL)
    J = J[:, : robot.dof]
    step = -(np.eye(robot.dof) - np.linalg.pinv(J) @ J) @ g / lam
    step *= min(1.0, GOAL_STEP / max(np.abs(step).max(), 1e-12))
    moved = reach(robot, np.clip(q + step, robot.lower, robot.upper), goal.frame_target, goal.frame)
    if moved is None or not goal.met_by(robot, moved):
        return traj
    return KernelTrajectory(traj.start, moved, traj.kernel, traj.times, traj.coeffs)
