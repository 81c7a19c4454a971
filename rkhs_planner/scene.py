"""Scenes from MoveIt planning-scene YAML, as coal shapes, with batched sphere signed distances."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import coal
import numpy as np

from .errors import PlanningInputError
from .yamlio import read_yaml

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

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """World points (..., 3) in the object's frame."""
        return (points - self.translation) @ self.rotation

    @property
    def transform(self) -> coal.Transform3s:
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
    n = np.linalg.norm(q)
    if n < 1e-9:
        raise PlanningInputError(f"{what}.orientation is a zero quaternion")
    x, y, z, w = q / n
    R = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    return R, p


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


@dataclass(frozen=True)
class Scene:
    """The static world: a tuple of primitives, queried in batches for sphere distances."""

    objects: tuple[SceneObject, ...]
    name: str = ""

    def __len__(self) -> int:
        return len(self.objects)

    @cached_property
    def _boxes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        R = np.stack([o.rotation for o in self.objects])
        t = np.stack([o.translation for o in self.objects])
        h = np.stack([o.half_extents for o in self.objects])
        return R, np.einsum("oi,oij->oj", t, R), h  # translations in each object's frame

    def box_distances(self, points: np.ndarray) -> np.ndarray:
        """Distances (..., O) from points (..., 3) to every object's bounding box at once."""
        R, t_local, half = self._boxes
        shape = points.shape[:-1]
        P = points.reshape(-1, 3)
        local = (P @ R.transpose(1, 0, 2).reshape(3, -1)).reshape(len(P), len(R), 3) - t_local
        gap = np.maximum(np.abs(local) - half, 0.0)
        return np.sqrt(np.einsum("nok,nok->no", gap, gap)).reshape(shape + (len(R),))

    def _normals_to_gradients(self, C: np.ndarray, grad: np.ndarray, owner: np.ndarray) -> None:
        """Turn coal's normals (sphere towards object) into unit gradients, in place.

        Where the normal degenerates (a centre on a cylinder's axis, say), the outward
        normal of the nearest face of the object's bounding box is used instead.
        """
        grad *= -1.0
        norm = np.linalg.norm(grad, axis=1)
        ok = norm > 1e-9
        grad[ok] /= norm[ok, None]
        for i in np.flatnonzero(~ok & (owner >= 0)):
            obj = self.objects[owner[i]]
            local = obj.to_local(C[i])
            axis = int(np.argmin(obj.half_extents - np.abs(local)))
            e = np.zeros(3)
            e[axis] = 1.0 if local[axis] >= 0 else -1.0
            grad[i] = obj.rotation @ e

    def sphere_distances(
        self, centers: np.ndarray, radii: np.ndarray, cutoff: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance of each sphere to the nearest object, its gradient, and that object.

        centers (..., 3) and radii broadcastable to centers.shape[:-1]. Distances are exact
        (coal) wherever they are below `cutoff`; elsewhere they are a lower bound that is at
        least `cutoff`, with zero gradient. Returns (d, grad, object index or -1).
        """
        shape = centers.shape[:-1]
        C = centers.reshape(-1, 3)
        r = np.broadcast_to(radii, shape).reshape(-1)
        grad = np.zeros((len(C), 3))
        owner = np.full(len(C), -1)
        if not self.objects:
            d = np.full(len(C), np.inf)
            return d.reshape(shape), grad.reshape(shape + (3,)), owner.reshape(shape)
        bounds = self.box_distances(C) - r[:, None]  # (N, O), lower bounds
        d = bounds.min(axis=1)
        far = d >= cutoff
        d[~far] = np.inf
        request = coal.DistanceRequest()
        request.enable_signed_distance = True
        result = coal.DistanceResult()
        probe = coal.Transform3s()
        spheres: dict[float, coal.Sphere] = {}
        radius_of = r.tolist()
        transforms = [obj.transform for obj in self.objects]
        # First each sphere's object nearest by the bound, then any other object whose bound
        # is below the distance found: most spheres need a single coal query.
        nearest = np.argmin(bounds, axis=1)
        for first in (True, False):
            for k, obj in enumerate(self.objects):
                if first:
                    todo = np.flatnonzero(~far & (nearest == k))
                else:
                    todo = np.flatnonzero((bounds[:, k] < np.minimum(d, cutoff)) & (nearest != k))
                geometry, tf = obj.geometry, transforms[k]
                for i, c in zip(todo.tolist(), C[todo], strict=True):
                    sphere = spheres.get(radius_of[i])
                    if sphere is None:
                        sphere = spheres[radius_of[i]] = coal.Sphere(radius_of[i])
                    probe.setTranslation(c)
                    result.clear()
                    dist = coal.distance(sphere, probe, geometry, tf, request, result)
                    if dist < d[i]:
                        d[i] = dist
                        grad[i] = result.normal
                        owner[i] = k
        self._normals_to_gradients(C, grad, owner)
        return d.reshape(shape), grad.reshape(shape + (3,)), owner.reshape(shape)


def parse_scene(spec, name: str = "") -> Scene:
    """Build a Scene from a parsed MoveIt planning-scene mapping."""
    if not isinstance(spec, dict):
        raise PlanningInputError(f"scene {name!r} is not a YAML mapping")
    world = spec.get("world", {}) or {}
    if not isinstance(world, dict):
        raise PlanningInputError("scene 'world' must be a mapping")
    entries = world.get("collision_objects", []) or []
    if not isinstance(entries, list):
        raise PlanningInputError("scene 'world.collision_objects' must be a list")
    objects = []
    for n, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise PlanningInputError(f"collision object #{n} is not a mapping")
        oid = str(entry.get("id", f"object{n}"))
        if entry.get("meshes") or entry.get("planes"):
            raise PlanningInputError(
                f"collision object {oid!r} uses meshes or planes; only primitives are supported"
            )
        if str(entry.get("operation", "add")).lower() in ("remove", "1"):
            continue
        R0, p0 = _pose(entry.get("pose"), f"{oid}.pose")
        prims = entry.get("primitives") or []
        poses = entry.get("primitive_poses") or []
        if not isinstance(prims, list) or not isinstance(poses, list):
            raise PlanningInputError(f"{oid}: primitives and primitive_poses must be lists")
        if len(prims) != len(poses):
            raise PlanningInputError(
                f"{oid}: {len(prims)} primitives but {len(poses)} primitive_poses"
            )
        for m, (prim, pose) in enumerate(zip(prims, poses, strict=True)):
            what = f"{oid}.primitives[{m}]"
            if not isinstance(prim, dict) or "type" not in prim:
                raise PlanningInputError(f"{what} lacks a type")
            kind = str(prim["type"]).lower()
            try:
                dims = tuple(float(x) for x in prim.get("dimensions", []))
            except (TypeError, ValueError) as exc:
                raise PlanningInputError(f"{what} has non-numeric dimensions") from exc
            geometry = _shape(kind, dims, what)
            R1, p1 = _pose(pose, f"{oid}.primitive_poses[{m}]")
            label = oid if len(prims) == 1 else f"{oid}/{m}"
            objects.append(SceneObject(label, kind, dims, R0 @ R1, R0 @ p1 + p0, geometry))
    return Scene(tuple(objects), name)


def load_scene(path: str | Path) -> Scene:
    """Read a MoveIt planning-scene YAML file (world.collision_objects of primitives)."""
    return parse_scene(read_yaml(path, "scene"), Path(path).stem)
