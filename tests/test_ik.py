"""The compiled damped least squares: its pose error and Jacobian are pinocchio's, and its
solutions meet their poses by pinocchio's forward kinematics."""

import numpy as np
import pinocchio as pin
import pytest

from rkhs_planner import ik

FRAMES = ("panda_hand", "panda_hand_tcp")


@pytest.mark.parametrize("frame", FRAMES)
def test_the_solvers_error_and_jacobian_are_pinocchios(robot, frame):
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(frame)
    rng = np.random.default_rng(0)
    for k in range(100):
        q = rng.uniform(robot.lower, robot.upper)
        near = q + rng.normal(0.0, 1e-3, robot.dof)  # small errors, where a solve converges
        target = robot.frame_pose(near if k % 2 else rng.uniform(robot.lower, robot.upper), frame)
        pin.computeJointJacobians(model, data, robot.full_configuration(q))
        pin.updateFramePlacements(model, data)
        err = pin.log6(data.oMf[fid].actInv(target)).vector
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL)[:, : robot.dof]
        assert np.abs(ik.pose_error(robot, q, target, frame) - err).max() < 1e-9
        assert np.abs(ik.frame_jacobian(robot, q, frame) - J).max() < 1e-12


def test_the_error_holds_near_a_half_turn():
    """log3 loses its axis where sin(theta) vanishes; the solver's takes it from the
    symmetric part there."""
    rng = np.random.default_rng(1)
    out = np.empty(6)
    for gap in (0.0, 1e-9, 1e-6, 1e-4, 1e-3):
        for _ in range(20):
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            R, p = pin.exp3((np.pi - gap) * axis), rng.normal(size=3)
            ik._log6(R, p, out)
            assert np.abs(out - pin.log6(pin.SE3(R, p)).vector).max() < 1e-6


def test_a_solve_meets_its_pose_by_pinocchios_kinematics(robot):
    rng = np.random.default_rng(2)
    met = 0
    for _ in range(20):
        goal = rng.uniform(robot.lower, robot.upper)
        target = robot.frame_pose(goal, "panda_hand")
        q0 = np.clip(goal + rng.normal(0.0, 0.3, robot.dof), robot.lower, robot.upper)
        found = ik.damped_least_squares(
            robot, q0, target, "panda_hand", 1e-4, 0.2, 200, position_tol=1e-5, rotation_tol=1e-5
        )
        if found is None or not found[1]:
            continue
        q = found[0]
        assert np.all(q >= robot.lower) and np.all(q <= robot.upper)
        M = robot.frame_pose(q, "panda_hand")
        assert np.linalg.norm(M.translation - target.translation) < 1e-5
        assert np.linalg.norm(pin.log3(M.rotation.T @ target.rotation)) < 2e-5
        met += 1
    assert met >= 15
