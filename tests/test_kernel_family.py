"""The kernel family of the paper's comparisons, and the cost functionals' pieces."""

import numpy as np
import pytest

from rkhs_planner import load_problem
from rkhs_planner.cost import WorkspaceCost, gauss_legendre, quadrature_gradient
from rkhs_planner.kernels import (
    ConstantKernel,
    CubicBSpline,
    Derivative,
    GaussianRBF,
    LaplacianRBF,
    MatrixKernel,
    Product,
    WaypointMetric,
)
from rkhs_planner.problem import SCENES_DIR
from rkhs_planner.trajectory import KernelTrajectory

RNG = np.random.default_rng(11)
KERNELS = {
    "gaussian": GaussianRBF(0.1),
    "laplacian": LaplacianRBF(0.15),
    "bspline": CubicBSpline(10),
    "waypoints": WaypointMetric(40),
    "velocity": Derivative(GaussianRBF(0.2)),
    "sum": GaussianRBF(0.1) + LaplacianRBF(0.3),
    "product": GaussianRBF(0.3) * CubicBSpline(8),
    "scaled": 2.5 * GaussianRBF(0.2),
    "scaled waypoints": WaypointMetric(30) * 0.5,
    "offset": CubicBSpline(8) + 0.5,
    "constant": ConstantKernel(2.0),
    "velocity of a product": Derivative(GaussianRBF(0.3) * GaussianRBF(0.5)),
}
# where the Laplacian's mixed derivative, a Dirac term, would be needed
NO_MIXED = {"laplacian", "sum"}


@pytest.mark.parametrize("name", KERNELS)
def test_gram_is_symmetric_psd(name):
    k = KERNELS[name]
    t = RNG.uniform(0, 1, 40)
    G = k(t, t)
    assert np.allclose(G, G.T, atol=1e-12)
    assert np.linalg.eigvalsh(G).min() > -1e-9 * np.abs(G).max()


@pytest.mark.parametrize("name", KERNELS)
@pytest.mark.parametrize(("ds", "dt"), [(1, 0), (0, 1)])
def test_derivatives_match_finite_differences(name, ds, dt):
    k = KERNELS[name]
    # away from the diagonal and from waypoints/knots, where these kernels have kinks
    s, t, h = np.array([0.113, 0.387, 0.731]), np.array([0.262, 0.588, 0.949]), 1e-6
    if ds:
        fd = (k(s + h, t) - k(s - h, t)) / (2 * h)
    else:
        fd = (k(s, t + h) - k(s, t - h)) / (2 * h)
    assert np.allclose(k(s, t, ds, dt), fd, rtol=1e-5, atol=1e-6 * (1 + np.abs(fd).max()))


@pytest.mark.parametrize("name", KERNELS)
def test_the_gram_of_a_set_with_itself_and_its_diagonal(name):
    k = KERNELS[name]
    t = RNG.uniform(0, 1, 9)
    assert np.array_equal(k(t), k(t, t))
    orders = [(0, 0), (1, 0), (0, 1)] + ([] if name in NO_MIXED else [(1, 1), (2, 1)])
    for ds, dt in orders:
        assert np.allclose(k.diag(t, ds, dt), np.diag(k(t, t, ds, dt)), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", KERNELS)
@pytest.mark.parametrize(("ds", "dt"), [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1)])
def test_apply_is_the_gram_times_the_coefficients(name, ds, dt):
    """Composites apply through their parts (a sum term by term, a scaled kernel through
    its own structure), with derivatives on either argument."""
    k = KERNELS[name]
    s, t, A = RNG.uniform(0, 1, 6), RNG.uniform(0, 1, 5), RNG.normal(size=(5, 3))
    if (ds and dt) and name in NO_MIXED:  # a Dirac term at s = t: refused, never dropped
        with pytest.raises(ValueError, match="mixed derivative"):
            k.apply(s, t, A, ds, dt)
        return
    expected = k(s, t, ds, dt) @ A
    assert np.allclose(k.apply(s, t, A, ds, dt), expected, rtol=1e-10, atol=1e-10)


def test_a_number_scales_or_offsets_a_kernel_like_scikit_learns_constant():
    k, s, t = GaussianRBF(0.2), RNG.uniform(0, 1, 4), RNG.uniform(0, 1, 3)
    for scaled in (3.0 * k, k * 3.0, np.float64(3.0) * k, ConstantKernel(3.0) * k):
        assert isinstance(scaled, Product)
        assert np.allclose(scaled(s, t, 1, 0), 3.0 * k(s, t, 1, 0))
    assert np.allclose((k + 1.0)(s, t), k(s, t) + 1.0)
    assert np.allclose((1.0 + k)(s, t, 0, 1), k(s, t, 0, 1))  # a constant has no slope
    with pytest.raises(ValueError, match=">= 0"):
        -1.0 * k
    with pytest.raises(TypeError, match="kernels and numbers"):
        k * "2"


def test_laplacian_is_exp_of_absolute_difference():
    assert LaplacianRBF(0.5)(0.2, 0.7)[0, 0] == pytest.approx(np.exp(-1.0))


def test_bspline_kernel_reproduces_its_basis_functions():
    k = CubicBSpline(9)
    t = np.linspace(0, 1, 57)
    phi = k.features(t)
    assert np.allclose(phi.sum(axis=1), 1.0)  # partition of unity
    # f = phi_i has coefficient e_i, and <f, k(., t)> = e_i . phi(t) = phi_i(t)
    for i in (0, 4, 8):
        c = np.eye(9)[i]
        assert np.allclose(c @ k.features(t).T, phi[:, i])
    # a kernel section k(., t0) is the basis combination phi(t0) and lies in the span
    t0 = 0.31
    assert np.allclose(k(t, t0)[:, 0], phi @ k.features(t0)[0])


def test_waypoint_kernel_is_chomp_covariant_update():
    """Adding K(., t_j) g_j / lambda at the waypoints is CHOMP's step A^-1 g / eta."""
    n, D = 12, 3
    k = WaypointMetric(n)
    dt = 1.0 / (n + 1)
    Kd = np.eye(n + 1, n) - np.eye(n + 1, n, -1)
    A_chomp = Kd.T @ Kd  # CHOMP's finite-difference metric
    g = RNG.normal(size=(n, D))
    eta = 50.0
    kernel = MatrixKernel.separable(k, np.eye(D))
    traj = KernelTrajectory.straight(np.zeros(D), np.ones(D), kernel)
    lam = eta * dt**2  # chomp_options' mapping of CHOMP units
    stepped = traj.added(k.times, -g * dt / lam)  # dt-weighted gradient, as the integral cost
    expected = traj(k.times) - np.linalg.solve(A_chomp, g) / eta
    assert np.allclose(stepped(k.times), expected)
    # ends stay where they were and the trajectory is linear between waypoints
    assert np.allclose(stepped([0.0, 1.0]), traj([0.0, 1.0]))
    mid = 0.5 * (k.times[3] + k.times[4])
    assert np.allclose(stepped([mid])[0], 0.5 * (stepped(k.times[3:5]).sum(axis=0)))


def test_waypoint_metric_approximates_greens_function():
    k = WaypointMetric(199)
    s, t = np.array([0.25, 0.5]), np.array([0.5, 0.75])
    green = np.minimum.outer(s, t) * (1 - np.maximum.outer(s, t))
    assert np.allclose(k(s, t), green, atol=1e-3)


@pytest.mark.parametrize("n", [1, 3, 5, 20])
def test_gauss_legendre_is_exact_up_to_its_degree(n):
    t, w = gauss_legendre(n)
    assert np.all((t > 0) & (t < 1)) and w.sum() == pytest.approx(1.0)
    for degree in range(2 * n):
        assert np.dot(w, t**degree) == pytest.approx(1.0 / (degree + 1), rel=1e-10)
    if n <= 5:  # and not beyond: t^(2n) is integrated with a visible error
        assert abs(np.dot(w, t ** (2 * n)) - 1.0 / (2 * n + 1)) > 1e-8


def test_the_laplacian_mixed_derivative_is_refused_not_truncated():
    with pytest.raises(ValueError, match="Dirac"):
        Derivative(LaplacianRBF(0.1))
    for inside in (GaussianRBF(0.1) + LaplacianRBF(0.1), 2.0 * LaplacianRBF(0.1)):
        with pytest.raises(ValueError, match="Dirac"):
            Derivative(inside)
    with pytest.raises(ValueError, match="Dirac"):
        LaplacianRBF(0.1)(np.array([0.2]), np.array([0.3]), 1, 1)
    assert np.isfinite(LaplacianRBF(0.1)(np.array([0.2]), np.array([0.3]), 1, 0)).all()


def test_the_quadrature_gradient_is_the_cost_gradient_with_the_speed_frozen():
    """At each Gauss-Legendre node of the straight line through the counter-top obstacles,
    the gradient is w_i |xi'(t_i)| times the configuration gradient of the summed cost
    (central differences; the speed weight held at its value)."""
    problem = load_problem(request=SCENES_DIR / "countertop" / "request01.yaml")
    robot, start, goal = problem.robot, problem.start, problem.goal
    workspace = WorkspaceCost(robot, problem.scene, start, goal, margin=0.04, ramp=0.15)
    t, w = gauss_legendre(20)
    Q = start + np.outer(t, goal - start)
    samples = workspace.evaluate(t, robot.joint_placements(Q))
    speed = np.full(t.size, np.linalg.norm(goal - start))
    rows = np.arange(t.size)
    grads = quadrature_gradient(workspace, samples, rows, Q, w, speed)
    costly = np.flatnonzero(samples.cost.sum(axis=1) > 0)
    assert costly.size >= 3 and np.all(grads[samples.cost.sum(axis=1) == 0] == 0)

    def cost(k, q):
        return workspace.evaluate(t[[k]], robot.joint_placements(q[None])).cost.sum()

    h = 1e-6
    for k in costly:
        fd = [(cost(k, Q[k] + h * e) - cost(k, Q[k] - h * e)) / (2 * h) for e in np.eye(7)]
        expected = w[k] * speed[k] * np.array(fd)
        assert np.allclose(grads[k], expected, rtol=1e-4, atol=1e-6 * np.abs(expected).max())


@pytest.mark.parametrize("scene_kind", ["countertop", "empty"])
def test_the_workspace_terms_are_each_spheres_nearest_object_and_each_self_pairs_gap(
    scene_kind,
):
    """`WorkspaceCost` measures every term in one compiled call; each sphere's term is its
    distance to the nearest object by the scene's own `sphere_distances` wherever that is
    within the margin (farther ones may read inf: culled), and each self term is the
    robot's own `self_distances` gap."""
    from rkhs_planner.scene import Scene

    base = load_problem(request=SCENES_DIR / "countertop" / "request01.yaml")
    scene = base.scene if scene_kind == "countertop" else Scene(())
    robot, margin = base.robot, 0.04
    workspace = WorkspaceCost(robot, scene, base.start, base.goal, margin=margin, ramp=0.15)
    Q = base.start + np.outer(np.linspace(0.0, 1.0, 30), base.goal - base.start)
    d, _, _, second = workspace._distances(robot.joint_placements(Q))
    C = robot.sphere_centers(Q)
    M = len(robot.spheres)
    exact, _, _ = scene.sphere_distances(C, robot.spheres.radius)
    near = exact < margin
    moving = robot.spheres.joint > 0
    assert np.array_equal(d[:, :M][near & moving], exact[near & moving])
    assert np.all(d[:, :M][~near] >= margin) and np.all(second[:, :M] == -1)
    joint, centre, _ = robot.link_balls
    gap, _, pair = robot.self_distances(
        C, robot.points(robot.joint_placements(Q), joint, centre), margin
    )
    assert np.array_equal(np.where(pair >= 0, gap, np.inf), d[:, M:])
    assert (scene_kind == "empty") == (not near.any()) == bool(np.all(np.isinf(d[:, :M])))
