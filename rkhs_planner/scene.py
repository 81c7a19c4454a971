"""Scenes from MoveIt planning-scene YAML, as coal shapes, with batched sphere signed distances."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import NamedTuple

import coal
import numpy as np
import pinocchio as pin

from . import sdf
from .errors import PlanningInputError
from .yamlio import known_fields, read_yaml

SUPPORTED = ("box", "cylinder", "sphere")


@dataclass(frozen=True)
class SceneObject:
    """One primitive placed in the world: R (3, 3), p (3,) map its local frame to the world."""

    name: str
    kind: str
    dimensions: tuple[float, ...]
    rotation: np.ndarray
    translation: np.ndarray
    geometry: coal.ShapeBase

    @property
    def half_extents(self) -> np.ndarray:
        """Half sizes of the object's local bounding box."""
        if self.kind == "box":
            return 0.5 * np.asarray(self.dimensions)
        if self.kind == "cylinder":
            height, radius = self.dimensions
            return np.array([radius, radius, 0.5 * height])
        return np.full(3, self.dimensions[0])

    @property
    def transform(self) -> coal.Transform3s:
        """The object's pose as coal's transform."""
        return coal.Transform3s(self.rotation, self.translation)


def _vector(value, names: tuple[str, ...], what: str) -> np.ndarray:
    if isinstance(value, dict):
        try:
            value = [value[n] for n in names]
        except KeyError as exc:
            raise PlanningInputError(f"{what} lacks field {exc}") from exc
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise PlanningInputError(f"{what} is not a list of numbers: {value!r}") from exc
    if v.shape != (len(names),) or not np.all(np.isfinite(v)):
        raise PlanningInputError(f"{what} must be {len(names)} finite numbers, got {value!r}")
    return v


def _pose(spec, what: str) -> tuple[np.ndarray, np.ndarray]:
    """A MoveIt pose {position, orientation (x, y, z, w)} as rotation matrix and translation."""
    if spec is None:
        return np.eye(3), np.zeros(3)
    if not isinstance(spec, dict):
        raise PlanningInputError(f"{what} must be a mapping with position and orientation")
    p = _vector(spec.get("position", [0, 0, 0]), ("x", "y", "z"), f"{what}.position")
    q = _vector(spec.get("orientation", [0, 0, 0, 1]), ("x", "y", "z", "w"), f"{what}.orientation")
    return quaternion_matrix(q, f"{what}.orientation"), p


def placement(pose, what: str) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and translation of a pose given as a pinocchio SE3, as (position,
    quaternion x y z w), or None (the identity)."""
    if pose is None:
        return np.eye(3), np.zeros(3)
    if isinstance(pose, pin.SE3):
        return np.array(pose.rotation), np.array(pose.translation)
    try:
        position, orientation = pose
    except (TypeError, ValueError) as exc:
        raise PlanningInputError(f"{what} must be an SE3 or (position, quaternion)") from exc
    p = _vector(position, ("x", "y", "z"), f"{what}.position")
    q = _vector(orientation, ("x", "y", "z", "w"), f"{what}.orientation")
    return quaternion_matrix(q, f"{what}.orientation"), p


def quaternion_matrix(q: np.ndarray, what: str) -> np.ndarray:
    """The rotation matrix of quaternion q = (x, y, z, w), by pinocchio's Quaternion; q is
    scaled by its largest entry before it is normalized, so huge entries do not overflow.
    A zero quaternion is refused."""
    scale = np.abs(q).max()
    if not scale > 0:
        raise PlanningInputError(f"{what} is a zero quaternion")
    x, y, z, w = q / scale
    if np.linalg.norm([x, y, z, w]) < 1e-9:  # denormal entries below the largest
        raise PlanningInputError(f"{what} is a zero quaternion")
    return pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()


def _shape(kind: str, dims: tuple[float, ...], what: str) -> coal.ShapeBase:
    expected = {"box": 3, "cylinder": 2, "sphere": 1}
    if kind not in expected:
        raise PlanningInputError(
            f"{what} has unsupported primitive type {kind!r} (supported: {', '.join(SUPPORTED)})"
        )
    if len(dims) != expected[kind] or not all(math.isfinite(d) and d > 0 for d in dims):
        raise PlanningInputError(
            f"{what}: a {kind} needs {expected[kind]} positive dimensions, got {list(dims)}"
        )
    if kind == "box":
        return coal.Box(*dims)
    if kind == "cylinder":
        height, radius = dims
        return coal.Cylinder(radius, height)
    return coal.Sphere(dims[0])


class PrimitiveArrays(NamedTuple):
    """A scene's objects as arrays, in the order of `Scene.objects`, for compiled loops
    (`sdf`): object o sees a world point p at p @ rotation[o] - local_translation[o]."""

    rotation: np.ndarray  # (O, 3, 3) each object's local frame in the world
    local_translation: np.ndarray  # (O, 3) its position, expressed in its own frame
    half_extents: np.ndarray  # (O, 3) `SceneObject.half_extents`
    codes: np.ndarray  # (O,) int64 primitive kinds, indices into SUPPORTED (sdf.BOX, ...)


@dataclass(frozen=True)
class Scene:
    """The static world: a tuple of primitives, queried in batches for sphere distances."""

    objects: tuple[SceneObject, ...]
    name: str = ""

    def __len__(self) -> int:
        return len(self.objects)

    # Building a scene, as MoveIt's planning-scene interface does; a Scene is a value (like
    # a pinocchio model), so each call returns the changed scene and leaves this one as is.
    def add_box(self, id: str, size, pose=None) -> Scene:
        """This scene with a box of full side lengths `size` (m) at `pose`: a pinocchio SE3
        or (position, quaternion x y z w); the identity by default."""
        return self._added(id, "box", size, pose)

    def add_cylinder(self, id: str, height: float, radius: float, pose=None) -> Scene:
        """This scene with a cylinder along its local z (MoveIt's [height, radius])."""
        return self._added(id, "cylinder", (height, radius), pose)

    def add_sphere(self, id: str, radius: float, pose=None) -> Scene:
        """This scene with a sphere of `radius` m at `pose` (as for `add_box`)."""
        return self._added(id, "sphere", (radius,), pose)

    def move(self, id: str, pose) -> Scene:
        """This scene with object `id` placed at `pose` instead."""
        old = self.object(id)
        R, p = placement(pose, f"{id} pose")
        moved = SceneObject(old.name, old.kind, old.dimensions, R, p, old.geometry)
        return Scene(tuple(moved if o.name == id else o for o in self.objects), self.name)

    def remove(self, id: str) -> Scene:
        """This scene without object `id` (PlanningInputError if it has none)."""
        self.object(id)
        return Scene(tuple(o for o in self.objects if o.name != id), self.name)

    def object(self, id: str) -> SceneObject:
        """The object named `id`, or PlanningInputError."""
        for o in self.objects:
            if o.name == id:
                return o
        raise PlanningInputError(f"no object {id!r} in the scene")

    def _added(self, id: str, kind: str, dims, pose) -> Scene:
        if any(o.name == id for o in self.objects):
            raise PlanningInputError(f"object {id!r} is already in the scene (move or remove it)")
        try:
            dims = tuple(float(x) for x in np.atleast_1d(dims))
        except (TypeError, ValueError) as exc:
            raise PlanningInputError(f"{id}: dimensions must be numbers, got {dims!r}") from exc
        R, p = placement(pose, f"{id} pose")
        added = SceneObject(str(id), kind, dims, R, p, _shape(kind, dims, str(id)))
        return Scene((*self.objects, added), self.name)

    def to_spec(self) -> dict:
        """The scene as a MoveIt planning-scene mapping (`parse_scene` reads it back)."""
        objects = [object_spec(o.name, (o,), "world") for o in self.objects]
        return {"name": self.name, "world": {"collision_objects": objects}, "is_diff": False}

    def save(self, path: str | Path) -> None:
        """Write the scene as MoveIt planning-scene YAML (`load_scene` reads it back)."""
        import yaml

        Path(path).write_text(yaml.safe_dump(self.to_spec(), sort_keys=False))

    @cached_property
    def primitive_arrays(self) -> PrimitiveArrays:
        """Every object as arrays for the compiled distance loops (`PrimitiveArrays`),
        built once per scene."""
        objects = self.objects
        if not objects:
            empty = np.zeros((0, 3))
            return PrimitiveArrays(np.zeros((0, 3, 3)), empty, empty, np.zeros(0, np.int64))
        R = np.stack([o.rotation for o in objects])
        t = np.stack([o.translation for o in objects])
        return PrimitiveArrays(
            R,
            np.einsum("oi,oij->oj", t, R),
            np.stack([o.half_extents for o in objects]),
            np.array([SUPPORTED.index(o.kind) for o in objects], dtype=np.int64),
        )

    def box_distances(self, points: np.ndarray) -> np.ndarray:
        """Distances (..., O) from points (..., 3) to every object's bounding box at once."""
        R, t_local, half, _ = self.primitive_arrays
        shape = points.shape[:-1]
        P = points.reshape(-1, 3)
        local = (P @ R.transpose(1, 0, 2).reshape(3, -1)).reshape(len(P), len(R), 3) - t_local
        gap = np.maximum(np.abs(local) - half, 0.0)
        return np.sqrt(np.einsum("nok,nok->no", gap, gap)).reshape(shape + (len(R),))

    def sphere_distances(
        self,
        centers: np.ndarray,
        radii: np.ndarray,
        pairs: tuple | None = None,
        gradient_below: float = np.inf,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance of each sphere to its nearest object, the gradient with respect to
        the centre, and that object's index.

        centers (..., 3) and radii broadcastable to centers.shape[:-1]. `pairs` (sphere
        indices into the flattened centres, object indices) limits the measurement to
        those pairs (a caller's culling); spheres in no pair get +inf, zero gradient and
        object -1. Gradients are computed where the distance is below `gradient_below`
        (zero elsewhere). The primitives' signed distance functions are evaluated in closed
        form over all pairs in one pass of array operations: coal answers one pair per
        call, and a trajectory has thousands of sphere-object pairs per iteration.
        """
        shape = centers.shape[:-1]
        # Copies, always writable: one set of array flags for numba to compile (a
        # read-only radius array, such as a frozen robot's, compiled a second version).
        C = np.array(centers, dtype=float).reshape(-1, 3)
        r = np.broadcast_to(radii, shape).astype(float).reshape(-1)
        N, n_obj = len(C), len(self.objects)
        if pairs is None:
            pairs = np.repeat(np.arange(N), n_obj), np.tile(np.arange(n_obj), N)
        sphere, obj = (np.ascontiguousarray(x, dtype=np.int64) for x in pairs)
        d, grad, owner = np.full(N, np.inf), np.zeros((N, 3)), np.full(N, -1)
        sdf.pair_distances(
            C, r, sphere, obj, *self.primitive_arrays, float(gradient_below), d, grad, owner
        )
        return d.reshape(shape), grad.reshape(shape + (3,)), owner.reshape(shape)


def object_spec(oid: str, parts, frame: str) -> dict:
    """A MoveIt CollisionObject mapping of primitives posed in `frame` (`parse_object`
    reads it back)."""
    poses = []
    for o in parts:
        x, y, z, w = (float(c) for c in pin.Quaternion(o.rotation).coeffs())
        poses.append({"position": [float(v) for v in o.translation], "orientation": [x, y, z, w]})
    return {
        "id": oid,
        "header": {"frame_id": frame},
        "primitives": [{"type": o.kind, "dimensions": list(o.dimensions)} for o in parts],
        "primitive_poses": poses,
        "operation": "add",
    }


def parse_object(entry, what: str, default_id: str) -> list[SceneObject]:
    """The primitives of one MoveIt CollisionObject mapping (id, pose, primitives,
    primitive_poses), placed in the frame its poses are given in; one SceneObject per
    primitive, named `id` or `id/k`."""
    if not isinstance(entry, dict):
        raise PlanningInputError(f"{what} is not a mapping")
    oid = str(entry.get("id", default_id))
    if entry.get("meshes") or entry.get("planes"):
        raise PlanningInputError(
            f"collision object {oid!r} uses meshes or planes; only primitives are supported"
        )
    R0, p0 = _pose(entry.get("pose"), f"{oid}.pose")
    prims = entry.get("primitives") or []
    poses = entry.get("primitive_poses") or []
    if not isinstance(prims, list) or not isinstance(poses, list):
        raise PlanningInputError(f"{oid}: primitives and primitive_poses must be lists")
    if len(prims) != len(poses):
        raise PlanningInputError(f"{oid}: {len(prims)} primitives but {len(poses)} primitive_poses")
    objects = []
    for m, (prim, pose) in enumerate(zip(prims, poses, strict=True)):
        label = f"{oid}.primitives[{m}]"
        if not isinstance(prim, dict) or "type" not in prim:
            raise PlanningInputError(f"{label} lacks a type")
        kind = str(prim["type"]).lower()
        try:
            dims = tuple(float(x) for x in prim.get("dimensions", []))
        except (TypeError, ValueError) as exc:
            raise PlanningInputError(f"{label} has non-numeric dimensions") from exc
        geometry = _shape(kind, dims, label)
        R1, p1 = _pose(pose, f"{oid}.primitive_poses[{m}]")
        name = oid if len(prims) == 1 else f"{oid}/{m}"
        objects.append(SceneObject(name, kind, dims, R0 @ R1, R0 @ p1 + p0, geometry))
    return objects


# The fields of MoveIt's PlanningScene message: any other key is a typo (a "wrold" would
# otherwise leave the scene empty and every plan through its obstacles) or another format.
SCENE_FIELDS = frozenset({
    "name", "robot_state", "robot_model_name", "fixed_frame_transforms",
    "allowed_collision_matrix", "link_padding", "link_scale", "object_colors", "world",
    "is_diff",
})  # fmt: skip
WORLD_FIELDS = frozenset({"collision_objects", "octomap"})
# The frames the planner's world is posed in: MoveIt's world and the Panda's base link,
# which the robot model puts at the world's origin. Others come from fixed_frame_transforms.
WORLD_FRAMES = ("", "world", "panda_link0")


def parse_scene(spec, name: str = "") -> Scene:
    """Build a Scene from a parsed MoveIt planning-scene mapping: its world's collision
    objects of primitives, each posed in the world or in a frame that the scene's
    fixed_frame_transforms place. Unknown fields, an octomap holding data and an object
    in an unknown frame are refused with the reason."""
    if not isinstance(spec, dict):
        raise PlanningInputError(f"scene {name!r} is not a YAML mapping")
    known_fields(spec, SCENE_FIELDS, f"scene {name!r}")
    world = spec.get("world", {}) or {}
    if not isinstance(world, dict):
        raise PlanningInputError("scene 'world' must be a mapping")
    known_fields(world, WORLD_FIELDS, "scene 'world'")
    _unit_links(spec.get("link_padding"), "padding", 0.0)
    _unit_links(spec.get("link_scale"), "scale", 1.0)
    if _octomap_data(world.get("octomap")):
        raise PlanningInputError(
            "scene 'world.octomap' holds data; octomaps are not supported (give the obstacles "
            "as collision_objects of boxes, cylinders and spheres)"
        )
    entries = world.get("collision_objects", []) or []
    if not isinstance(entries, list):
        raise PlanningInputError("scene 'world.collision_objects' must be a list")
    frames = fixed_frames(spec.get("fixed_frame_transforms"))
    objects = []
    for n, entry in enumerate(entries):
        if isinstance(entry, dict) and str(entry.get("operation", "add")).lower() in (
            "remove",
            "1",
        ):
            continue
        parts = parse_object(entry, f"collision object #{n}", f"object{n}")
        frame = frame_id(entry, "")
        if frame not in frames:
            raise PlanningInputError(
                f"collision object {parts[0].name if parts else n!r} is posed in unknown frame "
                f"{frame!r} (known: {', '.join(repr(f) for f in frames if f)})"
            )
        objects.extend(moved(o, frames[frame]) for o in parts)
    return Scene(tuple(objects), name)


def _unit_links(entries, field: str, neutral: float) -> None:
    """Refuse a scene's link padding or scaling (moveit_msgs/LinkPadding, LinkScale) other
    than `neutral`: the certificate measures the robot's meshes as they are, so a margin
    asked for this way would silently not hold."""
    for entry in entries or []:
        value = entry.get(field, neutral) if isinstance(entry, dict) else entry
        try:
            same = float(value) == neutral
        except (TypeError, ValueError):
            same = False
        if not same:
            link = entry.get("link_name", "?") if isinstance(entry, dict) else "?"
            raise PlanningInputError(
                f"scene 'link_{field}' of {link!r} is {value!r}; link {field} is not "
                f"supported (only {neutral:g})"
            )


def _octomap_data(octomap) -> bool:
    """Whether a MoveIt octomap_msgs/OctomapWithPose mapping holds any data."""
    if not octomap:
        return False
    inner = octomap.get("octomap", octomap) if isinstance(octomap, dict) else octomap
    return bool(inner.get("data")) if isinstance(inner, dict) else True


def frame_id(entry: dict, default: str) -> str:
    """The frame a MoveIt message mapping is given in (header.frame_id, without a leading
    slash), `default` where it names none."""
    header = entry.get("header") or {}
    frame = header.get("frame_id") if isinstance(header, dict) else None
    return str(frame or default).lstrip("/")


def moved(part: SceneObject, M: pin.SE3) -> SceneObject:
    """The part placed by M: its pose in M's frame made a pose in the frame M is given in."""
    placed = M * pin.SE3(part.rotation, part.translation)
    return dataclasses.replace(
        part, rotation=np.array(placed.rotation), translation=np.array(placed.translation)
    )


def fixed_frames(entries) -> dict[str, pin.SE3]:
    """The world pose of every frame a scene's fixed_frame_transforms name
    (geometry_msgs/TransformStamped: child_frame_id, transform {translation, rotation x y
    z w}, in its header's frame, by default the world), beside WORLD_FRAMES; the world's
    own frames must stay where they are."""
    frames = {f: pin.SE3.Identity() for f in WORLD_FRAMES}
    if entries is None:
        return frames
    if not isinstance(entries, list):
        raise PlanningInputError("scene 'fixed_frame_transforms' must be a list")
    for n, entry in enumerate(entries):
        what = f"fixed_frame_transforms[{n}]"
        if not isinstance(entry, dict) or not isinstance(entry.get("child_frame_id"), str):
            raise PlanningInputError(f"{what} needs a child_frame_id")
        parent, child = frame_id(entry, "world"), entry["child_frame_id"].lstrip("/")
        if parent not in frames:
            raise PlanningInputError(f"{what} is given in unknown frame {parent!r}")
        transform = entry.get("transform") or {}
        if not isinstance(transform, dict):
            raise PlanningInputError(f"{what}.transform must be a mapping")
        R, p = _pose(
            {"position": transform.get("translation", [0, 0, 0]),
             "orientation": transform.get("rotation", [0, 0, 0, 1])},
            f"{what}.transform",
        )  # fmt: skip
        M = frames[parent] * pin.SE3(R, p)
        if child in WORLD_FRAMES:
            if not M.isIdentity(1e-9):
                raise PlanningInputError(
                    f"{what} moves {child!r}, the planner's world frame: not supported"
                )
            continue
        frames[child] = M
    return frames


def load_scene(path: str | Path) -> Scene:
    """Read a MoveIt planning-scene YAML file (world.collision_objects of primitives)."""
    return parse_scene(read_yaml(path, "scene"), Path(path).stem)
