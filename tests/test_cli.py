"""What a new user of `rkhs-plan` and the API meets: one-line errors that name the flag or
the file, outputs that are never half written, and inputs that are not silently changed."""

import json
import time

import numpy as np
import pytest
import yaml

from rkhs_planner import PlannerOptions, PlanningInputError, cli, load_problem
from rkhs_planner.problem import DEFAULT_REQUEST, DEFAULT_SCENE, Problem
from rkhs_planner.scene import parse_scene

MBM = DEFAULT_SCENE.parents[1] / "mbm_panda"


def _run(capsys, *argv):
    code = cli.main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err.strip().splitlines()


def _request_with(tmp_path, change) -> str:
    spec = yaml.safe_load(DEFAULT_REQUEST.read_text())
    change(spec)
    path = tmp_path / "request.yaml"
    path.write_text(yaml.safe_dump(spec))
    return str(path)


def test_a_failed_plan_keeps_the_last_good_trajectory(tmp_path, capsys):
    out = tmp_path / "t.json"
    assert _run(capsys, "--out", str(out))[0] == 0
    good = out.read_text()
    code, text, err = _run(capsys, "--out", str(out), "--single", "--max-iterations", "0")
    failed = tmp_path / "t.failed.json"
    assert code == 1 and out.read_text() == good
    assert json.loads(failed.read_text())["status"] != "success"
    assert f"trajectory: {failed} (failed plan)" in text and "planning failed" in err[-1]
    chosen = tmp_path / "mine.json"
    args = ("--out", str(out), "--single", "--max-iterations", "0", "--out-failed", str(chosen))
    assert _run(capsys, *args)[0] == 1 and chosen.exists()


def test_outputs_make_their_folders_and_never_overwrite_an_input(tmp_path, capsys):
    out = tmp_path / "a" / "b" / "t.json"
    assert _run(capsys, "--out", str(out))[0] == 0 and out.exists()
    request = tmp_path / "r.yaml"
    request.write_text(DEFAULT_REQUEST.read_text())
    code, _, err = _run(capsys, "--request", str(request), "--out", str(request))
    assert code == 2 and err == [f"rkhs-plan: error: --out {request} is one of the input files"]
    assert request.read_text() == DEFAULT_REQUEST.read_text()


def test_a_failed_html_leaves_no_trajectory_behind(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    out = tmp_path / "t.json"
    code, _, err = _run(capsys, "--out", str(out), "--html", str(blocker / "page.html"))
    assert code == 2 and err[-1].startswith("rkhs-plan: error: cannot write output")
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_ctrl_c_is_one_line_and_exit_130(monkeypatch, tmp_path, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "plan", interrupted)
    assert _run(capsys, "--out", str(tmp_path / "t.json"))[::2] == (130, ["rkhs-plan: interrupted"])


def test_a_long_warm_up_says_it_is_loading_unless_quiet(monkeypatch, tmp_path, capsys):
    """A new machine compiles the kernels for about a minute before the first plan: the
    command line says so instead of staying silent."""

    def slow_warm_up(finger):
        time.sleep(0.05)

    monkeypatch.setattr(cli, "warm_up", slow_warm_up)
    monkeypatch.setattr(cli, "PROGRESS_AFTER", 0.005)
    _, _, err = _run(capsys, "--out", str(tmp_path / "t.json"))
    assert any(line.startswith("rkhs-plan: loading the compiled kernels") for line in err)
    _, _, err = _run(capsys, "--out", str(tmp_path / "t.json"), "--quiet")
    assert not any(line.startswith("rkhs-plan: loading") for line in err)


def test_long_plans_say_they_are_running_unless_quiet(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(cli, "PROGRESS_AFTER", 0.005)
    args = ("--out", str(tmp_path / "t.json"), "--single", "--max-iterations", "60")
    _, _, err = _run(capsys, *args, "--width", "0.02")  # 60 iterations: tens of ms
    assert any(line.startswith("rkhs-plan: planning (") for line in err)
    _, _, err = _run(capsys, *args, "--width", "0.02", "--quiet")
    assert not any(line.startswith("rkhs-plan: planning (") for line in err)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (("--sections", "0"), "--sections must be at least 1, got 0"),
        (("--width", "1e-300"), "--width must be at least 1e-4 (normalized time), got 1e-300"),
        (("--step", "1e308", "--beta", "1e309"), "--beta must be at least 0, got inf"),
        (("--beta", "9"), "impossible planner settings: beta=9 (need 0 <= beta < step)"),
        (("--finger", "0.5"), "--finger must be in [0, 0.1] m, got 0.5"),
    ],
)
def test_impossible_flags_are_named_as_typed(tmp_path, capsys, argv, message):
    code, _, err = _run(capsys, "--out", str(tmp_path / "t.json"), *argv)
    assert code == 2 and err == [f"rkhs-plan: error: {message}"]


def test_help_shows_defaults(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: trajectory.json)" in text and "Exit codes" in text
    assert "(default: None)" not in text and "lambda (default 8)" in text


def test_the_requests_fingers_are_used_and_an_override_warns(tmp_path, capsys):
    files = ("--scene", str(MBM / "box" / "scene0001.yaml"), "--request")
    request = str(MBM / "box" / "request0001.yaml")
    assert load_problem(files[1], request).robot.finger == 0.065
    code, _, err = _run(capsys, *files, request, "--finger", "0.04", "--out", str(tmp_path / "t"))
    assert err[0] == "rkhs-plan: warning: finger opening 0.04 m overrides the request's 0.065 m"


def test_malformed_and_unbounded_files_are_refused_in_one_line(tmp_path, capsys):
    bad = tmp_path / "scene.yaml"
    bad.write_text("world: {collision_objects: [\n  {id: a,\n")
    code, _, err = _run(capsys, "--scene", str(bad), "--out", str(tmp_path / "t.json"))
    assert code == 2 and len(err) == 1
    assert err[0].startswith(f"rkhs-plan: error: scene file {bad} is not valid YAML at line")
    code, _, err = _run(capsys, "--scene", "/dev/zero", "--out", str(tmp_path / "t.json"))
    assert code == 2 and err == [
        "rkhs-plan: error: scene file /dev/zero is larger than 64 MB; refused"
    ]


def test_joint_values_that_are_twice_or_not_numbers_are_refused(tmp_path):
    def twice(spec):
        spec["goal_constraints"][0]["joint_constraints"].append(
            {"joint_name": "panda_joint1", "position": 0.3}
        )

    def boolean(spec):
        spec["goal_constraints"][0]["joint_constraints"][0]["position"] = True

    with pytest.raises(PlanningInputError, match="panda_joint1 is listed twice"):
        load_problem(request=_request_with(tmp_path, twice))
    with pytest.raises(PlanningInputError, match="non-numeric value True"):
        load_problem(request=_request_with(tmp_path, boolean))


def test_a_huge_quaternion_is_normalized_not_replaced():
    def box(orientation):
        pose = {"position": [0.5, 0, 0.5], "orientation": orientation}
        obj = {"id": "b", "primitives": [{"type": "box", "dimensions": [0.1, 0.2, 0.3]}]}
        obj["primitive_poses"] = [pose]
        return parse_scene({"world": {"collision_objects": [obj]}}).objects[0].rotation

    assert np.allclose(box([1e308, 1e308, 0, 1]), box([1, 1, 0, 0]))
    assert not np.allclose(box([1e308, 1e308, 0, 1]), np.eye(3))
    with pytest.raises(PlanningInputError, match="zero quaternion"):
        box([0, 0, 0, 0])


def test_api_types_are_checked_where_they_are_given():
    with pytest.raises(PlanningInputError, match="max_iterations must be of type int, got 1.5"):
        PlannerOptions(max_iterations=1.5)
    with pytest.raises(PlanningInputError, match="step must be of type float, got '8'"):
        PlannerOptions(step="8")
    problem = load_problem()
    with pytest.raises(PlanningInputError, match="start is not a vector of 7 numbers"):
        Problem(problem.robot, problem.scene, [0, 0, [1, 2], 0, 0, 0, 0], problem.goal)
    with pytest.raises(PlanningInputError, match="start has 6 values"):
        Problem(problem.robot, problem.scene, np.zeros(6), problem.goal)
    from rkhs_planner import plan

    result = plan(problem, PlannerOptions(max_iterations=0))
    with pytest.raises(PlanningInputError, match="at least 2 samples, got -1"):
        result.sample(-1)


def test_a_fresh_process_holds_a_short_time_limit(tmp_path):
    """`rkhs-plan --time-limit` in a new process: numba's kernels load and the last resorts'
    modules import before the plan's clock starts (`api.warm_up`), so a hard plan (cage
    13, no own seed clears it) stops at 20 ms, not 40-60 ms later."""
    import subprocess
    import sys

    out = tmp_path / "t.json"
    folder = MBM / "cage"
    argv = ["--scene", str(folder / "scene0013.yaml"), "--request"]
    argv.append(str(folder / "request0013.yaml"))
    code = "import sys; from rkhs_planner import cli; sys.exit(cli.main(sys.argv[1:]))"
    done = subprocess.run(
        [sys.executable, "-c", code, *argv, "--time-limit", "0.02", "--out", str(out), "--quiet"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 1, done.stderr
    record = json.loads((tmp_path / "t.failed.json").read_text())
    assert record["status"] == "time_limit"
    assert record["planning_time_s"] <= 0.02 + 0.02
