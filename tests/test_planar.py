"""Planar worlds: the 3-DoF arm and the point robot are sound Robots, their scenes are what
the paper's 2-D experiments need, and the planner solves them."""

from __future__ import annotations

import coal
import matplotlib
import numpy as np
import pinocchio as pin
import pytest

from rkhs_planner import PlannerOptions, plan
from rkhs_planner.planar import (
    ARM_GOAL,
    ARM_START,
    MAZE_GOAL,
    MAZE_START,
    draw,
    maze_scene,
    planar_arm,
    point_robot,
    random_scene,
)
from rkhs_planner.problem import Problem
from rkhs_planner.result import PlanResult
from rkhs_planner.trajectory import KernelTrajectory
from rkhs_planner.validation import CollisionChecker

matplotlib.use("Agg")
RNG = np.random.default_rng(5)


@pytest.fixture(scope="module")
def arm():
    return planar_arm()


@pytest.fixture(scope="module")
def point():
    return point_robot()


def _random_configurations(robot, n):
    return RNG.uniform(robot.lower, robot.upper, (n, robot.dof))


@pytest.mark.parametrize("which", ["arm", "point"])
def test_sphere_centres_and_jacobians_match_pinocchio(which, arm, point):
    robot = arm if which == "arm" else point
    Q = _random_configurations(robot, 5)
    C = robot.sphere_centers(Q)
    data = robot.model.createData()
    index = np.arange(len(robot.spheres))
    for q, c in zip(Q, C, strict=True):
        pin.framesForwardKinematics(robot.model, data, q)
        for k, link in enumerate(robot.spheres.link):
            frame = data.oMf[robot.model.getFrameId(link)]
            # link frames sit on their joints, so joint-frame centres are link-frame centres
            assert np.allclose(frame.act(robot.spheres.center[k]), c[k], atol=1e-12)
        J = robot.sphere_jacobians(q, index)
        eps = 1e-6
        for j in range(robot.dof):
            dq = np.zeros(robot.dof)
            dq[j] = eps
            fd = (robot.sphere_centers(q + dq)[0] - robot.sphere_centers(q - dq)[0]) / (2 * eps)
            assert np.allclose(J[:, :, j], fd, atol=1e-6)


def _capsule_surface(geometry: coal.Capsule, n: int = 400) -> np.ndarray:
    """Points on a coal capsule's surface (axis = local z), in the capsule's frame."""
    r, h = geometry.radius, geometry.halfLength
    z = RNG.uniform(-h, h, n)
    phi = RNG.uniform(0, 2 * np.pi, n)
    side = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    u = RNG.normal(size=(n, 3))
    u *= r / np.linalg.norm(u, axis=1, keepdims=True)
    caps = u + np.where(u[:, 2:] >= 0, h, -h) * np.array([0, 0, 1.0])
    return np.concatenate([side, caps])


def test_spheres_cover_each_capsule(arm):
    model, spheres = arm.model, arm.spheres
    for geom in arm.collision_model.geometryObjects:
        assert isinstance(geom.geometry, coal.Capsule)
        link = model.frames[geom.parentFrame].name
        R, p = geom.placement.rotation, geom.placement.translation
        local = _capsule_surface(geom.geometry) @ R.T + p  # in the link frame
        mine = np.array([name == link for name in spheres.link])
        d = np.linalg.norm(local[:, None] - spheres.center[mine][None], axis=-1)
        inside = (d <= spheres.radius[mine][None] + 1e-12).any(axis=1)
        assert inside.all(), f"{link}: {np.count_nonzero(~inside)} surface points uncovered"
        # and the capsule runs along the link from its joint to the next one
        h = geom.geometry.halfLength
        ends = np.array([[0, 0, -h], [0, 0, h]]) @ R.T + p
        assert np.allclose(np.sort(ends[:, 0]), [0.0, 2 * h]) and np.allclose(ends[:, 1:], 0)


def test_arm_model_is_planar_with_mass_and_self_pairs(arm):
    assert arm.dof == 3 and arm.fixed_values == ()
    q = _random_configurations(arm, 1)[0]
    M = arm.inertia(q)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    assert np.allclose(arm.sphere_centers(q)[0][:, 2], 0.0)
    names = [g.name for g in arm.collision_model.geometryObjects]
    assert [(names[a], names[b]) for a, b in arm.self_pairs] == [("link1", "link3")]
    data = arm.model.createData()
    pin.framesForwardKinematics(arm.model, data, np.zeros(3))
    assert np.allclose(data.oMf[arm.model.getFrameId("tip")].translation, [1.0, 0, 0])


def test_folded_arm_self_collides(arm):
    checker = CollisionChecker(arm, random_scene(0, n_obstacles=0))
    free, pair = checker.state_is_free(np.array([0.0, 2.6, 2.6]))
    assert not free and pair == "link1 - link3"
    assert checker.state_is_free(np.zeros(3))[0]


def test_random_scenes_are_deterministic_and_leave_start_and_goal_free(arm):
    a, b, c = random_scene(3), random_scene(3), random_scene(4)
    assert len(a) == 12
    assert all(
        np.array_equal(x.translation, y.translation) and x.dimensions == y.dimensions
        for x, y in zip(a.objects, b.objects, strict=True)
    )
    assert not np.allclose(a.objects[0].translation, c.objects[0].translation)
    line_collides = 0
    for seed in range(10):
        scene = random_scene(seed)
        assert all(o.kind == "cylinder" and o.translation[2] == 0 for o in scene.objects)
        checker = CollisionChecker(arm, scene)
        assert checker.state_is_free(ARM_START)[0] and checker.state_is_free(ARM_GOAL)[0]
        line = KernelTrajectory.straight(ARM_START, ARM_GOAL, None)
        line_collides += not checker.check(line).ok
    assert line_collides >= 6


def test_arm_plans_random_scenes(arm):
    result = plan(Problem(arm, random_scene(0), ARM_START, ARM_GOAL))
    assert isinstance(result, PlanResult) and result.validation is not None
    solved = [plan(Problem(arm, random_scene(s), ARM_START, ARM_GOAL)).success for s in range(10)]
    assert sum(solved) >= 6, solved


def test_maze_blocks_the_straight_line_and_plans_with_defaults(point):
    scene = maze_scene()
    checker = CollisionChecker(point, scene)
    line = KernelTrajectory.straight(MAZE_START, MAZE_GOAL, None)
    assert not checker.check(line).ok
    result = plan(Problem(point, scene, MAZE_START, MAZE_GOAL), PlannerOptions())
    assert result.success, result.message
    y = result.sample(100)[1][:, 1]
    assert y.min() < 0.38 and y.max() > 0.62  # under the top block, over the bottom one


def test_draw_writes_a_figure(tmp_path, arm, point):
    from matplotlib.figure import Figure

    fig = Figure()
    ax1, ax2 = fig.subplots(1, 2)
    Q = np.linspace(ARM_START, ARM_GOAL, 50)
    draw(ax1, random_scene(1), arm, [("line", "k", Q)])
    draw(ax2, maze_scene(), point, [("line", "C1", np.linspace(MAZE_START, MAZE_GOAL, 50))])
    assert len(ax1.patches) == 12 and len(ax2.patches) >= 6
    fig.savefig(tmp_path / "planar.png")
    assert (tmp_path / "planar.png").stat().st_size > 1000
