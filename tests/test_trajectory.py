"""Every trajectory type implements the `Trajectory` protocol, and its parts agree."""

import numpy as np
import pytest

from rkhs_planner.errors import PlanningInputError
from rkhs_planner.kernels import GaussianRBF, MatrixKernel, WaypointMetric
from rkhs_planner.trajectory import KernelTrajectory, PolylineTrajectory, Trajectory

RNG = np.random.default_rng(5)
START, GOAL = RNG.normal(size=7), RNG.normal(size=7)


def kernel_trajectory(scalar):
    """The line from START to GOAL bent by a kernel expansion vanishing at both ends."""
    line = KernelTrajectory.straight(START, GOAL, MatrixKernel.separable(scalar, np.eye(7)))
    bent = line.added(RNG.uniform(0.1, 0.9, 4), RNG.normal(size=(4, 7)))
    ends = np.array([0.0, 1.0])
    held = np.linalg.lstsq(scalar(ends), -bent.deformation(ends), rcond=None)[0]
    return bent.added(ends, held)


TRAJECTORIES = {
    "gaussian": lambda: kernel_trajectory(GaussianRBF(0.2)),
    "waypoints": lambda: kernel_trajectory(WaypointMetric(30)),
    "polyline": lambda: PolylineTrajectory(np.vstack([START, RNG.normal(size=(3, 7)), GOAL])),
}


@pytest.fixture(params=TRAJECTORIES)
def trajectory(request):
    return TRAJECTORIES[request.param]()


def test_each_trajectory_type_is_a_trajectory(trajectory):
    assert isinstance(trajectory, Trajectory)
    assert not isinstance(np.zeros((3, 7)), Trajectory)


def test_sample_is_the_trajectory_at_uniform_times(trajectory):
    t, Q = trajectory.sample(17)
    assert np.array_equal(t, np.linspace(0.0, 1.0, 17))
    assert np.array_equal(Q, trajectory(t))
    assert Q.shape == (17, 7)
    with pytest.raises(PlanningInputError):
        trajectory.sample(1)


def test_the_ends_are_start_and_goal(trajectory):
    assert np.allclose(trajectory([0.0, 1.0]), [trajectory.start, trajectory.goal], atol=1e-9)
    assert np.allclose(trajectory.start, START) and np.allclose(trajectory.goal, GOAL)


def test_the_velocity_is_the_derivative_of_the_positions(trajectory):
    """Away from a polyline's vertices and the waypoints, where the velocity jumps."""
    t, h = np.array([0.137, 0.411, 0.853]), 1e-7
    fd = (trajectory(t + h) - trajectory(t - h)) / (2 * h)
    assert np.allclose(trajectory(t, 1), fd, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("order", [0, 1, 2])
def test_the_compiled_gaussian_path_is_the_kernel_expansion(order):
    """A single-term Gaussian trajectory evaluates in one compiled pass; it agrees with the
    line plus the matrix kernel's own expansion, joints coupled, for every derivative the
    planner takes."""
    B = np.eye(7) + 0.3 * np.ones((7, 7))
    kernel = MatrixKernel.separable(GaussianRBF(0.15), B)
    assert kernel.gaussian_width == 0.15
    assert (kernel + kernel).gaussian_width is None  # a sum of terms takes the general path
    traj = KernelTrajectory.straight(START, GOAL, kernel).added(
        RNG.uniform(0.0, 1.0, 30), RNG.normal(size=(30, 7))
    )
    t = np.linspace(0.0, 1.0, 97)
    general = traj.seed(t, order) + kernel.apply(t, traj.times, traj.coeffs, order)
    assert np.allclose(traj(t, order), general, rtol=1e-12, atol=1e-10)


def test_added_terms_at_coinciding_times_share_one_coefficient():
    """Adding terms merges support times within the merge tolerance into the first of them
    and sums their coefficients; the expansion is the same function."""
    from rkhs_planner.trajectory import MERGE_TOL

    kernel = MatrixKernel.separable(GaussianRBF(0.1), np.eye(7))
    traj = KernelTrajectory.straight(START, GOAL, kernel).added([0.2, 0.6], np.ones((2, 7)))
    more = traj.added([0.6 + 0.5 * MERGE_TOL, 0.4, 0.2], np.full((3, 7), 2.0))
    assert np.array_equal(more.times, [0.2, 0.4, 0.6])
    assert np.array_equal(more.coeffs[:, 0], [3.0, 2.0, 3.0])
    t = np.linspace(0.0, 1.0, 11)
    parts = traj(t) + kernel.apply(t, np.array([0.6, 0.4, 0.2]), np.full((3, 7), 2.0))
    assert np.allclose(more(t), parts, atol=1e-9)


def test_joint_scaling_scales_each_joints_deformation_through_a_coupling():
    """With joints coupled (B not diagonal), scaling joint d's deformation by r_d leaves
    the line and every other joint's deformation as they were, in value and derivatives."""
    A = RNG.normal(size=(7, 7))
    B = 0.5 * np.eye(7) + 0.5 * np.corrcoef(A @ A.T)
    kernel = MatrixKernel.separable(GaussianRBF(0.2), B)
    line = KernelTrajectory.straight(START, GOAL, kernel)
    bent = line.added(RNG.uniform(0.1, 0.9, 5), RNG.normal(size=(5, 7)))
    factors = RNG.uniform(0.0, 1.0, 7)
    scaled = bent.joint_scaled(factors)
    t = np.linspace(0.0, 1.0, 41)
    for order in (0, 1, 2):
        np.testing.assert_allclose(
            scaled.deformation(t, order), bent.deformation(t, order) * factors, atol=1e-10
        )
        np.testing.assert_allclose(
            scaled(t, order) - line(t, order), (bent(t, order) - line(t, order)) * factors,
            atol=1e-10,
        )  # fmt: skip
