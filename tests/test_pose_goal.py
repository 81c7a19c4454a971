"""Pose goals in MoveIt's layout: met within 1 mm and 0.01 rad by the planned motion's
last configuration (checked by forward kinematics here), and bad ones refused."""

import numpy as np
import pinocchio as pin
import pytest
import yaml

from rkhs_planner import PlanningInputError, load_problem, plan
from rkhs_planner.problem import DEFAULT_REQUEST, DEFAULT_SCENE, SCENES_DIR

REQUEST = SCENES_DIR / "countertop" / "request02.yaml"


def _pose_request(tmp_path, position, quaternion, link="panda_hand", tol=0.01, radius=0.001):
    spec = yaml.safe_load(REQUEST.read_text())
    region = {
        "primitives": [{"type": "sphere", "dimensions": [radius]}],
        "primitive_poses": [
            {"position": [float(x) for x in position], "orientation": [0, 0, 0, 1]}
        ],
    }
    orientation = {"link_name": link, "orientation": [float(x) for x in quaternion]}
    orientation.update({f"absolute_{a}_axis_tolerance": tol for a in "xyz"})
    spec["goal_constraints"] = [
        {
            "position_constraints": [
                {"link_name": link, "target_point_offset": [0, 0, 0], "constraint_region": region}
            ],
            "orientation_constraints": [orientation],
        }
    ]
    path = tmp_path / "pose.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def _hand(problem, q):
    data = problem.robot.model.createData()
    pin.framesForwardKinematics(problem.robot.model, data, problem.robot.full_configuration(q))
    return data.oMf[problem.robot.model.getFrameId("panda_hand")]


def _reachable(tmp_path, **changes):
    joint_goal = load_problem(DEFAULT_SCENE, REQUEST)
    M = _hand(joint_goal, joint_goal.goal)
    return _pose_request(tmp_path, M.translation, pin.Quaternion(M.rotation).coeffs(), **changes), M


def test_a_pose_goal_on_the_countertop_is_reached_within_tolerance(tmp_path):
    path, M = _reachable(tmp_path)
    problem = load_problem(DEFAULT_SCENE, path)
    assert problem.pose_goal is not None
    result = plan(problem)
    assert result.success and result.certified_clearance > 0
    end = _hand(problem, result.path()[1][-1])
    assert np.linalg.norm(end.translation - M.translation) <= 1e-3
    assert np.abs(pin.log3(M.rotation.T @ end.rotation)).max() <= 0.01


def test_a_pose_requests_time_limit_holds_for_the_ik_and_the_plan_together(tmp_path):
    path, _ = _reachable(tmp_path)
    spec = yaml.safe_load(path.read_text())
    spec["allowed_planning_time"] = 5.0
    path.write_text(yaml.safe_dump(spec))
    problem = load_problem(DEFAULT_SCENE, path)
    assert 0.0 < problem.time_limit < 5.0  # the IK took its share


def test_a_pose_goals_ik_stops_at_the_time_limit_and_says_so(tmp_path, capsys):
    """The IK counts in the time limit: given none of it, load_problem stops it at once
    with PlanningTimeLimit (a failed plan, not bad input), and `rkhs-plan` reports a failed
    plan (exit 1) in one line; a limit the IK fits in leaves the plan the rest."""
    import time

    from rkhs_planner.cli import main
    from rkhs_planner.errors import PlanningTimeLimit

    path, _ = _reachable(tmp_path)
    t0 = time.perf_counter()
    with pytest.raises(PlanningTimeLimit, match="during the pose goal's IK"):
        load_problem(DEFAULT_SCENE, path, time_limit=1e-6)
    assert time.perf_counter() - t0 < 0.5  # the scene and the robot load, no IK
    code = main(["--request", str(path), "--time-limit", "1e-6", "--out", str(tmp_path / "o")])
    assert code == 1 and "planning failed: time limit reached" in capsys.readouterr().err
    problem = load_problem(DEFAULT_SCENE, path, time_limit=5.0)
    assert 0.0 < problem.time_limit < 5.0


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"link": "panda_wrist"}, "no link or frame 'panda_wrist'"),
        ({"tol": -0.1}, "absolute_x_axis_tolerance must be >= 0"),
        ({"radius": 0.0}, "constraint_region dimensions"),
    ],
)
def test_bad_pose_requests_are_refused_with_the_reason(tmp_path, changes, message):
    path, _ = _reachable(tmp_path, **changes)
    with pytest.raises(PlanningInputError, match=message):
        load_problem(DEFAULT_SCENE, path)


def test_a_zero_quaternion_and_an_unreachable_pose_are_refused(tmp_path):
    with pytest.raises(PlanningInputError, match="zero quaternion"):
        load_problem(DEFAULT_SCENE, _pose_request(tmp_path, (0.5, 0, 0.5), (0, 0, 0, 0)))
    far = _pose_request(tmp_path, (3.0, 0.0, 0.5), (0, 0, 0, 1))  # 3 m away: out of reach
    with pytest.raises(PlanningInputError, match="unreachable"):
        load_problem(DEFAULT_SCENE, far)
    assert load_problem(DEFAULT_SCENE, DEFAULT_REQUEST).pose_goal is None  # joint goals stay


def test_a_pose_whose_nearest_ik_solution_is_unreachable_is_planned_to_another(
    mbm_dir, monkeypatch
):
    """bookshelf_tall 5 as a pose goal: the straight line to the collision-free IK solution
    nearest the start passes through the shelf. With a multi-start of that line alone (no
    via-point seeds, bold runs or last resorts, 15 iterations), that solution is not
    reached after every budget, and the plan goes to the next solution of the pose, whose
    line is clear, within the request's time limit and the pose's tolerances."""
    from rkhs_planner import multistart
    from rkhs_planner.benchmark import as_pose_goal

    monkeypatch.setattr(multistart, "last_resort_seeds", lambda planner, *_: iter(()))
    folder = mbm_dir / "bookshelf_tall"
    problem, _ = as_pose_goal(
        load_problem(folder / "scene0005.yaml", folder / "request0005.yaml", finger=0.065)
    )
    line_only = multistart.MultiStartOptions(
        n_seeds=0, n_bends=0, bold_steps=(), run_iterations=15, iteration_budget=15
    )
    result = plan(problem, multistart=line_only, rrt_time=0)
    assert result.success, result.message
    assert "IK solution 2" in result.message
    assert np.abs(result.trajectory.goal - problem.goal).max() > 0.1  # another solution
    assert problem.pose_goal.met_by(problem.robot, result.trajectory.goal)
    assert result.planning_time <= problem.time_limit + 0.02
    from rkhs_planner.timing import certified_timing

    timed = certified_timing(problem, result)  # the problem as posed, its other solution
    assert timed.certificate.ok and np.allclose(timed.timed.positions[-1], result.trajectory.goal)
