"""Manipulation: held objects, straight hand motions, plan_to_pose, pick and place."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
import yaml

from rkhs_planner import PlanningInputError, load_problem, load_scene, plan, plan_to_pose
from rkhs_planner.attached import HeldObject, attach, cover_spheres, parse_attached
from rkhs_planner.cartesian import plan_straight, straight_path
from rkhs_planner.pose_goal import frame_pose
from rkhs_planner.problem import DEFAULT_REQUEST, DEFAULT_SCENE, SCENES_DIR
from rkhs_planner.scene import parse_object
from rkhs_planner.tasks import pick_and_place
from rkhs_planner.validation import CollisionChecker

TOUCH = ["panda_hand", "panda_leftfinger", "panda_rightfinger"]
ROOT = SCENES_DIR.parent
PICK_SCENE = SCENES_DIR / "countertop" / "pick_and_place.yaml"


def _rod(length: float = 0.5) -> dict:
    """A rod held across the hand, sticking out sideways (MoveIt's layout, link frame)."""
    return {
        "link_name": "panda_hand",
        "touch_links": TOUCH,
        "object": {
            "id": "rod",
            "header": {"frame_id": "panda_hand"},
            "primitives": [{"type": "box", "dimensions": [0.03, length, 0.03]}],
            "primitive_poses": [{"position": [0, 0, 0.1], "orientation": [0, 0, 0, 1]}],
        },
    }


def _request_with(tmp_path, attached: list) -> str:
    spec = yaml.safe_load(DEFAULT_REQUEST.read_text())
    spec["start_state"]["attached_collision_objects"] = attached
    path = tmp_path / "request.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_a_held_object_makes_the_planner_go_around(tmp_path):
    plain = load_problem()
    holding = load_problem(DEFAULT_SCENE, _request_with(tmp_path, [_rod()]))
    assert holding.robot.collision_model.ngeoms == plain.robot.collision_model.ngeoms + 1
    ignoring = plan(plain)
    assert ignoring.success
    with_rod = CollisionChecker(holding.robot, holding.scene)
    rejected = with_rod.check(ignoring.trajectory, ends=(plain.start, plain.goal))
    assert not rejected.ok and "held/rod" in rejected.reason
    around = plan(holding)
    assert around.success and around.certified_clearance > 0
    assert with_rod.check(around.trajectory, ends=(plain.start, plain.goal)).ok


def test_a_held_object_may_touch_its_touch_links_only():
    problem = load_problem()
    inside_fingers = parse_object(
        {
            "id": "peg",
            "primitives": [{"type": "cylinder", "dimensions": [0.06, 0.035]}],
            "primitive_poses": [{"position": [0, 0, 0.1], "orientation": [0, 0, 0, 1]}],
        },
        "peg",
        "peg",
    )
    touching = attach(
        problem.robot, [HeldObject("peg", "panda_hand", tuple(inside_fingers), tuple(TOUCH))]
    )
    assert CollisionChecker(touching, problem.scene).state_is_free(problem.start)[0]
    no_touch = attach(problem.robot, [HeldObject("peg", "panda_hand", tuple(inside_fingers), ())])
    free, pair = CollisionChecker(no_touch, problem.scene).state_is_free(problem.start)
    assert not free and "finger" in pair


def test_an_object_given_in_the_world_frame_is_held_where_it_is(tmp_path):
    problem = load_problem()
    in_link = parse_attached([_rod()], problem.robot, problem.start, "x")[0].parts[0]
    M = frame_pose(problem.robot, problem.start, "panda_hand") * pin.SE3(
        np.eye(3), np.array([0, 0, 0.1])
    )
    world = _rod()
    world["object"]["header"] = {"frame_id": "world"}
    q = pin.Quaternion(M.rotation)
    world["object"]["primitive_poses"] = [
        {"position": M.translation.tolist(), "orientation": [q.x, q.y, q.z, q.w]}
    ]
    in_world = parse_attached([world], problem.robot, problem.start, "x")[0].parts[0]
    assert np.allclose(in_world.translation, in_link.translation, atol=1e-9)
    assert np.allclose(in_world.rotation, in_link.rotation, atol=1e-9)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"link_name": "panda_nose"}, "unknown link_name"),
        ({"touch_links": ["panda_tail"]}, "unknown touch links"),
        ({"touch_links": "panda_hand"}, "touch_links must be a list"),
        ({"object": {"id": "m", "meshes": [{}]}}, "meshes"),
        (
            {
                "object": {
                    "id": "x",
                    "header": {"frame_id": "moon"},
                    "primitives": [{"type": "box", "dimensions": [0.1, 0.1, 0.1]}],
                    "primitive_poses": [{}],
                }
            },
            "unknown frame",
        ),  # noqa: E501
        ({"object": {"id": "e", "primitives": []}}, "no primitives"),
    ],
)
def test_bad_attached_objects_are_refused_with_the_reason(tmp_path, change, message):
    entry = {**_rod(), **change}
    with pytest.raises(PlanningInputError, match=message):
        load_problem(DEFAULT_SCENE, _request_with(tmp_path, [entry]))


@pytest.mark.parametrize(
    "kind, dims",
    [
        ("box", (0.04, 0.2, 0.01)),
        ("box", (0.3, 0.1, 0.12)),
        ("cylinder", (0.12, 0.03)),
        ("cylinder", (0.05, 0.2)),
    ],
)
def test_cover_spheres_hold_the_whole_primitive(kind, dims):
    part = parse_object(
        {
            "id": "p",
            "primitives": [{"type": kind, "dimensions": list(dims)}],
            "primitive_poses": [{}],
        },
        "p",
        "p",
    )[0]
    centres, radii = cover_spheres(part)
    rng = np.random.default_rng(0)
    half = part.half_extents
    points = rng.uniform(-half, half, (20000, 3))
    if kind == "cylinder":
        points = points[np.linalg.norm(points[:, :2], axis=1) <= half[0]]
    inside = np.linalg.norm(points[:, None] - centres[None], axis=2) <= radii[None] + 1e-12
    assert inside.any(axis=1).all()
    assert len(radii) <= 60 and radii.max() <= 0.5 * np.linalg.norm(2 * half) + 1e-12


def test_a_straight_hand_motion_keeps_its_orientation_and_is_certified():
    problem = load_problem()
    result = plan_straight(problem, distance=0.08, frame="panda_hand_tcp", axis=(0, 0, -1))
    assert result.success and result.validation.certified_clearance > 0
    Q = result.trajectory.coeffs
    M0 = frame_pose(problem.robot, Q[0], "panda_hand_tcp")
    for k, q in enumerate(Q):
        M = frame_pose(problem.robot, q, "panda_hand_tcp")
        offset = M0.actInv(M.translation)
        assert np.linalg.norm(offset[:2]) < 1e-4 and abs(offset[2] + min(0.08, 0.005 * k)) < 1e-4
        assert np.abs(pin.log3(M0.rotation.T @ M.rotation)).max() < 1e-4


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"distance": -0.1}, "positive distance"),
        ({"axis": (0, 0, 0)}, "nonzero"),
        ({"frame": "panda_nose"}, "no frame"),
        ({"distance": 3.0}, "cannot move 3 m straight"),
    ],
)
def test_impossible_straight_motions_are_refused(kwargs, message):
    problem = load_problem()
    args = {"distance": 0.05, "frame": "panda_hand_tcp", "axis": (0, 0, -1), **kwargs}
    with pytest.raises(PlanningInputError, match=message):
        straight_path(problem.robot, problem.start, **args)


def test_plan_to_pose_reaches_the_pose_within_tolerance():
    problem = load_problem()
    target = frame_pose(problem.robot, problem.goal, "panda_hand")
    q = pin.Quaternion(target.rotation)
    result = plan_to_pose(
        problem.scene, problem.start, "panda_hand", (target.translation, [q.x, q.y, q.z, q.w])
    )
    assert result.success
    M = frame_pose(problem.robot, result.trajectory.goal, "panda_hand")
    assert np.linalg.norm(M.translation - target.translation) <= 1e-3
    assert np.abs(pin.log3(target.rotation.T @ M.rotation)).max() <= 0.01
    assert plan_to_pose(problem, pose=target).success


@pytest.mark.parametrize(
    "args, kwargs, message",
    [
        (("panda_nose", ((0.4, 0, 0.3), (0, 0, 0, 1))), {}, "unknown link"),
        (("panda_hand", ((0.4, 0, 0.3), (0, 0, 0, 0))), {}, "zero quaternion"),
        (("panda_hand", ((0.4, 0, 0.3), (1, 0, 0, 0))), {"position_tolerance": -1.0}, "positive"),
        (("panda_hand", ((3.0, 0, 0.3), (1, 0, 0, 0))), {}, "unreachable"),
    ],
)
def test_bad_pose_targets_are_refused(args, kwargs, message):
    problem = load_problem()
    with pytest.raises(PlanningInputError, match=message):
        plan_to_pose(problem.scene, problem.start, *args, **kwargs)


@pytest.fixture(scope="module")
def task():
    problem = load_problem()
    return pick_and_place(
        load_scene(PICK_SCENE), problem.start, "can", (0.30, -0.25), robot=problem.robot
    )


def test_pick_and_place_certifies_and_times_every_step(task):
    assert task.success, task.message
    assert [s.name for s in task.steps] == [
        "to pre-grasp",
        "approach",
        "lift",
        "carry",
        "place",
        "retreat",
    ]
    for a, b in zip(task.steps, task.steps[1:], strict=False):
        assert np.abs(a.result.trajectory.goal - b.result.trajectory.start).max() < 1e-9
    for step in task.steps:
        assert step.timing.certificate.ok and max(step.timing.timed.peak_ratios()) <= 1.0 + 1e-4
        holding = step.name in ("lift", "carry", "place")
        assert (step.held is not None) == holding
        names = [g.name for g in step.robot.collision_model.geometryObjects]
        assert any(n.startswith("held/can") for n in names) == holding
        assert any(o.name == "can" for o in step.scene.objects) != holding
    put = next(o for o in task.steps[-1].scene.objects if o.name == "can")
    assert np.allclose(put.translation, [0.30, -0.25, 0.06], atol=2e-3)


def test_pick_and_place_refuses_what_it_cannot_grasp():
    problem = load_problem()
    scene = load_scene(PICK_SCENE)
    with pytest.raises(PlanningInputError, match="no object"):
        pick_and_place(scene, problem.start, "teapot", (0.3, -0.25), robot=problem.robot)
    with pytest.raises(PlanningInputError, match="finite"):
        pick_and_place(scene, problem.start, "can", (np.nan, 0.0), robot=problem.robot)


def test_the_pick_and_place_script_runs_headless_and_writes_its_playback(tmp_path):
    page, steps = tmp_path / "task.html", tmp_path / "steps"
    done = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "pick_and_place.py"), "--no-show",
         "--html", str(page), "--out", str(steps)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "whole task: success" in done.stdout and page.stat().st_size > 100_000
    records = [json.loads(p.read_text()) for p in sorted(steps.glob("*.json"))]
    assert [r["step"] for r in records][-1] == "retreat" and len(records) == 6
    assert all(r["time_unit"] == "s" and r["certified_clearance_m"] > 0 for r in records)
    lift = yaml.safe_load(next(steps.glob("02_lift.request.yaml")).read_text())
    held = lift["start_state"]["attached_collision_objects"][0]
    assert held["link_name"] == "panda_hand" and held["object"]["id"] == "can"
    reread = load_problem(
        next(steps.glob("02_lift.scene.yaml")), next(steps.glob("02_lift.request.yaml"))
    )
    assert reread.robot.collision_model.ngeoms == load_problem().robot.collision_model.ngeoms + 1


def test_a_held_plan_is_deterministic(tmp_path):
    holding = load_problem(DEFAULT_SCENE, _request_with(tmp_path, [_rod()]))
    a, b = plan(holding), plan(dataclasses.replace(holding))
    assert np.array_equal(a.trajectory.coeffs, b.trajectory.coeffs)


def test_a_goal_set_plan_ends_anywhere_on_the_pose_and_is_certified_there():
    problem = load_problem()
    target = frame_pose(problem.robot, problem.goal, "panda_hand")
    result = plan_to_pose(problem, pose=target, goal_set=True)
    assert result.success and result.certified_clearance > 0
    end = result.trajectory.goal
    M = frame_pose(problem.robot, end, "panda_hand")
    assert np.linalg.norm(M.translation - target.translation) <= 1e-3
    assert np.abs(pin.log3(target.rotation.T @ M.rotation)).max() <= 0.01
    assert np.abs(result.trajectory(np.array([0.0]))[0] - problem.start).max() < 1e-9
    checker = CollisionChecker(problem.robot, problem.scene)
    assert checker.check(result.trajectory, ends=(problem.start, end)).ok


def test_a_goal_set_needs_a_pose_goal():
    problem = load_problem()
    with pytest.raises(PlanningInputError, match="goal set needs a pose goal"):
        dataclasses.replace(problem, goal_set=True)
