"""Controller-facing files: a ROS JointTrajectory that reads back as written, a CSV, the
timed profile plot, and timed samples that pass a finite-difference limit check."""

import csv

import numpy as np
import pytest

from rkhs_planner import load_problem, plan
from rkhs_planner.cli import main
from rkhs_planner.export import read_joint_trajectory, write_joint_trajectory
from rkhs_planner.timing import PANDA_ACCELERATION_LIMIT, PANDA_JERK_LIMIT, certified_timing


@pytest.fixture(scope="module")
def timed_plan():
    problem = load_problem()
    result = plan(problem)
    return problem, result, certified_timing(problem, result).timed


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_a_ros_joint_trajectory_round_trips(timed_plan, tmp_path, suffix):
    problem, _, timed = timed_plan
    path = tmp_path / f"traj{suffix}"
    write_joint_trajectory(path, problem.robot.joint_names, timed)
    names, t, q, v, a = read_joint_trajectory(path)
    assert names == list(problem.robot.joint_names)
    assert np.allclose(t, timed.times, atol=1e-9)  # time_from_start in whole nanoseconds
    assert np.array_equal(q, timed.positions) and np.array_equal(v, timed.velocities)
    assert np.array_equal(a, timed.accelerations)


def test_the_timed_samples_pass_a_finite_difference_limit_check(timed_plan):
    """Velocity, acceleration and jerk by finite differences of the 1 ms samples, as an
    independent check computes them, within 1% of the Panda's limits."""
    problem, _, timed = timed_plan
    dt = np.diff(timed.times)
    assert np.all(dt <= 1e-3 + 1e-12) and np.allclose(dt, dt[0])  # a uniform grid, 1 kHz or finer
    v = np.diff(timed.positions, axis=0) / dt[:, None]
    a = np.diff(v, axis=0) / dt[1:, None]
    j = np.diff(a, axis=0) / dt[2:, None]
    for x, limit in (
        (v, problem.robot.velocity_limit),
        (a, PANDA_ACCELERATION_LIMIT),
        (j, PANDA_JERK_LIMIT),
    ):
        assert np.max(np.abs(x) / limit) <= 1.01


def test_cli_writes_ros_csv_and_the_timed_plot(tmp_path, capsys):
    ros, table, png = tmp_path / "t.yaml", tmp_path / "t.csv", tmp_path / "timed.png"
    assert main(["--format", "ros", "--out", str(ros), "--plots", str(png), "--quiet"]) == 0
    assert "timed samples certified" in capsys.readouterr().out
    names, t, q, _, _ = read_joint_trajectory(ros)
    assert len(names) == 7 and t[0] == 0 and t[-1] > 0.5 and png.stat().st_size > 20_000
    assert main(["--format", "csv", "--time-parameterize", "--out", str(table), "--quiet"]) == 0
    rows = list(csv.reader(table.open()))
    assert rows[0][:2] == ["t_s", "panda_joint1"] and len(rows[0]) == 1 + 3 * 7
    assert np.allclose(np.array(rows[1:], dtype=float)[:, 1:8], q)
