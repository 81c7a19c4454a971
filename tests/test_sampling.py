"""RRT-Connect (OMPL) on the planner's collision model, and kernel seeds from its paths.

The MotionBenchMaker samples come from the repo (conftest's `mbm_dir`).
"""

import numpy as np
import pytest

from rkhs_planner import PlannerOptions, PlanResult, load_problem
from rkhs_planner.errors import PlanningInputError
from rkhs_planner.optimizer import make_kernel
from rkhs_planner.sampling import StateChecker, kernel_seed, rrt_connect, via_points
from rkhs_planner.trajectory import PolylineTrajectory, arc_times
from rkhs_planner.validation import CollisionChecker

MBM_SAMPLES = [("table_pick", 1), ("bookshelf_small", 1)]
MBM_FINGER = 0.065


def mbm_problem(mbm_dir, cls: str, i: int):
    folder = mbm_dir / cls
    return load_problem(folder / f"scene{i:04d}.yaml", folder / f"request{i:04d}.yaml", MBM_FINGER)


def assert_sound(problem, result):
    """Solved, ends on start and goal, every vertex free, and judged by the dense check."""
    assert result.solved, result.message
    W = result.waypoints
    assert np.array_equal(W[0], problem.start) and np.array_equal(W[-1], problem.goal)
    checker = CollisionChecker(problem.robot, problem.scene)
    assert all(checker.state_is_free(q)[0] for q in W)
    assert np.all(W >= problem.robot.lower) and np.all(W <= problem.robot.upper)
    report = checker.check(PolylineTrajectory(W))
    assert result.validation is not None
    assert (result.validation.ok, result.validation.reason) == (report.ok, report.reason)
    assert result.success == report.ok


@pytest.fixture(scope="module")
def countertop_runs():
    problem = load_problem()
    return problem, rrt_connect(problem, seed=1), rrt_connect(problem, seed=1)


def test_rrt_connect_solves_countertop(countertop_runs):
    problem, result, _ = countertop_runs
    assert_sound(problem, result)
    assert result.success, result.message
    assert result.planning_time > 0 and result.motion_checks > 0


def test_rrt_connect_is_deterministic_for_a_seed(countertop_runs):
    _, a, b = countertop_runs
    assert np.array_equal(a.waypoints, b.waypoints)
    assert np.array_equal(a.raw_waypoints, b.raw_waypoints)


@pytest.mark.parametrize("cls,i", MBM_SAMPLES, ids=lambda v: str(v))
def test_rrt_connect_solves_mbm_samples(mbm_dir, cls, i):
    problem = mbm_problem(mbm_dir, cls, i)
    a = rrt_connect(problem, seed=1)
    assert_sound(problem, a)
    assert a.success, a.message
    b = rrt_connect(problem, seed=1)
    assert np.array_equal(a.waypoints, b.waypoints)


def test_a_state_budget_ends_the_search_the_same_way_under_any_load(mbm_dir):
    """The last resort's budget is counted in state checks: the search stops within one
    motion past it, and a seeded search that runs out gives the same tree twice."""
    problem = mbm_problem(mbm_dir, "bookshelf_tall", 2)  # RRT-Connect finds no path in 10 s
    runs = [rrt_connect(problem, seed=3, max_states=20_000) for _ in range(2)]
    for r in runs:
        assert not r.solved and "20000 state checks" in r.message
        assert 20_000 <= r.state_checks < 21_000
    assert runs[0].state_checks == runs[1].state_checks
    assert runs[0].motion_checks == runs[1].motion_checks
    with pytest.raises(PlanningInputError):
        rrt_connect(problem, max_states=0)


def test_motion_check_resolution_finds_a_thin_collision():
    """A motion whose ends are free but whose middle collides is rejected."""
    problem = load_problem()
    checker = CollisionChecker(problem.robot, problem.scene)
    states = StateChecker(checker)
    line = PolylineTrajectory(np.stack([problem.start, problem.goal]))
    assert not checker.check(line).ok  # the straight line goes through the cereal box
    assert not states.motion_free(problem.start, problem.goal)
    assert states.motion_free(problem.start, problem.start + 1e-3)


def test_the_sampler_judges_states_as_the_planner_does():
    """OMPL's state check and the optimizer's are one check: along the straight line through
    the cereal box they agree state by state, colliding and free."""
    problem = load_problem()
    checker = CollisionChecker(problem.robot, problem.scene)
    states = StateChecker(checker)
    Q = np.linspace(problem.start, problem.goal, 40)
    sampler = [states.state_free(q) for q in Q]
    assert sampler == [checker.state_is_free(q)[0] for q in Q]
    assert any(sampler) and not all(sampler)
    assert states.states == len(Q)


def test_plan_result_conversion(countertop_runs):
    problem, result, _ = countertop_runs
    plan_result = result.to_plan_result()
    assert isinstance(plan_result, PlanResult)
    assert plan_result.success and plan_result.status == "success"
    t, Q = plan_result.sample(50)
    assert np.allclose(Q[0], problem.start) and np.allclose(Q[-1], problem.goal)
    data = plan_result.to_dict()
    assert data["status"] == "success" and len(data["q"]) >= 100  # the certified polyline
    assert np.array_equal(np.asarray(data["q"]), plan_result.path()[1])


def test_polyline_is_timed_by_joint_space_length():
    W = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 9.0]])
    traj = PolylineTrajectory(W)
    assert np.allclose(traj.times, [0.0, 0.5, 1.0])
    assert np.allclose(traj([0.25, 0.5, 0.75]), [[1.5, 2.0], [3.0, 4.0], [3.0, 6.5]])
    assert np.allclose(traj([0.2, 0.8], order=1), [[6.0, 8.0], [0.0, 10.0]])
    assert traj.support_size == 3 and np.array_equal(traj.coeffs, W)


def test_kernel_seed_passes_through_its_via_points(countertop_runs):
    problem, result, _ = countertop_runs
    kernel = make_kernel(problem, PlannerOptions())
    seed = kernel_seed(problem, result.waypoints, kernel)
    t, V = via_points(result.waypoints)
    assert np.abs(seed(t) - V).max() < 1e-8
    grid = np.linspace(0.0, 1.0, 300)
    assert np.abs(seed(grid) - result.trajectory(grid)).max() < 0.1  # follows the path
    assert np.abs(seed([0.0])[0] - problem.start).max() < 1e-9
    assert np.abs(seed([1.0])[0] - problem.goal).max() < 1e-9


def test_kernel_seed_resamples_long_paths():
    problem = load_problem()
    kernel = make_kernel(problem, PlannerOptions())
    rng = np.random.default_rng(0)
    inner = problem.start + rng.uniform(-0.3, 0.3, (40, 7))
    W = np.vstack([problem.start, inner, problem.goal])
    t, V = via_points(W, n_via=10)
    assert len(t) == 10 and t[0] == 0.0 and t[-1] == 1.0
    assert np.allclose(V, PolylineTrajectory(W)(t))
    seed = kernel_seed(problem, W, kernel, n_via=10)
    assert np.abs(seed(t) - V).max() < 1e-6
    assert np.allclose(arc_times(W)[[0, -1]], [0.0, 1.0])
    with pytest.raises(PlanningInputError):
        kernel_seed(problem, W[1:], kernel)


def test_bad_settings_are_input_errors():
    problem = load_problem()
    with pytest.raises(PlanningInputError):
        rrt_connect(problem, seed=0)
    with pytest.raises(PlanningInputError):
        rrt_connect(problem, resolution=0.0)
