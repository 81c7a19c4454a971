"""Time parameterization: every limit on a dense grid, at rest at the ends, on the path."""

import json

import numpy as np
import pytest

from rkhs_planner import PlanningInputError, load_problem, plan
from rkhs_planner.cli import main
from rkhs_planner.timing import (
    DEFAULT_DT,
    DEFAULT_MAX_DEVIATION,
    LIMIT_TOL,
    PANDA_ACCELERATION_LIMIT,
    PANDA_JERK_LIMIT,
    TimedTrajectory,
    polyline_distance,
    time_parameterize,
)

FINE = 10  # the independent check grid is this many times finer than the returned one


@pytest.fixture(scope="module")
def planned():
    problem = load_problem()
    result = plan(problem, method="single")
    assert result.success, result.message
    return problem, result


@pytest.fixture(scope="module")
def limits(planned):
    return planned[0].robot.velocity_limit, PANDA_ACCELERATION_LIMIT, PANDA_JERK_LIMIT


@pytest.fixture(scope="module")
def timed(planned, limits):
    return time_parameterize(planned[1].trajectory, *limits)


@pytest.fixture(scope="module")
def waypoints(planned):
    return planned[1].trajectory.sample(6)[1]  # a coarse polyline with real corners


@pytest.fixture(scope="module")
def timed_polyline(waypoints, limits):
    return time_parameterize(waypoints, *limits)


def fine_grid(timed: TimedTrajectory):
    t = np.linspace(0.0, timed.duration, FINE * timed.times.size + 1)
    return (t, *timed.evaluate(t))


def assert_within_limits(timed: TimedTrajectory):
    """Every limit holds on the samples and for their finite differences, not within a
    tolerance (a controller refuses a command past a limit); between samples, on a grid
    ten times finer, within LIMIT_TOL."""
    assert max(timed.peak_ratios()) <= 1.0
    _, _, _, v, a, j = fine_grid(timed)
    assert np.abs(v / timed.velocity_limit).max() <= 1.0 + LIMIT_TOL
    assert np.abs(a / timed.acceleration_limit).max() <= 1.0 + LIMIT_TOL
    assert np.abs(j / timed.jerk_limit).max() <= 1.0 + LIMIT_TOL
    q, dt = timed.positions, timed.times[1] - timed.times[0]
    for order, limit in enumerate(
        (timed.velocity_limit, timed.acceleration_limit, timed.jerk_limit), start=1
    ):
        assert np.abs(np.diff(q, order, axis=0) / dt**order / limit).max() <= 1.0
    # near time-optimal: the velocity or acceleration limit is reached somewhere
    assert max(timed.peak_ratios()[:2]) > 0.99


def assert_rest_to_rest(timed: TimedTrajectory, start, goal):
    assert np.abs(timed.positions[0] - start).max() < 1e-9
    assert np.abs(timed.positions[-1] - goal).max() < 1e-9
    for x in (timed.velocities, timed.accelerations):
        assert np.abs(x[[0, -1]]).max() < 1e-9
    assert timed.path_parameter[0] == pytest.approx(0.0, abs=1e-12)
    assert timed.path_parameter[-1] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.diff(timed.path_parameter) >= -1e-12)


def assert_consistent_derivatives(timed: TimedTrajectory, h: float = 1e-6):
    """v, a, j are the time derivatives of q, v, a: second-order one-sided differences at
    random times. Jerk steps where TOPP-RA's segments meet, so on each side of a step only
    one of the two one-sided differences applies; the better one must match."""
    t = np.random.default_rng(0).uniform(3 * h, timed.duration - 3 * h, 3000)
    at = [timed.evaluate(t + k * h) for k in (-2, -1, 0, 1, 2)]
    for order in (1, 2, 3):  # q -> v, v -> a, a -> j
        x = [e[order] for e in at]
        fwd = (-3 * x[2] + 4 * x[3] - x[4]) / (2 * h)
        bwd = (3 * x[2] - 4 * x[1] + x[0]) / (2 * h)
        dx = at[2][order + 1]
        err = np.minimum(np.abs(fwd - dx).max(axis=1), np.abs(bwd - dx).max(axis=1))
        assert err.max() < 1e-6 * np.abs(dx).max() + 1e-6


def test_panda_limits_are_franka_s():
    assert PANDA_ACCELERATION_LIMIT.tolist() == [15, 7.5, 10, 12.5, 15, 20, 20]
    assert PANDA_JERK_LIMIT.tolist() == [7500, 3750, 5000, 6250, 7500, 10000, 10000]


def test_planned_trajectory_respects_every_limit(timed):
    assert_within_limits(timed)
    assert np.allclose(np.diff(timed.times), np.diff(timed.times)[0])
    assert np.diff(timed.times).max() <= DEFAULT_DT + 1e-12
    # jerk handling costs little: the averaging window plus a small uniform stretch
    assert timed.duration < 1.02 * timed.optimal_duration + 0.02


def test_planned_trajectory_is_rest_to_rest_on_the_path(planned, timed):
    problem, result = planned
    assert_rest_to_rest(timed, problem.start, problem.goal)
    assert_consistent_derivatives(timed)
    _, s, q, *_ = fine_grid(timed)
    off = np.linalg.norm(q - result.trajectory(s), axis=1).max()
    assert off <= timed.path_deviation + 1e-9
    assert timed.path_deviation < 1e-6  # a smooth kernel path is reproduced, not smoothed


def test_polyline_respects_every_limit_and_stays_near_it(planned, waypoints, timed_polyline):
    problem, _ = planned
    timed = timed_polyline
    assert_within_limits(timed)
    assert_rest_to_rest(timed, problem.start, problem.goal)
    assert_consistent_derivatives(timed)
    _, _, q, *_ = fine_grid(timed)
    off = polyline_distance(q, waypoints).max()
    assert timed.path_deviation <= DEFAULT_MAX_DEVIATION
    assert off <= DEFAULT_MAX_DEVIATION
    assert off == pytest.approx(timed.path_deviation, rel=0.05)


def test_sharp_corner_is_rounded_within_the_budget(planned, limits):
    problem, _ = planned
    corner = np.array([problem.start, 0.5 * (problem.start + problem.goal) + 0.4, problem.goal])
    timed = time_parameterize(corner, *limits, max_deviation=2e-3)
    assert_within_limits(timed)
    _, _, q, *_ = fine_grid(timed)
    assert polyline_distance(q, corner).max() <= 2e-3
    assert polyline_distance(corner[1], q).min() > 1e-4  # the corner is cut, not stopped at


def test_sample_and_dict(planned, timed):
    t, q = timed.sample(50)
    assert t[0] == 0.0 and t[-1] == pytest.approx(timed.duration)
    assert q.shape == (50, 7) and np.allclose(q[-1], planned[0].goal)
    d = timed.to_dict(120)
    assert d["time_unit"] == "s" and len(d["t"]) == 120 and len(d["q"]) == 120
    assert d["motion_time_s"] == pytest.approx(timed.duration)
    assert set(d["peak_ratios"]) == {"velocity", "acceleration", "jerk"}


def test_a_timed_trajectory_is_a_trajectory_in_seconds(planned, timed):
    """Called like any trajectory: positions and their derivatives at times in seconds, its
    ends the plan's start and goal."""
    problem, _ = planned
    assert np.allclose(timed.start, problem.start, atol=1e-12)
    assert np.allclose(timed.goal, problem.goal, atol=1e-12)
    t = np.linspace(0.0, timed.duration, 7)
    _, q, v, a, j = timed.evaluate(t)
    for order, x in enumerate((q, v, a, j)):
        assert np.array_equal(timed(t, order), x)
    assert np.array_equal(timed(t), q)
    with pytest.raises(ValueError, match="order"):
        timed(t, 4)


def test_the_panda_is_timed_under_its_own_limits_and_a_robot_without_none(planned):
    from rkhs_planner.planar import planar_arm

    v, a, j = planned[0].robot.timing_limits()
    assert np.array_equal(v, planned[0].robot.velocity_limit)
    assert np.array_equal(a, PANDA_ACCELERATION_LIMIT) and np.array_equal(j, PANDA_JERK_LIMIT)
    with pytest.raises(PlanningInputError, match="no acceleration and jerk limits"):
        planar_arm().timing_limits()


def test_a_path_that_stays_put_takes_no_time(planned, limits):
    q0 = planned[0].start
    timed = time_parameterize(np.array([q0, q0]), *limits)
    assert timed.duration == 0.0 and np.allclose(timed.positions, q0)
    assert max(timed.peak_ratios()) == 0.0


def test_bad_limits_are_refused(waypoints, limits):
    with pytest.raises(ValueError, match="jerk"):
        time_parameterize(waypoints, limits[0], limits[1], -limits[2])
    with pytest.raises(ValueError, match="velocity"):
        time_parameterize(waypoints, limits[0][:3], limits[1], limits[2])


def test_cli_writes_a_timed_trajectory(tmp_path, capsys, limits):
    out = tmp_path / "timed.json"
    assert main(["--time-parameterize", "--out", str(out)]) == 0
    assert "motion time" in capsys.readouterr().out
    d = json.loads(out.read_text())
    assert d["time_unit"] == "s" and d["status"] == "success"
    for key in ("joint_names", "t", "q", "planning_time_s", "motion_time_s", "peak_ratios"):
        assert key in d
    t, q = np.array(d["t"]), np.array(d["q"])
    assert len(t) >= 100 and t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert t[-1] == pytest.approx(d["motion_time_s"]) and q.shape == (len(t), 7)
    assert max(d["peak_ratios"].values()) <= 1.0
    dq = np.array(d["dq"])
    assert np.all(np.abs(dq) <= limits[0])


@pytest.mark.parametrize("distance", [0.0, 3e-7, 1e-5, 9e-5])
def test_a_tiny_motion_times_to_a_valid_trajectory(distance, tmp_path):
    """Where TOPP-RA is not controllable (start and goal micro-radians apart) the motion is
    timed rest to rest by the minimum-jerk profile, within every limit."""
    from rkhs_planner.problem import Problem

    base = load_problem()
    problem = Problem(base.robot, base.scene, base.start, base.start + distance)
    result = plan(problem, method="single")
    assert result.success
    timed = time_parameterize(
        result.trajectory, problem.robot.velocity_limit, PANDA_ACCELERATION_LIMIT, PANDA_JERK_LIMIT
    )
    assert np.allclose(timed.positions[[0, -1]], [problem.start, problem.goal], atol=1e-12)
    assert max(timed.peak_ratios()) <= 1.0 + 1e-9
    assert np.all(np.diff(timed.times) > 0) or timed.duration == 0.0


def test_the_timed_output_of_a_tight_problem_is_certified_as_written(tmp_path):
    """bookshelf_tall 49 ends with a finger a fraction of a millimetre from a can: the
    timed samples, which leave the planned path by up to the timing's deviation, are
    themselves certified, and the file holds exactly them."""
    from rkhs_planner.problem import MBM_DIR
    from rkhs_planner.timing import certified_timing, save_timed_json
    from rkhs_planner.validation import CollisionChecker

    folder = MBM_DIR / "bookshelf_tall"
    problem = load_problem(folder / "scene0049.yaml", folder / "request0049.yaml")
    result = plan(problem)
    assert result.success
    done = certified_timing(problem, result)
    assert done.certificate.ok and done.certificate.certified_clearance > 0
    path = tmp_path / "timed.json"
    save_timed_json(path, result, done.timed, certificate=done.certificate)
    data = json.loads(path.read_text())
    q, t = np.asarray(data["q"]), np.asarray(data["t"])
    assert data["time_unit"] == "s" and data["certified_clearance_m"] > 0
    again = CollisionChecker(problem.robot, problem.scene).check_path(
        t / t[-1], q, problem.start, problem.goal
    )
    assert again.ok
    assert max(done.timed.peak_ratios()) <= 1.0 + 1e-4


def test_the_compiled_reachability_pass_finds_toppras_profile(planned, limits):
    import toppra
    import toppra.algorithm
    import toppra.constraint

    from rkhs_planner.timing.parameterize import path_gridpoints
    from rkhs_planner.timing.reachability import path_velocities, rest_to_rest_duration
    from rkhs_planner.timing.spline_fit import smooth_path

    vlim, alim, _ = limits
    spline = smooth_path(planned[1].trajectory, DEFAULT_MAX_DEVIATION, 1000)[0]
    grid = path_gridpoints(spline)
    for constraints, a in (
        ([toppra.constraint.JointVelocityConstraint(vlim)], None),
        (
            [
                toppra.constraint.JointVelocityConstraint(vlim),
                toppra.constraint.JointAccelerationConstraint(alim),
            ],
            alim,
        ),
    ):
        instance = toppra.algorithm.TOPPRA(constraints, spline, grid, solver_wrapper="seidel")
        reference = instance.compute_parameterization(0.0, 0.0)[1]
        ours = path_velocities(spline(grid, 1), spline(grid, 2), grid, vlim, a)
        assert np.abs(ours - reference).max() < 1e-5 * reference.max()
        expected = rest_to_rest_duration(grid, reference)
        assert rest_to_rest_duration(grid, ours) == pytest.approx(expected, rel=1e-6)


def test_the_spline_path_s_derivatives_are_scipy_s(planned):
    """The compiled Taylor evaluation gives what scipy's B-spline gives (to rounding, which
    grows with the order), at knots, ends, outside [0, 1] (held at the ends) and between,
    for every order the timing uses, one order at a time or all at once."""
    from rkhs_planner.timing.spline_fit import smooth_path

    spline = smooth_path(planned[1].trajectory, DEFAULT_MAX_DEVIATION, 1000)[0]
    reference = spline.spline
    s = np.concatenate([np.random.default_rng(0).uniform(0.0, 1.0, 500), spline.knots, [-0.5, 1.5]])
    together = spline.derivatives(s)
    for order in range(4):
        expected = (
            reference.derivative(order)(np.clip(s, 0.0, 1.0))
            if order
            else reference(np.clip(s, 0.0, 1.0))
        )
        scale = np.abs(expected).max()
        assert np.abs(spline(s, order) - expected).max() <= 1e-9 * scale  # rounding
        assert np.array_equal(together[order], spline(s, order))


def test_the_spline_fit_holds_its_ends_and_is_least_squares():
    """The compiled banded normal equations give the dense least-squares fit with the
    first and last control points held at the path's ends."""
    from scipy.interpolate import BSpline

    from rkhs_planner.timing.spline_fit import DEGREE, _clamped_knots, _held_ends_fit

    s = np.linspace(0.0, 1.0, 401)
    Q = np.sin(np.outer(s, np.arange(1.0, 8.0))) + 0.01 * np.random.default_rng(1).normal(
        size=(s.size, 7)
    )
    for intervals in (8, 32, 100):
        knots = _clamped_knots(intervals)
        control = _held_ends_fit(knots, s, Q)
        assert np.array_equal(control[0], Q[0]) and np.array_equal(control[-1], Q[-1])
        B = BSpline.design_matrix(s, knots, DEGREE).toarray()
        held = B[:, [0, -1]] @ Q[[0, -1]]
        inner = np.linalg.lstsq(B[:, 1:-1], Q - held, rcond=None)[0]
        assert np.abs(control[1:-1] - inner).max() < 1e-10


def test_a_plan_and_its_timing_leave_toppra_and_pyplot_unimported():
    """A fresh process plans and times without importing toppra, whose import brings
    matplotlib's pyplot (about a second of every command line run); toppra's own solver is
    imported only where the compiled pass finds no profile."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from rkhs_planner import load_problem, plan\n"
        "from rkhs_planner.timing import certified_timing\n"
        "problem = load_problem()\n"
        "result = plan(problem)\n"
        "assert result.success, result.message\n"
        "assert certified_timing(problem, result).certificate.ok\n"
        "print(sorted(m for m in ('toppra', 'matplotlib.pyplot') if m in sys.modules))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[]"


def test_a_stage_s_extent_in_x_is_its_two_variable_lp_s():
    """`_x_range` (Newton steps on the gap between the bounds on u) against scipy's LP on
    random stages shaped like TOPP-RA's (pairs |a u + b x| <= g, a bound on x alone, a
    controllable set's two rows), feasible and empty ones alike."""
    from scipy.optimize import linprog

    from rkhs_planner.timing.reachability import _x_range

    rng = np.random.default_rng(7)
    lines = np.empty((2, 32))
    empty = 0
    for _ in range(300):
        a, b = rng.normal(0, 1, 7), rng.normal(0, 2, 7)
        a[rng.random(7) < 0.1] = 0.0  # joints that do not move at this stage
        g = rng.uniform(0.5, 2.0, 7)
        k_lo, k_hi = sorted(rng.uniform(0.0, 3.0, 2))
        ds = rng.uniform(0.005, 0.05)
        alpha = np.concatenate([a, -a, [2 * ds, -2 * ds]])
        beta = np.concatenate([b, -b, [1.0, -1.0]])
        gamma = np.concatenate([g, g, [k_hi, -k_lo]])
        hi = rng.uniform(0.5, 5.0)
        A = np.stack([alpha, beta], axis=1)
        bounds = [(None, None), (0.0, hi)]
        found = [linprog([0, s], A_ub=A, b_ub=gamma, bounds=bounds) for s in (1.0, -1.0)]
        lo_x, hi_x = _x_range(alpha.copy(), beta.copy(), gamma.copy(), alpha.size, 0.0, hi, lines)
        if found[0].status == 2:  # infeasible
            empty += 1
            assert np.isnan(lo_x) and np.isnan(hi_x)
            continue
        assert lo_x == pytest.approx(found[0].x[1], abs=1e-7)
        assert hi_x == pytest.approx(found[1].x[1], abs=1e-7)
    assert 10 < empty < 290  # both kinds were drawn
