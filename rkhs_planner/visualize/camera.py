"""Where the camera looks from: the objects near the motion, a three-quarter view of the
trace, the distance that frames it all, and aiming meshcat's camera through the tree."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..scene import Scene, SceneObject
from .geometry import homogeneous
from .meshcat_imports import meshcat

# From the target towards the eye when a plan has no horizontal extent to show: from the
# robot's right, a little behind and above it (it faces +x; walls stand beyond the work).
CAMERA_DIRECTION = np.array([-0.4, -1.0, 0.65])
THREE_QUARTER = np.radians(30.0)  # the view's turn off square to the trace's main direction
ELEVATION = np.radians(40.0)  # above the horizon: over the arm onto the work in front of it
CAMERA_FOV = 75.0  # meshcat's default perspective camera, degrees (vertical)
ZOOM = 1.05  # of the distance at which the bounding sphere just fits the view
NEAR_OBJECTS = 0.25  # m: scene objects this close to the arm's motion are framed too


def set_camera(
    vis: meshcat.Visualizer, target: np.ndarray, eye: np.ndarray, floor: float = 0.0
) -> None:
    """Look from `eye` at `target` with meshcat's default camera, through the scene tree;
    meshcat's grid lies at height `floor` (below the scene, not through it).

    meshcat 0.3.2's orbit controls always look at the origin of the page's world, so the
    drawing under vis (and meshcat's grid and axes with it) moves by -target instead; the
    camera sits in the y-up 'rotated' child of /Cameras/default, hence the axis swap.
    """
    target, eye = np.asarray(target, dtype=float), np.asarray(eye, dtype=float)
    shift = homogeneous(p=-target)
    vis.set_transform(shift)
    vis["/Axes"].set_transform(shift)
    vis["/Grid"].set_transform(homogeneous(p=np.array([0.0, 0.0, floor]) - target))
    d = eye - target
    vis["/Cameras/default/rotated/<object>"].set_property("position", [d[0], d[2], -d[1]])


def object_corners(obj: SceneObject) -> np.ndarray:
    """The 8 corners (8, 3) of a scene object's local bounding box, in the world."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    return (signs * obj.half_extents) @ obj.rotation.T + obj.translation


def scene_floor(scene: Scene) -> float:
    """A height just below every scene object and the robot's base (m)."""
    lows = [object_corners(o)[:, 2].min() for o in scene.objects]
    return min([0.0, *lows]) - 0.002


def near_objects(scene: Scene, body: np.ndarray, near: float = NEAR_OBJECTS) -> list:
    """The scene objects whose bounding box comes within `near` m of the points `body`."""
    found = []
    for obj in scene.objects:
        corners = object_corners(obj)
        closest = np.clip(body, corners.min(axis=0), corners.max(axis=0))
        if np.linalg.norm(closest - body, axis=1).min() <= near:
            found.append(obj)
    return found


def framing_points(
    body: np.ndarray, traces: Sequence[np.ndarray], objects, near: float = NEAR_OBJECTS
) -> np.ndarray:
    """What the camera frames: the arm's joints along the motion and its base, every
    trace, and the corners of `objects` (those `near_objects` found; large ones, a counter
    or a wall, clipped to the arm's reach grown by `near`)."""
    lo, hi = body.min(axis=0) - near, body.max(axis=0) + near
    corners = [np.clip(object_corners(o), lo, hi) for o in objects]
    return np.vstack([np.zeros((1, 3)), body, *traces, *corners])


def aim_camera(
    vis: meshcat.Visualizer,
    scene: Scene,
    body: np.ndarray,
    traces: Sequence[np.ndarray],
    direction: Sequence[float] | None = None,
    zoom: float = ZOOM,
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Point the camera at the arm's joints `body` (N, 3), the traces and the scene objects
    near the arm (`framing_points`), from `direction` (default: `view_direction` of the
    first trace), with the grid below the scene; returns target, eye and the names of the
    objects framed."""
    objects = near_objects(scene, body)
    focus = framing_points(body, traces, objects)
    if direction is None:
        direction = view_direction(traces[0], 0.5 * (focus.min(axis=0) + focus.max(axis=0)))
    target, eye = camera_view(focus, np.asarray(direction, dtype=float), zoom=zoom)
    set_camera(vis, target, eye, floor=scene_floor(scene))
    return target, eye, tuple(o.name for o in objects)


def view_direction(
    trace: np.ndarray, target: np.ndarray, default: np.ndarray = CAMERA_DIRECTION
) -> np.ndarray:
    """A three-quarter view of a trace: from the side of its main horizontal extent that
    faces the robot's base (walls and cabinets stand on the far side of the work), turned
    THREE_QUARTER off square to it and ELEVATION above the horizon; a trace seen end-on
    would show as a dot. The default where the trace has no horizontal extent."""
    xy = np.asarray(trace, dtype=float)[:, :2]
    if len(xy) < 2 or np.ptp(xy, axis=0).max() < 1e-3:
        return np.asarray(default, dtype=float)
    _, _, Vt = np.linalg.svd(xy - xy.mean(axis=0), full_matrices=False)
    n = np.array([-Vt[0, 1], Vt[0, 0]])
    if n @ -np.asarray(target, dtype=float)[:2] < 0:
        n = -n
    c, s = np.cos(THREE_QUARTER), np.sin(THREE_QUARTER)
    return np.array([c * n[0] - s * n[1], s * n[0] + c * n[1], np.tan(ELEVATION)])


def camera_view(
    points: np.ndarray,
    direction: np.ndarray = CAMERA_DIRECTION,
    fov: float = CAMERA_FOV,
    margin: float = 0.1,
    zoom: float = ZOOM,
) -> tuple[np.ndarray, np.ndarray]:
    """A target and an eye that keep `points` (N, 3) in view, looking back along `direction`.

    The eye is far enough that the bounding sphere of the points (grown by margin) fits
    the vertical field of view, times `zoom`.
    """
    lo, hi = points.min(axis=0) - margin, points.max(axis=0) + margin
    target = 0.5 * (lo + hi)
    radius = 0.5 * float(np.linalg.norm(hi - lo))
    distance = zoom * radius / np.sin(np.radians(fov) / 2)
    u = np.asarray(direction, dtype=float)
    return target, target + distance * u / np.linalg.norm(u)
