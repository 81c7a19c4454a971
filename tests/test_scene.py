import re

import coal
import numpy as np
import pytest

from rkhs_planner.errors import PlanningInputError
from rkhs_planner.scene import load_scene, parse_scene

RNG = np.random.default_rng(7)


def one(kind, dims, position=(0.1, -0.2, 0.3), orientation=(0.1, 0.2, 0.3, 0.9)):
    return parse_scene(
        {
            "world": {
                "collision_objects": [
                    {
                        "id": "o",
                        "primitives": [{"type": kind, "dimensions": list(dims)}],
                        "primitive_poses": [{"position": position, "orientation": orientation}],
                    }
                ]
            }
        }
    )


def local(scene, points):
    obj = scene.objects[0]
    return (points - obj.translation) @ obj.rotation


def box_sdf(p, half):
    q = np.abs(p) - half
    return np.linalg.norm(np.maximum(q, 0), axis=-1) + np.minimum(q.max(axis=-1), 0)


def cylinder_sdf(p, height, radius):
    q = np.stack([np.linalg.norm(p[:, :2], axis=1) - radius, np.abs(p[:, 2]) - height / 2], 1)
    return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)


def test_primitive_arrays_put_world_points_in_each_objects_frame():
    """The arrays the compiled loops read: object o sees p at p @ rotation[o] -
    local_translation[o], its frame as `SceneObject` states it; codes name the kinds."""
    from rkhs_planner.scene import SUPPORTED

    scene = (
        one("box", (0.3, 0.2, 0.4))
        .add_cylinder("can", 0.2, 0.05, ((0.4, 0.1, 0.2), (0.3, 0.0, 0.1, 0.9)))
        .add_sphere("ball", 0.1, ((-0.2, 0.3, 0.5), (0, 0, 0, 1)))
    )
    arrays = scene.primitive_arrays
    p = np.random.default_rng(3).uniform(-1, 1, (20, 3))
    for o, obj in enumerate(scene.objects):
        mine = p @ arrays.rotation[o] - arrays.local_translation[o]
        assert np.allclose(mine, (p - obj.translation) @ obj.rotation, atol=1e-12)
        assert np.array_equal(arrays.half_extents[o], obj.half_extents)
        assert SUPPORTED[arrays.codes[o]] == obj.kind
    empty = parse_scene({}).primitive_arrays
    assert [a.shape for a in empty] == [(0, 3, 3), (0, 3), (0, 3), (0,)]


@pytest.mark.parametrize(
    ("kind", "dims", "sdf"),
    [
        ("box", (0.3, 0.2, 0.4), lambda p: box_sdf(p, np.array([0.15, 0.1, 0.2]))),
        ("cylinder", (0.4, 0.1), lambda p: cylinder_sdf(p, 0.4, 0.1)),
        ("sphere", (0.12,), lambda p: np.linalg.norm(p, axis=1) - 0.12),
    ],
)
def test_sphere_distances_match_analytic(kind, dims, sdf):
    scene = one(kind, dims)
    centers = scene.objects[0].translation + RNG.uniform(-0.3, 0.3, (400, 3))
    r = RNG.uniform(0.01, 0.06, 400)
    d, grad, owner = scene.sphere_distances(centers, r)
    expected = sdf(local(scene, centers)) - r
    assert (d < 0).sum() > 20 and (d > 0).sum() > 20  # both sides were exercised
    assert np.allclose(d, expected, atol=1e-9) and np.all(owner == 0)
    # coal, the library the exact mesh check uses, agrees wherever the centre is outside
    # (with the centre inside a cylinder coal measures to the curved side only)
    obj = scene.objects[0]
    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    for i in np.flatnonzero(expected + r > 0)[:100]:
        result = coal.DistanceResult()
        probe = coal.Transform3s(np.eye(3), centers[i])
        reference = coal.distance(
            coal.Sphere(r[i]), probe, obj.geometry, obj.transform, request, result
        )
        assert abs(d[i] - reference) < 1e-6
    # gradient against central differences, away from the medial set where it jumps
    h = 1e-6
    for i in np.flatnonzero(np.abs(expected) > 0.005)[:60]:
        fd = [
            (
                sdf(local(scene, centers[i] + h * e)[None])
                - sdf(local(scene, centers[i] - h * e)[None])
            )[0]
            / (2 * h)
            for e in np.eye(3)
        ]
        if np.linalg.norm(fd) > 0.999:  # skip points where the sdf has a kink
            assert np.allclose(grad[i], fd, atol=1e-4), (i, grad[i], fd)


def test_nearest_object_is_reported():
    scene = parse_scene(
        {
            "world": {
                "collision_objects": [
                    {
                        "id": name,
                        "primitives": [{"type": "box", "dimensions": [0.1, 0.1, 0.1]}],
                        "primitive_poses": [{"position": [x, 0, 0], "orientation": [0, 0, 0, 1]}],
                    }
                    for name, x in (("near", 1.0), ("far", -2.0))
                ]
            }
        }
    )
    d, grad, owner = scene.sphere_distances(np.array([[3.0, 0.0, 0.0]]), 0.05)
    assert owner[0] == 0 and np.isclose(d[0], 3.0 - 1.05 - 0.05)
    assert np.allclose(grad[0], [1.0, 0.0, 0.0])


def test_empty_scene_has_no_obstacles():
    d, grad, owner = parse_scene({"world": {"collision_objects": []}}).sphere_distances(
        np.zeros((4, 3)), 0.1
    )
    assert np.all(np.isinf(d))


def test_object_pose_composes_with_primitive_pose():
    spec = {
        "world": {
            "collision_objects": [
                {
                    "id": "shelf",
                    "pose": {"position": [1, 0, 0], "orientation": [0, 0, 0.7071068, 0.7071068]},
                    "primitives": [{"type": "box", "dimensions": [0.1, 0.1, 0.1]}],
                    "primitive_poses": [{"position": [0.5, 0, 0], "orientation": [0, 0, 0, 1]}],
                }
            ]
        }
    }
    obj = parse_scene(spec).objects[0]
    assert np.allclose(obj.translation, [1.0, 0.5, 0.0])


def test_dict_style_poses_are_read():
    scene = one("box", (1, 1, 1), {"x": 1, "y": 2, "z": 3}, {"x": 0, "y": 0, "z": 0, "w": 1})
    assert np.allclose(scene.objects[0].translation, [1, 2, 3])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "world: {collision_objects: [{id: a, primitives: [{type: cone, dimensions: [1, 1]}],"
            " primitive_poses: [{position: [0, 0, 0]}]}]}",
            "unsupported primitive type 'cone'",
        ),
        (
            "world: {collision_objects: [{id: a, primitives: [{type: box, dimensions: [1, 1]}],"
            " primitive_poses: [{position: [0, 0, 0]}]}]}",
            "needs 3 positive dimensions",
        ),
        (
            "world: {collision_objects: [{id: a, primitives: [{type: box, dimensions: [1, 1, 1]}],"
            " primitive_poses: []}]}",
            "1 primitives but 0 primitive_poses",
        ),
        (
            "world: {collision_objects: [{id: a, primitives: [{type: sphere, dimensions: [1]}],"
            " primitive_poses: [{position: [0, .nan, 0]}]}]}",
            "finite numbers",
        ),
        ("wrold: {collision_objects: []}", "unknown field(s) 'wrold'"),
        ("world: {collision_object: []}", "unknown field(s) 'collision_object'"),
        ("world: {octomap: {octomap: {data: [1, 2]}}}", "octomaps are not supported"),
        ("link_padding: [{link_name: panda_hand, padding: 0.01}]", "link padding is not"),
        ("link_scale: [{link_name: panda_hand, scale: 1.1}]", "link scale is not"),
        (
            "world: {collision_objects: [{id: a, header: {frame_id: shelf}, primitives: [{type:"
            " sphere, dimensions: [1]}], primitive_poses: [{position: [0, 0, 0]}]}]}",
            "unknown frame 'shelf'",
        ),
        (
            "fixed_frame_transforms: [{child_frame_id: world, transform: {translation: [1, 0,"
            " 0], rotation: [0, 0, 0, 1]}}]",
            "the planner's world frame",
        ),
        ("world: [unclosed", "not valid YAML"),
        ("- just\n- a list\n", "not a YAML mapping"),
    ],
)
def test_malformed_scenes_are_rejected_with_reason(tmp_path, text, message):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    with pytest.raises(PlanningInputError, match=re.escape(message)):
        load_scene(path)


def test_an_object_posed_in_a_fixed_frame_is_placed_through_its_transform():
    """MoveIt's fixed_frame_transforms name frames an object may be posed in: a sphere at
    (0.5, 0, 0) in a frame 1 m along x and turned 90 degrees about z is at (1, 0.5, 0); an
    octomap without data and the world's own frames (with or without a slash) change
    nothing, nor do a zero padding and a unit scale."""
    s = np.sqrt(0.5)
    spec = {
        "link_padding": [{"link_name": "panda_hand", "padding": 0.0}],
        "link_scale": [{"link_name": "panda_hand", "scale": 1.0}],
        "fixed_frame_transforms": [
            {"child_frame_id": "world", "transform": {"translation": [0, 0, 0]}},
            {
                "header": {"frame_id": "/world"},
                "child_frame_id": "shelf",
                "transform": {"translation": [1, 0, 0], "rotation": [0, 0, s, s]},
            },
        ],
        "world": {
            "octomap": {"octomap": {"data": []}},
            "collision_objects": [
                {
                    "id": frame or "none",
                    "header": {"frame_id": frame},
                    "primitives": [{"type": "sphere", "dimensions": [0.1]}],
                    "primitive_poses": [{"position": [0.5, 0, 0]}],
                }
                for frame in ("shelf", "/world", "panda_link0", None)
            ],
        },
    }
    shelf, *world = parse_scene(spec).objects
    assert np.allclose(shelf.translation, [1.0, 0.5, 0.0])
    assert np.allclose(shelf.rotation, [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    for obj in world:
        assert np.allclose(obj.translation, [0.5, 0, 0]) and np.allclose(obj.rotation, np.eye(3))


def test_missing_scene_file_is_a_clear_error(tmp_path):
    with pytest.raises(PlanningInputError, match="cannot read scene file"):
        load_scene(tmp_path / "nope.yaml")


def test_collision_model_set_up_grows_about_linearly_with_the_objects(robot):
    """Collision pairs were registered one at a time (12 s for 3007 objects): ten times the
    objects now cost about ten times the set-up, far from a hundred."""
    import time

    from rkhs_planner.collision import CollisionModel
    from rkhs_planner.scene import parse_scene

    def scene(n):
        box = {"type": "box", "dimensions": [0.01, 0.01, 0.01]}
        objs = [
            {
                "id": f"o{i}",
                "primitives": [box],
                "primitive_poses": [{"position": [2 + 0.02 * (i % 50), 0.02 * (i // 50), 0]}],
            }
            for i in range(n)
        ]
        return parse_scene({"world": {"collision_objects": objs}})

    def set_up(s):
        best = np.inf
        for _ in range(3):
            t = time.perf_counter()
            CollisionModel.build(robot, s)
            best = min(best, time.perf_counter() - t)
        return best

    small, large = scene(300), scene(3000)
    assert set_up(large) < 30 * set_up(small) + 0.05
    n_pairs = 3000 * robot.collision_model.ngeoms + len(robot.self_pairs)
    assert len(CollisionModel.build(robot, large).pair_a) == n_pairs


def test_a_scene_built_in_python_writes_moveit_yaml_that_loads_back_the_same(tmp_path):
    import pinocchio as pin

    from rkhs_planner.scene import Scene, load_scene

    scene = (
        Scene(())
        .add_box("table", (1.0, 0.8, 0.05), ((0.6, 0.0, 0.3), (0, 0, 0, 1)))
        .add_cylinder(
            "can", 0.12, 0.03, pin.SE3(pin.utils.rotate("x", 0.3), np.array([0.5, 0.1, 0.4]))
        )
        .add_sphere("ball", 0.05, ((0.4, -0.3, 0.5), (0, 0, 0.3826834, 0.9238795)))
    )
    path = tmp_path / "scene.yaml"
    scene.save(path)
    again = load_scene(path)
    assert [o.name for o in again.objects] == ["table", "can", "ball"]
    for a, b in zip(scene.objects, again.objects, strict=True):
        assert (a.kind, a.dimensions) == (b.kind, b.dimensions)
        assert np.allclose(a.rotation, b.rotation, atol=1e-12)
        assert np.array_equal(a.translation, b.translation)
    moved = scene.move("can", ((0.5, 0.15, 0.4), (0, 0, 0, 1)))
    assert np.allclose(moved.object("can").translation, [0.5, 0.15, 0.4])
    assert np.allclose(scene.object("can").translation, [0.5, 0.1, 0.4])  # a value: unchanged
    assert [o.name for o in moved.remove("ball").objects] == ["table", "can"]
    with pytest.raises(PlanningInputError, match="already in the scene"):
        scene.add_box("table", (1, 1, 1))
    with pytest.raises(PlanningInputError, match="no object 'cup'"):
        scene.remove("cup")
    with pytest.raises(PlanningInputError, match="positive dimensions"):
        scene.add_box("flat", (1, 1, 0))
