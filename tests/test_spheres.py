"""Body spheres: they cover the collision geometry, and Robot's kinematics of them are right.

Uses the real example-robot-data Panda, robots/panda_spheres.yaml and the `robot` fixture
(rkhs_planner.robot.load_panda()) from conftest.py.
"""

from __future__ import annotations

import coal
import example_robot_data
import numpy as np
import pinocchio as pin
import pytest
import yaml

from rkhs_planner.body_spheres import DEFAULT_SPHERES, PANDA_SPHERE_LINKS

LINKS = PANDA_SPHERE_LINKS
# Box corner k: bit 2 of k gives the sign of x, bit 1 of y, bit 0 of z (0 is -, 1 is +).
BOX_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
BOX_TRIANGLES = np.array(
    [[0, 1, 2], [1, 3, 2], [4, 6, 5], [5, 6, 7], [0, 4, 1], [1, 4, 5],
     [2, 3, 6], [3, 7, 6], [0, 2, 4], [2, 6, 4], [1, 5, 3], [3, 5, 7]]
)  # fmt: skip


@pytest.fixture(scope="module")
def spec():
    return yaml.safe_load(DEFAULT_SPHERES.read_text())


@pytest.fixture(scope="module")
def link_meshes():
    """Per link: list of (vertices, triangles) of its collision geometry in the link frame."""
    wrapper = example_robot_data.robots_loader.ROBOTS["panda"]().robot
    model = wrapper.model
    meshes: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for obj in wrapper.collision_model.geometryObjects:
        link = model.frames[obj.parentFrame].name
        frame = model.frames[model.getFrameId(link)]
        assert frame.parentJoint == obj.parentJoint
        geom = obj.geometry
        if isinstance(geom, coal.Box):
            vertices, triangles = BOX_SIGNS * np.asarray(geom.halfSide), BOX_TRIANGLES
        else:
            assert isinstance(geom, coal.BVHModelBase), type(geom)
            vertices = np.asarray(geom.vertices(), dtype=float)
            tris = [geom.tri_indices(i) for i in range(geom.num_tris)]
            triangles = np.array([[t[0], t[1], t[2]] for t in tris])
        link_from_geom = frame.placement.inverse() * obj.placement
        vertices = vertices @ link_from_geom.rotation.T + link_from_geom.translation
        meshes.setdefault(link, []).append((vertices, triangles))
    return meshes


def _spheres(spec, link) -> np.ndarray:
    return np.asarray(spec["links"][link], dtype=float).reshape(-1, 4)


def _margin(points: np.ndarray, spheres: np.ndarray) -> np.ndarray:
    """Per point: how far inside the sphere it is deepest in (negative: outside all)."""
    d = np.linalg.norm(points[:, None, :] - spheres[None, :, :3], axis=-1)
    return (spheres[None, :, 3] - d).max(axis=1)


def test_file_covers_every_link(spec, link_meshes):
    assert spec["robot"] == "panda"
    assert 0 < spec["padding"] < 0.01
    assert set(spec["links"]) == set(LINKS) == set(link_meshes)
    for link in LINKS:
        s = _spheres(spec, link)
        assert len(s) >= 1 and np.all(s[:, 3] > 0), link


@pytest.mark.parametrize("link", LINKS)
def test_vertices_inside_own_link_spheres(spec, link_meshes, link):
    """Every mesh vertex and box corner lies at least the padding inside a sphere."""
    spheres = _spheres(spec, link)
    vertices = np.concatenate([v for v, _ in link_meshes[link]])
    margin = _margin(vertices, spheres)
    worst = int(np.argmin(margin))
    assert margin[worst] >= spec["padding"] - 1e-9, (
        f"{link}: vertex {vertices[worst]} is {margin[worst] * 1e3:.3f} mm inside its nearest "
        f"sphere, less than the padding {spec['padding'] * 1e3:.2f} mm"
    )


@pytest.mark.parametrize("link", LINKS)
def test_surface_between_vertices_covered(spec, link_meshes, link):
    """Random surface points, between the samples the fit used, are inside the spheres: with
    the padding in their radii the spheres cover the whole surface, not only its samples."""
    rng = np.random.default_rng(12345)
    spheres = _spheres(spec, link)
    for vertices, triangles in link_meshes[link]:
        corners = vertices[triangles]
        area = 0.5 * np.linalg.norm(
            np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1
        )
        n = 4000
        pick = rng.choice(len(corners), size=n, p=area / area.sum())
        u, v = rng.random(n), rng.random(n)
        flip = u + v > 1
        u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
        c = corners[pick]
        pts = c[:, 0] + u[:, None] * (c[:, 1] - c[:, 0]) + v[:, None] * (c[:, 2] - c[:, 0])
        assert _margin(pts, spheres).min() >= -1e-9, link


def test_spheres_loaded_in_file_order(spec, robot):
    names = [link for link, spheres in spec["links"].items() for _ in spheres]
    assert robot.spheres.link == tuple(names)
    assert len(robot.spheres) == len(names)
    radii = np.concatenate([_spheres(spec, link)[:, 3] for link in spec["links"]])
    np.testing.assert_array_equal(robot.spheres.radius, radii)


def _random_configurations(robot, n, seed):
    rng = np.random.default_rng(seed)
    return robot.lower + rng.random((n, robot.dof)) * (robot.upper - robot.lower)


def test_sphere_centers_match_pinocchio_frames(spec, robot):
    model = robot.model
    data = model.createData()
    local = np.concatenate([_spheres(spec, link)[:, :3] for link in spec["links"]])
    frame_ids = [model.getFrameId(link) for link in robot.spheres.link]
    Q = _random_configurations(robot, 5, seed=1)
    centres = robot.sphere_centers(Q)
    assert centres.shape == (len(Q), len(robot.spheres), 3)
    for q, got in zip(Q, centres, strict=True):
        qf = np.concatenate([q, [robot.finger, robot.finger]])
        pin.framesForwardKinematics(model, data, qf)
        want = np.array([data.oMf[f].act(c) for f, c in zip(frame_ids, local, strict=True)])
        np.testing.assert_allclose(got, want, atol=1e-12)


def test_sphere_jacobians_match_finite_differences(robot):
    index = np.arange(len(robot.spheres))
    h = 1e-6
    for q in _random_configurations(robot, 3, seed=2):
        J = robot.sphere_jacobians(q, index)
        assert J.shape == (len(index), 3, robot.dof)
        steps = np.eye(robot.dof) * h
        plus = robot.sphere_centers(q + steps)  # (7, M, 3)
        minus = robot.sphere_centers(q - steps)
        fd = np.transpose((plus - minus) / (2 * h), (1, 2, 0))  # (M, 3, 7)
        np.testing.assert_allclose(J, fd, atol=1e-5)


def test_sphere_jacobians_are_pinocchios(robot):
    """The compiled Jacobians (`chain.point_jacobians`) against pinocchio's own: each
    sphere's parent joint Jacobian in the world-aligned frame, moved to the sphere's
    centre, J_v - [r]_x J_w."""
    model, data = robot.model, robot.model.createData()
    index = np.arange(len(robot.spheres))
    for q in _random_configurations(robot, 3, seed=5):
        got = robot.sphere_jacobians(q, index)
        pin.computeJointJacobians(model, data, robot.full_configuration(q))
        for i, (j, c) in enumerate(zip(robot.spheres.joint, robot.spheres.center, strict=True)):
            J = pin.getJointJacobian(model, data, int(j), pin.LOCAL_WORLD_ALIGNED)[:, : robot.dof]
            r = data.oMi[int(j)].rotation @ c
            want = J[:3] - np.cross(r[:, None], J[3:], axis=0)
            np.testing.assert_allclose(got[i], want, atol=1e-12)


def test_world_vertices_covered_at_random_configurations(spec, robot):
    """End to end, without the link-frame mapping: each geometry's vertices placed in the
    world by pinocchio lie inside that link's spheres placed by Robot.sphere_centers."""
    model, gmodel = robot.model, robot.collision_model
    data, gdata = model.createData(), pin.GeometryData(gmodel)
    names = np.array(robot.spheres.link)
    for q in _random_configurations(robot, 2, seed=3):
        centres = robot.sphere_centers(q)[0]
        pin.updateGeometryPlacements(
            model, data, gmodel, gdata, np.concatenate([q, [robot.finger, robot.finger]])
        )
        for k, obj in enumerate(gmodel.geometryObjects):
            geom = obj.geometry
            if isinstance(geom, coal.Box):
                local = BOX_SIGNS * np.asarray(geom.halfSide)
            else:
                local = np.asarray(geom.vertices(), dtype=float)
            world = local @ gdata.oMg[k].rotation.T + gdata.oMg[k].translation
            mine = names == model.frames[obj.parentFrame].name
            spheres = np.column_stack([centres[mine], robot.spheres.radius[mine]])
            assert _margin(world, spheres).min() >= spec["padding"] - 1e-9, obj.name
