"""Held objects: MoveIt's attached collision objects, carried by a link of the robot.

An attached object becomes part of the robot: its primitives are collision geometries on
the link's joint (so the dense check, the certificate's motion bounds and the self-collision
pairs all see it), and spheres that cover them join the body spheres (so the workspace cost
and the sphere sampler see it). It may touch its `touch_links` (and the link that holds
it); every other link of the arm and every scene object are checked against it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .body_spheres import BodySpheres
from .errors import PlanningInputError
from .robot import Robot
from .scene import SceneObject, frame_id, moved, parse_object
from .settings import CELL_RANGE

HELD_COLOR = np.array([0.95, 0.55, 0.15, 1.0])  # RGBA of a held object in the playback


@dataclass(frozen=True)
class HeldObject:
    """An object held by `link`: its primitives with poses in the link frame."""

    name: str
    link: str
    parts: tuple[SceneObject, ...]
    touch_links: tuple[str, ...] = ()


def cover_spheres(part: SceneObject) -> tuple[np.ndarray, np.ndarray]:
    """Centres (K, 3), in the part's frame, and radii (K,) of spheres whose union holds the
    primitive: the circumscribed spheres of a grid of cells over its bounding box (for a
    cylinder, only the cells that reach into it); a sphere is its own cover."""
    if part.kind == "sphere":
        return np.zeros((1, 3)), np.array([part.dimensions[0]])
    half = part.half_extents
    cell = float(np.clip(2.0 * half.min(), *CELL_RANGE))
    counts = np.maximum(1, np.ceil(2.0 * half / cell - 1e-9)).astype(int)
    size = 2.0 * half / counts
    axes = [(np.arange(n) + 0.5) * s - h for n, s, h in zip(counts, size, half, strict=True)]
    centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    if part.kind == "cylinder":  # keep the cells whose nearest point to the axis is inside
        near = np.maximum(np.abs(centres[:, :2]) - 0.5 * size[:2], 0.0)
        centres = centres[np.linalg.norm(near, axis=1) <= half[0]]
    return centres, np.full(len(centres), 0.5 * float(np.linalg.norm(size)))


def attach(robot: Robot, held: Sequence[HeldObject]) -> Robot:
    """The robot carrying `held`: a new Robot (the given one is unchanged), with each part a
    collision and visual geometry on a frame of its own at the holding link, covered by
    spheres, and in self-collision pairs with every geometry of the arm except those of the
    holding link, its touch links and the links rigidly fixed to the same joint."""
    if not held:
        return robot
    model = pin.Model(robot.model)
    collision, visual = robot.collision_model.copy(), robot.visual_model.copy()
    n_arm = collision.ngeoms
    sph = robot.spheres
    joint, centre, radius, links = [sph.joint], [sph.center], [sph.radius], list(sph.link)
    pairs = list(robot.self_pairs)
    names = {g.name for g in collision.geometryObjects}
    for obj in held:
        if not model.existFrame(obj.link):
            raise PlanningInputError(f"held object {obj.name!r}: no link {obj.link!r}")
        unknown = [t for t in obj.touch_links if not model.existFrame(t)]
        if unknown:
            raise PlanningInputError(
                f"held object {obj.name!r}: unknown touch links {', '.join(unknown)}"
            )
        if not obj.parts:
            raise PlanningInputError(f"held object {obj.name!r} has no primitives")
        fid = model.getFrameId(obj.link)
        link = model.frames[fid]
        frame_name = f"held/{obj.name}"
        if model.existFrame(frame_name):
            raise PlanningInputError(f"object {obj.name!r} is held twice")
        own = model.addFrame(
            pin.Frame(frame_name, link.parentJoint, fid, link.placement, pin.FrameType.OP_FRAME)
        )
        allowed = set(obj.touch_links) | {obj.link}
        for part in obj.parts:
            name = f"{frame_name}/{part.name}"
            if name in names:
                raise PlanningInputError(f"held object part {part.name!r} appears twice")
            names.add(name)
            local = pin.SE3(part.rotation, part.translation)
            placement = link.placement * local
            for gm in (collision, visual):
                geometry = pin.GeometryObject(
                    name, link.parentJoint, own, placement, part.geometry.clone()
                )
                geometry.meshColor = HELD_COLOR
                index = gm.addGeometryObject(geometry)
            c, r = cover_spheres(part)
            joint.append(np.full(len(r), link.parentJoint, dtype=int))
            centre.append(c @ placement.rotation.T + placement.translation)
            radius.append(r)
            links.extend([frame_name] * len(r))
            for g in range(n_arm):
                other = collision.geometryObjects[g]
                if other.parentJoint == link.parentJoint:
                    continue  # rigid with the object: their distance never changes
                if model.frames[other.parentFrame].name not in allowed:
                    pairs.append((g, index))
    spheres = BodySpheres(
        np.concatenate(joint),
        np.concatenate(centre),
        np.concatenate(radius),
        tuple(links),
        sph.padding,
    )
    return dataclasses.replace(
        robot,
        model=model,
        collision_model=collision,
        visual_model=visual,
        spheres=spheres,
        self_pairs=tuple(pairs),
        name=f"{robot.name}+{'+'.join(o.name for o in held)}",
    )


def parse_attached(spec, robot: Robot, start: np.ndarray, what: str) -> tuple[HeldObject, ...]:
    """MoveIt's `attached_collision_objects` list (from a request's start_state or a
    scene's robot_state): link_name, touch_links and a CollisionObject whose poses are in
    the frame its header names: the link itself (or none), another robot frame or the
    world, both resolved at the start configuration `start`."""
    if spec is None:
        return ()
    if not isinstance(spec, list):
        raise PlanningInputError(f"{what} must be a list")
    out = []
    for n, entry in enumerate(spec):
        label = f"{what}[{n}]"
        if not isinstance(entry, dict) or not isinstance(entry.get("object"), dict):
            raise PlanningInputError(f"{label} needs a link_name and an object mapping")
        link = entry.get("link_name")
        if not isinstance(link, str) or not robot.model.existFrame(link):
            raise PlanningInputError(f"{label}: unknown link_name {link!r}")
        touch = entry.get("touch_links") or []
        if not isinstance(touch, list) or not all(isinstance(t, str) for t in touch):
            raise PlanningInputError(f"{label}: touch_links must be a list of link names")
        obj = entry["object"]
        parts = parse_object(obj, label, f"held{n}")
        frame = frame_id(obj, link)
        if frame != link:
            to_link = _frame_pose(robot, start, link).inverse() * _frame_pose(robot, start, frame)
            parts = [moved(p, to_link) for p in parts]
        name = str(obj.get("id", f"held{n}"))
        out.append(HeldObject(name, link, tuple(parts), tuple(touch)))
    return tuple(out)


WORLD_FRAMES = ("world", "map", "odom")  # frame ids read as the planning frame


def _frame_pose(robot: Robot, q: np.ndarray, frame: str) -> pin.SE3:
    if frame in WORLD_FRAMES:
        return pin.SE3.Identity()
    if not robot.model.existFrame(frame):
        raise PlanningInputError(f"held object pose is in unknown frame {frame!r}")
    return robot.frame_pose(q, frame)


def held_in_world(robot: Robot, q: np.ndarray, obj: HeldObject) -> list[SceneObject]:
    """The parts of a held object where configuration q holds them (to put it down)."""
    M = _frame_pose(robot, q, obj.link)
    return [moved(p, M) for p in obj.parts]


def held_from_scene(
    robot: Robot, q: np.ndarray, parts: Sequence[SceneObject], link: str, touch_links=()
) -> HeldObject:
    """A scene object picked up by `link` at configuration q: its parts in the link frame."""
    M = _frame_pose(robot, q, link).inverse()
    name = parts[0].name.split("/")[0] if parts else "held"
    return HeldObject(name, link, tuple(moved(p, M) for p in parts), tuple(touch_links))
