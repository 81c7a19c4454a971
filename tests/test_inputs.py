"""Bad input gets a clear reason, from the API and from the CLI, never a traceback."""

import numpy as np
import pytest
import yaml

from rkhs_planner import PlannerOptions, PlanningInputError, Problem, load_problem, plan
from rkhs_planner.cli import main
from rkhs_planner.problem import DEFAULT_REQUEST, DEFAULT_SCENE, load_request


def write_request(tmp_path, start_names=None, start=None, goal=None, goal_names=None):
    req = yaml.safe_load(DEFAULT_REQUEST.read_text())
    js = req["start_state"]["joint_state"]
    if start_names is not None:
        js["name"] = start_names
    if start is not None:
        js["position"] = start
    if goal is not None:
        for c, v in zip(req["goal_constraints"][0]["joint_constraints"], goal, strict=False):
            c["position"] = v
    if goal_names is not None:
        for c, n in zip(req["goal_constraints"][0]["joint_constraints"], goal_names, strict=False):
            c["joint_name"] = n
    path = tmp_path / "request.yaml"
    path.write_text(yaml.safe_dump(req))
    return path


def test_unknown_joint_name(tmp_path, robot):
    path = write_request(tmp_path, goal_names=["elbow_joint"])
    with pytest.raises(PlanningInputError, match="unknown joint name 'elbow_joint'"):
        load_request(path, robot)


def test_missing_joint(tmp_path, robot):
    names = [f"panda_joint{i}" for i in range(1, 7)]
    path = write_request(tmp_path, start_names=names, start=[0.0] * 6)
    with pytest.raises(PlanningInputError, match="no value for panda_joint7"):
        load_request(path, robot)


def test_nan_in_request(tmp_path, robot):
    path = write_request(tmp_path, goal=[float("nan")])
    with pytest.raises(PlanningInputError, match="NaN"):
        load_request(path, robot)


def test_goal_out_of_limits(tmp_path):
    path = write_request(tmp_path, goal=[3.5])
    with pytest.raises(PlanningInputError, match="goal is out of joint limits: panda_joint1"):
        load_problem(DEFAULT_SCENE, path)


def test_start_in_collision_is_rejected(robot, countertop):
    # arm folded down into the counter
    q = np.array([0.0, 1.2, 0.0, -0.5, 0.0, 1.5, 0.78])
    problem = Problem(robot, countertop, q, load_problem().goal)
    with pytest.raises(PlanningInputError, match="start configuration is in collision"):
        plan(problem)


@pytest.mark.parametrize(
    "options",
    [dict(step=0.0), dict(beta=5.0, step=2.0), dict(n_sections=0), dict(width=float("nan"))],
)
def test_impossible_settings(options):
    with pytest.raises(PlanningInputError, match="impossible planner settings"):
        PlannerOptions(**options)


def test_cli_reports_bad_input_in_one_line(tmp_path, capsys):
    bad = tmp_path / "scene.yaml"
    bad.write_text(
        "world: {collision_objects: [{id: a, primitives: [{type: cone, dimensions: [1]}],"
        " primitive_poses: [{position: [0, 0, 0]}]}]}"
    )
    code = main(["--scene", str(bad), "--out", str(tmp_path / "t.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err == [
        "rkhs-plan: error: a.primitives[0] has unsupported primitive type 'cone' "
        "(supported: box, cylinder, sphere)"
    ]


def test_cli_missing_file(tmp_path, capsys):
    code = main(["--request", str(tmp_path / "none.yaml"), "--out", str(tmp_path / "t.json")])
    assert code == 2
    assert "cannot read request file" in capsys.readouterr().err


def test_cli_single_with_another_planner_says_so(tmp_path, capsys):
    out = str(tmp_path / "t.json")
    code = main(["--planner", "chomp", "--single", "--out", out])
    assert code == 2
    assert (
        capsys.readouterr().err.strip() == "rkhs-plan: error: --single plans with rkhs, not chomp"
    )


def _request_with(tmp_path, **fields):
    req = yaml.safe_load(DEFAULT_REQUEST.read_text())
    req.update(fields)
    path = tmp_path / "request.yaml"
    path.write_text(yaml.safe_dump(req))
    return path


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"allowed_planing_time": 1.0}, "unknown field(s) 'allowed_planing_time'"),
        ({"group_name": "hand"}, "plans group 'hand'"),
        (
            {"path_constraints": {"orientation_constraints": [{"link_name": "panda_hand"}]}},
            "path_constraints, which the planner does not support",
        ),
        ({"max_cartesian_speed": 0.2}, "Cartesian speed"),
        ({"max_velocity_scaling_factor": 1.5}, "must be in (0, 1]"),
        ({"max_acceleration_scaling_factor": -0.1}, "must be in (0, 1]"),
        ({"max_velocity_scaling_factor": "fast"}, "must be a number in (0, 1]"),
    ],
)
def test_a_request_field_the_planner_would_ignore_is_refused(tmp_path, robot, fields, message):
    """A typo, another group, or a constraint the planner cannot honour is refused with
    the reason, not silently dropped; an empty path constraint and the factors' 0 (MoveIt's
    'the default') are accepted."""
    import re

    with pytest.raises(PlanningInputError, match=re.escape(message)):
        load_request(_request_with(tmp_path, **fields), robot)
    fine = {"path_constraints": {"name": ""}, "max_velocity_scaling_factor": 0.0}
    assert load_request(_request_with(tmp_path, **fine), robot).velocity_scaling == 1.0


def test_the_requests_scaling_factors_slow_the_timed_motion(tmp_path):
    """max_velocity_scaling_factor 0.5 and max_acceleration_scaling_factor 0.25: the
    certified timing keeps every velocity within half the Panda's limits and every
    acceleration within a quarter, takes longer than at full limits, and writes the limits
    it used."""
    from rkhs_planner.timing import certified_timing

    slow = load_problem(
        DEFAULT_SCENE,
        _request_with(
            tmp_path, max_velocity_scaling_factor=0.5, max_acceleration_scaling_factor=0.25
        ),
    )
    full = load_problem()
    assert (slow.velocity_scaling, slow.acceleration_scaling) == (0.5, 0.25)
    result = plan(slow)
    timed, fast = certified_timing(slow, result).timed, certified_timing(full, result).timed
    robot = slow.robot
    peak_v, peak_a = (np.abs(x).max(axis=0) for x in (timed.velocities, timed.accelerations))
    assert np.all(peak_v <= 0.5 * robot.velocity_limit + 1e-9)
    assert np.all(peak_a <= 0.25 * robot.acceleration_limit + 1e-9)
    assert timed.duration > 1.5 * fast.duration
    written = timed.to_dict()["limits"]
    assert np.allclose(written["velocity"], 0.5 * robot.velocity_limit)
    assert np.allclose(written["acceleration"], 0.25 * robot.acceleration_limit)


def test_a_goal_that_moves_the_fingers_is_refused(tmp_path, robot):
    """The planner holds the fingers at the start's opening: a goal constraint that opens
    them further is refused, one that names the same opening is accepted."""
    req = yaml.safe_load(DEFAULT_REQUEST.read_text())
    js = req["start_state"]["joint_state"]
    opening = dict(zip(js["name"], js["position"], strict=True)).get("panda_finger_joint1", 0.04)
    for value, fine in ((opening, True), (opening + 0.01, False)):
        req["goal_constraints"][0]["joint_constraints"] = [
            c
            for c in req["goal_constraints"][0]["joint_constraints"]
            if not c["joint_name"].startswith("panda_finger")
        ] + [{"joint_name": "panda_finger_joint1", "position": value}]
        path = tmp_path / "request.yaml"
        path.write_text(yaml.safe_dump(req))
        if fine:
            assert load_request(path, robot).finger == pytest.approx(opening)
        else:
            with pytest.raises(PlanningInputError, match="move the fingers"):
                load_request(path, robot)
