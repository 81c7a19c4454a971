import numpy as np
import pytest

from rkhs_planner import kernels
from rkhs_planner.kernels import CubicBSpline, GaussianRBF, MatrixKernel, correlation
from rkhs_planner.trajectory import KernelTrajectory, waypoint_smoothness

RNG = np.random.default_rng(3)


@pytest.fixture
def coupled():
    A = RNG.normal(size=(7, 7))
    return MatrixKernel.separable(GaussianRBF(0.15), correlation(A @ A.T + 7 * np.eye(7)))


def test_gaussian_gram_is_symmetric_psd():
    t = RNG.uniform(0, 1, 40)
    G = GaussianRBF(0.1)(t, t)
    assert np.allclose(G, G.T)
    assert np.linalg.eigvalsh(G).min() > -1e-10


def test_gaussian_is_exp_minus():
    k = GaussianRBF(0.2)
    assert k(0.0, 0.2)[0, 0] == pytest.approx(np.exp(-0.5))
    assert k(0.3, 0.3)[0, 0] == 1.0


@pytest.mark.parametrize(("ds", "dt"), [(1, 0), (0, 1), (1, 1), (2, 0), (2, 1)])
def test_gaussian_derivatives_match_finite_differences(ds, dt):
    k = GaussianRBF(0.13)
    s, t, h = RNG.uniform(0, 1, 5), RNG.uniform(0, 1, 4), 1e-5
    if ds > 0:
        fd = (k(s + h, t, ds - 1, dt) - k(s - h, t, ds - 1, dt)) / (2 * h)
    else:
        fd = (k(s, t + h, ds, dt - 1) - k(s, t - h, ds, dt - 1)) / (2 * h)
    assert np.allclose(k(s, t, ds, dt), fd, atol=1e-5 * np.abs(fd).max())


@pytest.mark.parametrize(
    "kernel",
    [
        GaussianRBF(0.1),
        kernels.LaplacianRBF(0.1),
        kernels.CubicBSpline(12),
        kernels.WaypointMetric(),
    ],
)
@pytest.mark.parametrize("rows", [3, kernels.VECTOR_APPLY])  # the compiled and the numpy Gaussian
@pytest.mark.parametrize("ds", [0, 1, 2])
def test_apply_is_the_kernel_times_the_coefficients(kernel, rows, ds):
    """How every trajectory is evaluated: k.apply(s, t, A, ds) = k(s, t, ds) @ A, however
    it is computed (compiled loops, numpy, through A^-1 for the waypoint kernel)."""
    s, t = RNG.uniform(0, 1, rows), RNG.uniform(0, 1, 9)
    A = RNG.normal(size=(9, 7))
    assert np.allclose(kernel.apply(s, t, A, ds), kernel(s, t, ds) @ A, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("rows", [3, kernels.VECTOR_APPLY])  # compiled and numpy
@pytest.mark.parametrize("order", [0, 1, 2])
def test_a_gaussian_trajectory_is_its_line_plus_its_deformation(coupled, rows, order):
    """The fast evaluation of a Gaussian kernel trajectory (one compiled pass, or numpy
    for large products) is the straight line plus the kernel expansion, term by term."""
    start, goal = RNG.uniform(-1, 1, 7), RNG.uniform(-1, 1, 7)
    times, coeffs = RNG.uniform(0, 1, 9), RNG.normal(size=(9, 7))
    traj = KernelTrajectory(start, goal, coupled, times, coeffs)
    t = RNG.uniform(0, 1, rows)
    expected = traj.seed(t, order) + traj.deformation(t, order)
    assert np.allclose(traj(t, order), expected, rtol=1e-10, atol=1e-10)


def test_matrix_kernel_gram_is_symmetric_psd(coupled):
    t = RNG.uniform(0, 1, 12)
    G = coupled(t)
    assert G.shape == (84, 84)
    assert np.allclose(G, G.T)
    assert np.linalg.eigvalsh(G).min() > -1e-9


def test_matrix_kernel_call_is_the_block_gram(coupled):
    """K(S, T) holds k(s_i, t_j) B at rows (i, d), columns (j, e); K(S) is K(S, S), the
    same matrix `gram` returns."""
    s, t = RNG.uniform(0, 1, 4), RNG.uniform(0, 1, 3)
    G = coupled(s, t, 1, 0)
    k, B = coupled.scalar, coupled.coupling
    assert G.shape == (28, 21)
    assert np.allclose(G[7 * 2 + 3, 7 * 1 + 5], k(s, t, 1, 0)[2, 1] * B[3, 5])
    assert np.array_equal(coupled(s), coupled(s, s))
    assert np.array_equal(coupled.gram(s, t), coupled(s, t))
    assert np.allclose(coupled.diag(s), np.diag(coupled(s)))


def test_matrix_kernel_entries_are_the_joint_evaluations_gram(coupled):
    s, i = RNG.uniform(0, 1, 5), np.array([0, 3, 3, 6, 1])
    t, j = RNG.uniform(0, 1, 2), np.array([2, 4])
    assert np.allclose(
        coupled.entries(s, i, t, j),
        coupled(s, t)[np.ix_(7 * np.arange(5) + i, 7 * np.arange(2) + j)],
    )
    assert np.allclose(
        coupled.entries(s, i), coupled(s)[np.ix_(7 * np.arange(5) + i, 7 * np.arange(5) + i)]
    )


def test_a_sum_of_matrix_kernels_has_no_single_scalar_kernel(coupled):
    both = coupled + MatrixKernel.separable(CubicBSpline(8), np.eye(7))
    t = RNG.uniform(0, 1, 6)
    assert np.allclose(both(t), coupled(t) + np.kron(CubicBSpline(8)(t), np.eye(7)))
    with pytest.raises(ValueError, match="2 terms"):
        _ = both.scalar
    with pytest.raises(ValueError, match="2 terms"):
        _ = both.coupling


def test_reproducing_property(coupled):
    """<f, K(., t) y>_H = y^T f(t) for f = sum_i K(., t_i) a_i."""
    ti, a = RNG.uniform(0, 1, 6), RNG.normal(size=(6, 7))
    t, y = 0.37, RNG.normal(size=7)
    traj = KernelTrajectory(np.zeros(7), np.zeros(7), coupled, ti, a)
    both = traj.added([t], [y])
    # ||f + g||^2 = ||f||^2 + 2 <f, g> + ||g||^2 with g = K(., t) y
    g_norm2 = y @ coupled.block([t], [t])[0, 0] @ y
    inner = 0.5 * (both.norm2() - traj.norm2() - g_norm2)
    assert inner == pytest.approx(y @ traj.deformation([t])[0], rel=1e-9)


def test_trajectory_velocity_matches_finite_difference(coupled):
    traj = KernelTrajectory(
        RNG.normal(size=7),
        RNG.normal(size=7),
        coupled,
        RNG.uniform(0, 1, 5),
        RNG.normal(size=(5, 7)),
    )
    t, h = np.array([0.1, 0.5, 0.8]), 1e-6
    assert np.allclose(traj(t, 1), (traj(t + h) - traj(t - h)) / (2 * h), atol=1e-6)


def test_added_merges_coincident_support(coupled):
    traj = KernelTrajectory.straight(np.zeros(7), np.ones(7), coupled)
    traj = traj.added([0.5, 0.2], np.ones((2, 7))).added([0.5], np.ones((1, 7)))
    assert traj.support_size == 2
    assert np.allclose(traj.coeffs[traj.times == 0.5], 2.0)


def test_straight_line_has_zero_smoothness_cost():
    t = np.linspace(0, 1, 100)
    assert waypoint_smoothness(np.outer(t, np.ones(7))) == pytest.approx(0.0, abs=1e-9)
    assert waypoint_smoothness(np.outer(np.sin(3 * t), np.ones(7))) > 1.0
