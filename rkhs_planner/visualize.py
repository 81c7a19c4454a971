"""Watch a plan in meshcat: the Panda, the scene, the motion and the end-effector traces.

The same drawing goes to a live meshcat server (`show`) or into one self-contained HTML
file (`export_html`). The export needs no server: the meshcat commands are recorded in
process and written after meshcat's bundled viewer script, so the file opens offline and
requests nothing.

- The robot is drawn from its visual meshes by pinocchio's MeshcatVisualizer, and the
  trajectory plays back as a meshcat animation (`viewer.animator` in the page).
- Traces are tubes (WebGL draws lines 1 px wide whatever their width), one per planner,
  each a (label, colour, trajectory) overlay; the kernel support points (the times where
  the optimizer placed kernel centres) are spheres on the plan's trace.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import json
import signal
import subprocess
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import umsgpack

from .problem import Problem
from .result import PlanResult
from .robot import Robot
from .scene import Scene

with warnings.catch_warnings():  # meshcat's server module imports a deprecated zmq module
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    from meshcat.animation import Animation
    from meshcat.servers.tree import SceneTree, find_node, walk
    from pinocchio.visualize import MeshcatVisualizer

RKHS_COLOR = 0xFF7F0E  # orange, as in the paper's figure
CHOMP_COLOR = 0x1F77B4  # blue
SEED_COLOR = 0x8C8C8C  # grey
SCENE_COLOR = 0xC8B89A
SCENE_OPACITY = 0.6
END_EFFECTOR_FRAME = "panda_hand_tcp"
ROBOT_NODE = "panda"
SCENE_NODE = "scene"
TRACE_NODE = "traces"
LEGEND_NODE = "legend"
GHOST_NODE = "ghosts"
LEGEND_FONT = 28  # px in the legend picture
DURATION = 4.0  # seconds of playback for the whole trajectory
FPS = 30
TRACE_SAMPLES = 200
TRACE_RADIUS = 0.011  # m: about 4 px at 1280x800 with the whole robot in view
MARKER_RADIUS = 0.018
# From the target towards the eye when a plan has no horizontal extent to show: from the
# robot's right, a little behind and above it (it faces +x; walls stand beyond the work).
CAMERA_DIRECTION = np.array([-0.4, -1.0, 0.65])
THREE_QUARTER = np.radians(30.0)  # the view's turn off square to the trace's main direction
ELEVATION = np.radians(40.0)  # above the horizon: over the arm onto the work in front of it
CAMERA_FOV = 75.0  # meshcat's default perspective camera, degrees (vertical)
ZOOM = 1.05  # of the distance at which the bounding sphere just fits the view
NEAR_OBJECTS = 0.25  # m: scene objects this close to the arm's motion are framed too
GHOST_ALPHA = 0.25  # opacity of the start and goal ghosts of the arm
GHOST_COLORS = {"start": (0.35, 0.55, 0.95), "goal": (0.3, 0.75, 0.35)}

Color = int | str | Sequence[float]
TraceSource = Callable[..., np.ndarray] | np.ndarray
Overlay = tuple[str, Color, TraceSource]


def color_int(color: Color) -> int:
    """0xRRGGBB from an int, a '#rrggbb' string or an (r, g, b) triple in [0, 1]."""
    if isinstance(color, (int, np.integer)):
        return int(color) & 0xFFFFFF
    if isinstance(color, str):
        return int(color.lstrip("#"), 16) & 0xFFFFFF
    r, g, b = (int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in list(color)[:3])
    return (r << 16) | (g << 8) | b


def color_hex(color: Color) -> str:
    return f"#{color_int(color):06x}"


def _shade(color: int, factor: float) -> int:
    """A darker (factor < 1) or lighter (factor > 1, towards white) version of a colour."""
    rgb = np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255], dtype=float)
    rgb = rgb * factor if factor <= 1 else rgb + (255 - rgb) * (factor - 1)
    r, g, b = np.clip(np.round(rgb), 0, 255).astype(int)
    return int((r << 16) | (g << 8) | b)


# --- paths ---------------------------------------------------------------------------------


def joint_path(source: TraceSource, n: int = TRACE_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Times on [0, 1] and arm configurations (T, D) of a trajectory callable or an array.

    A callable is sampled at n uniform times (`traj(t) -> (len(t), D)`); an array holds
    uniform samples of the whole motion from start to goal.
    """
    if callable(source):
        t = np.linspace(0.0, 1.0, n)
        Q = np.asarray(source(t), dtype=float)
    else:
        Q = np.asarray(source, dtype=float)
        if Q.ndim != 2 or len(Q) < 2:
            raise ValueError(f"a trace needs a (T, D) array with T >= 2, got shape {Q.shape}")
        t = np.linspace(0.0, 1.0, len(Q))
    if not np.all(np.isfinite(Q)):
        raise ValueError("trace configurations contain NaN or infinite values")
    return t, Q


def frame_positions(robot: Robot, Q: np.ndarray, frame: str = END_EFFECTOR_FRAME) -> np.ndarray:
    """World positions (T, 3) of a robot frame along arm configurations Q (T, 7)."""
    model = robot.model
    data = model.createData()
    fid = model.getFrameId(frame)
    if fid >= model.nframes:
        raise ValueError(f"the robot has no frame {frame!r}")
    out = np.empty((len(Q), 3))
    for k, q in enumerate(robot.full_configuration(np.atleast_2d(Q))):
        pin.framesForwardKinematics(model, data, q)
        out[k] = data.oMf[fid].translation
    return out


def joint_positions(robot: Robot, Q: np.ndarray) -> np.ndarray:
    """World positions (T, njoints, 3) of every joint origin along Q (T, 7)."""
    model = robot.model
    data = model.createData()
    out = np.empty((len(Q), model.njoints, 3))
    for k, q in enumerate(robot.full_configuration(np.atleast_2d(Q))):
        pin.forwardKinematics(model, data, q)
        out[k] = [m.translation for m in data.oMi]
    return out


def straight_line(problem: Problem) -> Callable[..., np.ndarray]:
    """The planner's seed: the straight line in joint space from start to goal."""
    start, goal = problem.start, problem.goal

    def seed(t, order: int = 0) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if order == 0:
            return start + np.multiply.outer(t, goal - start)
        if order == 1:
            return np.broadcast_to(goal - start, (t.size, start.size)).copy()
        return np.zeros((t.size, start.size))

    return seed


def seed_overlay(problem: Problem) -> Overlay:
    return ("straight-line seed", SEED_COLOR, straight_line(problem))


def support_times(result: PlanResult) -> np.ndarray:
    """Distinct times at which the optimizer placed kernel centres (sorted)."""
    if result.support_points:
        times = np.array([t for t, _ in result.support_points], dtype=float)
    else:
        times = np.asarray(result.trajectory.times, dtype=float)
    return np.unique(np.round(times, 9))


# --- geometry ------------------------------------------------------------------------------


def tube_mesh(points: np.ndarray, radius: float, sides: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a closed tube of the given radius along a polyline."""
    P = np.asarray(points, dtype=float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(P, axis=0), axis=1) > 1e-9])
    P = P[keep]
    if len(P) < 2:
        return sphere_mesh(P[:1], radius)
    tangent = np.gradient(P, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    # Parallel-transport a normal along the curve so the tube does not twist.
    ref = np.array([0.0, 0.0, 1.0]) if abs(tangent[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    normal = np.empty_like(P)
    n = np.cross(tangent[0], ref)
    for k, tk in enumerate(tangent):
        n = n - tk * (n @ tk)
        norm = np.linalg.norm(n)
        n = n / norm if norm > 1e-9 else np.cross(tk, ref) / np.linalg.norm(np.cross(tk, ref))
        normal[k] = n
    binormal = np.cross(tangent, normal)
    angle = 2 * np.pi * np.arange(sides) / sides
    ring = (
        np.cos(angle)[None, :, None] * normal[:, None]
        + np.sin(angle)[None, :, None] * binormal[:, None]
    )
    V = (P[:, None] + radius * ring).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(len(P) - 1), np.arange(sides), indexing="ij")
    a = i * sides + j
    b = i * sides + (j + 1) % sides
    c, d = a + sides, b + sides
    F = np.concatenate([np.stack([a, c, b], -1), np.stack([b, c, d], -1)]).reshape(-1, 3)
    # Caps: a centre vertex at each end.
    first, last = len(V), len(V) + 1
    V = np.vstack([V, P[0], P[-1]])
    j = np.arange(sides)
    cap0 = np.stack([np.full(sides, first), (j + 1) % sides, j], -1)
    end = (len(P) - 1) * sides
    cap1 = np.stack([np.full(sides, last), end + j, end + (j + 1) % sides], -1)
    return V, np.vstack([F, cap0, cap1])


def sphere_mesh(
    centers: np.ndarray, radius: float, rings: int = 8, segments: int = 12
) -> tuple[np.ndarray, np.ndarray]:
    """One triangle mesh holding a UV sphere at each centre (so a single meshcat object)."""
    theta = np.linspace(0.0, np.pi, rings + 1)[1:-1]
    phi = 2 * np.pi * np.arange(segments) / segments
    body = np.stack(
        [
            np.outer(np.sin(theta), np.cos(phi)).ravel(),
            np.outer(np.sin(theta), np.sin(phi)).ravel(),
            np.repeat(np.cos(theta), segments),
        ],
        -1,
    )
    unit = np.vstack([[0.0, 0.0, 1.0], body, [0.0, 0.0, -1.0]])
    top, bottom = 0, len(unit) - 1
    faces = []
    j = np.arange(segments)
    jn = (j + 1) % segments
    faces.append(np.stack([np.full(segments, top), 1 + j, 1 + jn], -1))
    for r in range(rings - 2):
        a, b = 1 + r * segments + j, 1 + r * segments + jn
        c, d = a + segments, b + segments
        faces += [np.stack([a, c, b], -1), np.stack([b, c, d], -1)]
    last = 1 + (rings - 2) * segments
    faces.append(np.stack([np.full(segments, bottom), last + jn, last + j], -1))
    unit_faces = np.vstack(faces)
    C = np.atleast_2d(np.asarray(centers, dtype=float))
    V = (C[:, None] + radius * unit[None]).reshape(-1, 3)
    F = (unit_faces[None] + len(unit) * np.arange(len(C))[:, None, None]).reshape(-1, 3)
    return V, F


class _PlaneGeometry(mg.Geometry):
    """three.js PlaneGeometry (in the local xy plane, facing +z): meshcat 0.3.2 lacks one."""

    def __init__(self, width: float, height: float):
        super().__init__()
        self.width, self.height = width, height

    def lower(self, object_data):
        return {
            "uuid": self.uuid,
            "type": "PlaneGeometry",
            "width": self.width,
            "height": self.height,
            "widthSegments": 1,
            "heightSegments": 1,
        }


def _homogeneous(R: np.ndarray | None = None, p: np.ndarray | None = None) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def _facing(direction: np.ndarray) -> np.ndarray:
    """Rotation whose local +z points along `direction` and local +y is as close to world up."""
    z = np.asarray(direction, dtype=float)
    z = z / np.linalg.norm(z)
    up = np.array([0.0, 0.0, 1.0])
    x = np.cross(up, z)
    x = x / np.linalg.norm(x) if np.linalg.norm(x) > 1e-9 else np.array([1.0, 0.0, 0.0])
    return np.column_stack([x, np.cross(z, x), z])


# --- drawing -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Trace:
    """One planner's end-effector trace as drawn: label, colour, times and positions."""

    label: str
    color: int
    times: np.ndarray
    points: np.ndarray
    node: str


def _node_name(label: str, taken: set[str]) -> str:
    base = "".join(c if c.isalnum() or c in "-_" else "_" for c in label).strip("_") or "trace"
    name, k = base, 2
    while name in taken:
        name, k = f"{base}_{k}", k + 1
    taken.add(name)
    return name


def draw_scene(
    vis: meshcat.Visualizer,
    scene: Scene,
    color: Color = SCENE_COLOR,
    opacity: float = SCENE_OPACITY,
) -> None:
    """The scene's boxes, cylinders and spheres under vis, one node per object."""
    base = color_int(color)
    # meshcat cylinders stand along their local y axis; the scene's along z.
    y_to_z = _homogeneous(np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]))
    for k, obj in enumerate(scene.objects):
        shade = _shade(base, 0.82 + 0.06 * (k % 4))
        material = mg.MeshLambertMaterial(color=shade, opacity=opacity)
        node = vis[obj.name]
        T = _homogeneous(obj.rotation, obj.translation)
        if obj.kind == "box":
            node.set_object(mg.Box(list(obj.dimensions)), material)
        elif obj.kind == "cylinder":
            height, radius = obj.dimensions
            node.set_object(mg.Cylinder(height, radius), material)
            T = T @ y_to_z
        elif obj.kind == "sphere":
            node.set_object(mg.Sphere(obj.dimensions[0]), material)
        else:
            raise ValueError(f"cannot draw a {obj.kind!r}")
        node.set_transform(T)


def draw_trace(
    vis: meshcat.Visualizer, points: np.ndarray, color: Color, radius: float = TRACE_RADIUS
) -> None:
    """A tube along points, drawn over whatever lies in front of it (no depth test), so
    that the whole path reads even where the arm or an object hides it."""
    V, F = tube_mesh(points, radius)
    material = mg.MeshLambertMaterial(
        color=color_int(color), transparent=True, opacity=0.95, depthTest=False
    )
    vis.set_object(mg.TriangularMeshGeometry(V, F), material)


def draw_markers(
    vis: meshcat.Visualizer, points: np.ndarray, color: Color, radius: float = MARKER_RADIUS
) -> None:
    if len(points) == 0:
        return
    V, F = sphere_mesh(points, radius)
    vis.set_object(mg.TriangularMeshGeometry(V, F), mg.MeshPhongMaterial(color=color_int(color)))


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
    shift = _homogeneous(p=-target)
    vis.set_transform(shift)
    vis["/Axes"].set_transform(shift)
    vis["/Grid"].set_transform(_homogeneous(p=np.array([0.0, 0.0, floor]) - target))
    d = eye - target
    vis["/Cameras/default/rotated/<object>"].set_property("position", [d[0], d[2], -d[1]])


def object_corners(obj) -> np.ndarray:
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
):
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


def draw_ghosts(vis: meshcat.Visualizer, robot: Robot, states: dict[str, np.ndarray]) -> None:
    """Translucent copies of the arm at the given configurations (start and goal), drawn
    from its collision meshes (the visual meshes carry their own opaque materials)."""
    for name, q in states.items():
        ghost = MeshcatVisualizer(robot.model, None, robot.collision_model)
        ghost.initViewer(viewer=vis)
        rgb = GHOST_COLORS.get(name, (0.6, 0.6, 0.6))
        ghost.loadViewerModel(f"{GHOST_NODE}/{name}", visual_color=[*rgb, GHOST_ALPHA])
        ghost.display(robot.full_configuration(np.asarray(q, dtype=float)))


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


def legend_image(entries: Sequence[tuple[str, int, str]], title: str = "") -> bytes:
    """A PNG legend: per entry (label, colour, 'line' or 'dot') a swatch and the label."""
    from PIL import Image, ImageDraw, ImageFont

    font = ImageFont.load_default(size=LEGEND_FONT)
    bold = font
    row, pad, swatch = int(LEGEND_FONT * 1.5), LEGEND_FONT // 2, 2 * LEGEND_FONT
    lines = ([title] if title else []) + [label for label, _, _ in entries]
    text_w = max(int(font.getlength(line)) for line in lines) if lines else 0
    width = pad * 3 + swatch + text_w
    height = pad * 2 + row * len(lines)
    image = Image.new("RGBA", (width, height), (0, 0, 0, 0))
    draw = ImageDraw.Draw(image)
    draw.rounded_rectangle([0, 0, width - 1, height - 1], radius=pad, fill=(255, 255, 255, 215))
    y = pad
    if title:
        draw.text((pad, y + row // 2), title, font=bold, fill=(20, 20, 20, 255), anchor="lm")
        y += row
    for label, color, kind in entries:
        rgb = ((color >> 16) & 255, (color >> 8) & 255, color & 255, 255)
        cy = y + row // 2
        if kind == "dot":
            r = LEGEND_FONT // 3
            cx = pad + swatch // 2
            draw.ellipse([cx - r, cy - r, cx + r, cy + r], fill=rgb)
        else:
            h = max(2, LEGEND_FONT // 4)
            draw.rounded_rectangle([pad, cy - h, pad + swatch, cy + h], radius=h, fill=rgb)
        draw.text((2 * pad + swatch, cy), label, font=font, fill=(20, 20, 20, 255), anchor="lm")
        y += row
    out = io.BytesIO()
    image.save(out, format="PNG")
    return out.getvalue()


def draw_legend(
    vis: meshcat.Visualizer,
    entries: Sequence[tuple[str, int, str]],
    target: np.ndarray,
    eye: np.ndarray,
    title: str = "",
    fov: float = CAMERA_FOV,
    aspect: float = 1.5,
) -> None:
    """The legend as a picture in the scene, at the top left of the initial view, in the
    plane through the target that faces the camera (meshcat has no screen overlay)."""
    png = legend_image(entries, title)
    from PIL import Image

    w_px, h_px = Image.open(io.BytesIO(png)).size
    R = _facing(eye - target)
    right, up = R[:, 0], R[:, 1]
    half_h = np.linalg.norm(eye - target) * np.tan(np.radians(fov) / 2)
    height = 0.07 * half_h * (h_px / (LEGEND_FONT * 1.5))  # a row is 7 % of the half height
    width = height * w_px / h_px
    corner = target - 0.95 * aspect * half_h * right + 0.95 * half_h * up
    centre = corner + 0.5 * width * right - 0.5 * height * up
    material = mg.MeshBasicMaterial(map=mg.ImageTexture(mg.PngImage(png)), transparent=True, side=2)
    vis.set_object(_PlaneGeometry(width, height), material)
    vis.set_transform(_homogeneous(R, centre))


@dataclass
class DrawnPlan:
    """What `draw_plan` put in the viewer: the traces, support markers and playback."""

    traces: list[Trace]
    support_times: np.ndarray
    support_points: np.ndarray
    duration: float
    fps: int
    target: np.ndarray
    eye: np.ndarray
    framed: tuple[str, ...] = ()  # the scene objects near the motion, kept in view


def draw_plan(
    vis: meshcat.Visualizer,
    problem: Problem,
    result: PlanResult | None,
    overlays: Iterable[Overlay] | None = None,
    *,
    label: str = "RKHS",
    color: Color = RKHS_COLOR,
    duration: float = DURATION,
    fps: int = FPS,
    play: bool = True,
    repetitions: int = 1,
    labels: bool = True,
    camera_direction: Sequence[float] | None = None,
    zoom: float = ZOOM,
    scene_opacity: float = SCENE_OPACITY,
) -> DrawnPlan:
    """Draw robot, scene, traces and support points into vis and load the playback.

    `overlays` are extra (label, colour, trajectory callable or (T, 7) array) traces drawn
    beside the plan's (None: the straight-line seed in grey; [] for none). The robot moves
    along `result.trajectory` (or the straight line when result is None) over `duration`
    seconds; in the page, `viewer.animator.seek(seconds)` shows any instant.
    """
    robot = problem.robot
    motion = result.trajectory if result is not None else straight_line(problem)
    overlays = [seed_overlay(problem)] if overlays is None else list(overlays)

    for node in (ROBOT_NODE, SCENE_NODE, TRACE_NODE, LEGEND_NODE, GHOST_NODE):  # earlier
        vis[node].delete()
    viz = MeshcatVisualizer(robot.model, None, robot.visual_model)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=ROBOT_NODE)
    draw_scene(vis[SCENE_NODE], problem.scene, opacity=scene_opacity)

    taken: set[str] = set()
    traces = []
    for name, col, source in [(label, color, motion), *overlays]:
        t, Q = joint_path(source)
        if Q.shape[1] != robot.dof:
            raise ValueError(f"trace {name!r} has {Q.shape[1]} joints, the robot {robot.dof}")
        traces.append(
            Trace(name, color_int(col), t, frame_positions(robot, Q), _node_name(name, taken))
        )
    for tr in traces:
        draw_trace(vis[TRACE_NODE][tr.node]["tube"], tr.points, tr.color)
    s_times = support_times(result) if result is not None else np.empty(0)
    s_points = frame_positions(robot, motion(s_times)) if s_times.size else np.empty((0, 3))
    marker = _shade(traces[0].color, 0.55)
    draw_markers(vis[TRACE_NODE][traces[0].node]["support_points"], s_points, marker)

    ends = motion(np.array([0.0, 1.0]))
    draw_ghosts(vis, robot, {"start": ends[0], "goal": ends[-1]})
    body = joint_positions(robot, motion(np.linspace(0.0, 1.0, 21))).reshape(-1, 3)
    target, eye, framed = aim_camera(
        vis, problem.scene, body, [tr.points for tr in traces], camera_direction, zoom
    )
    if labels:
        entries = [(tr.label, tr.color, "line") for tr in traces]
        if s_times.size:
            entries.append(("kernel support points", marker, "dot"))
        draw_legend(vis[LEGEND_NODE], entries, target, eye, _status_line(problem, result))

    n_frames = max(2, int(round(duration * fps)) + 1)
    t = np.linspace(0.0, 1.0, n_frames)
    Qf = robot.full_configuration(motion(t))
    viz.display(Qf[0])
    animation = Animation(default_framerate=fps)
    for k, q in enumerate(Qf):
        with animation.at_frame(vis, k) as frame:
            viz.viewer = frame
            viz.display(q)
    viz.viewer = vis
    vis.set_animation(animation, play=play, repetitions=repetitions)
    return DrawnPlan(traces, s_times, s_points, (n_frames - 1) / fps, fps, target, eye, framed)


# --- HTML export: meshcat commands recorded in process ---------------------------------------


class RecordingWindow:
    """Stands in for meshcat's ViewerWindow: keeps the scene tree as meshcat's server does.

    `Visualizer(window=RecordingWindow())` accepts the usual calls; `html()` writes what a
    browser connected to a server would have been sent, after meshcat's bundled viewer.
    """

    web_url = None

    def __init__(self):
        self.tree = SceneTree()

    def send(self, command) -> None:
        data = command.lower()
        kind = data["type"]
        path = [p for p in data["path"].split("/") if p]
        packed = umsgpack.packb(data)
        if kind == "set_object":
            node = find_node(self.tree, path)
            node.object = packed
            node.properties = []
        elif kind == "set_transform":
            find_node(self.tree, path).transform = packed
        elif kind == "set_property":
            find_node(self.tree, path).properties.append(packed)
        elif kind == "set_animation":
            find_node(self.tree, path).animation = packed
        elif kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
        else:
            raise ValueError(f"cannot record a meshcat {kind!r} command")

    def commands(self) -> list[bytes]:
        """The recorded commands, in the order meshcat's server replays a scene."""
        out, animations = [], []
        for node in walk(self.tree):
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
            if node.animation is not None:
                animations.append(node.animation)
        return out + animations  # last, so that every animated node exists

    def html(self, title: str = "MeshCat", legend: str = "", info: dict | None = None) -> str:
        return static_html(self.commands(), title=title, legend=legend, info=info)


def viewer_script() -> str:
    """meshcat's bundled, minified viewer (three.js included)."""
    root = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
    return root.read_text(encoding="utf-8")


_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#legend {{ position: absolute; left: 10px; top: 10px; padding: 8px 10px;
  background: rgba(255, 255, 255, 0.85); border-radius: 4px;
  font: 13px/1.45 sans-serif; color: #222; pointer-events: none; }}
#legend .swatch {{ display: inline-block; width: 22px; height: 6px; margin-right: 6px;
  vertical-align: middle; border-radius: 3px; }}
#legend .dot {{ display: inline-block; width: 10px; height: 10px; margin: 0 12px 0 6px;
  vertical-align: middle; border-radius: 5px; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
{legend}
<script>
{viewer}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var rkhsPlan = {info};
(function () {{
  var commands = [
{commands}
  ];
  for (var i = 0; i < commands.length; i++) {{
    var raw = atob(commands[i]);
    var bytes = new Uint8Array(raw.length);
    for (var k = 0; k < raw.length; k++) bytes[k] = raw.charCodeAt(k);
    viewer.handle_command_bytearray(bytes);
  }}
  rkhsPlan.commands = commands.length;
  rkhsPlan.loaded = true;
}})();
</script>
</body>
</html>
"""


def static_html(
    commands: Sequence[bytes], title: str = "MeshCat", legend: str = "", info: dict | None = None
) -> str:
    """One HTML page: meshcat's viewer script and the scene commands, all inline.

    The commands are decoded and run in order as the page loads (meshcat's own static
    export fetches data: URLs instead, which finish in no fixed order); `rkhsPlan.loaded`
    turns true once every command has run.
    """
    encoded = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in commands)
    return _PAGE.format(
        title=html.escape(title),
        legend=legend,
        viewer=viewer_script().replace("</script", "<\\/script"),
        info=json.dumps(info or {}),
        commands=encoded,
    )


def _status_line(problem: Problem, result: PlanResult | None) -> str:
    if result is None:
        return problem.name or "plan"
    status = "success" if result.success else f"failed: {result.status}"
    return (
        f"{problem.name or 'plan'}: {status}, {result.nit} iterations, "
        f"{result.planning_time * 1e3:.0f} ms"
    )


def legend_html(drawn: DrawnPlan, problem: Problem, result: PlanResult | None) -> str:
    rows = []
    if result is not None:
        status = "success" if result.success else f"failed: {result.status}"
        rows.append(
            f"<b>{html.escape(problem.name or 'plan')}</b> &mdash; {html.escape(status)}, "
            f"{result.nit} iterations, {result.planning_time * 1e3:.0f} ms"
        )
    for tr in drawn.traces:
        rows.append(
            f'<span class="swatch" style="background:{color_hex(tr.color)}"></span>'
            f"{html.escape(tr.label)}"
        )
    if drawn.support_times.size:
        marker = color_hex(_shade(drawn.traces[0].color, 0.55))
        rows.append(
            f'<span class="dot" style="background:{marker}"></span>'
            f"kernel support points ({drawn.support_times.size} times)"
        )
    return '<div id="legend">' + "<br>".join(rows) + "</div>"


def plan_info(drawn: DrawnPlan, problem: Problem, result: PlanResult | None) -> dict:
    """What the page knows about the plan (`rkhsPlan` in the page; tests read it)."""
    return {
        "problem": problem.name,
        "status": None if result is None else result.status,
        "success": None if result is None else bool(result.success),
        "duration": drawn.duration,
        "fps": drawn.fps,
        "robot_node": ROBOT_NODE,
        "visuals": [g.name for g in problem.robot.visual_model.geometryObjects],
        "traces": [{"label": t.label, "color": color_hex(t.color)} for t in drawn.traces],
        "support_times": drawn.support_times.tolist(),
        "camera": {"target": drawn.target.tolist(), "eye": drawn.eye.tolist()},
        "trace": drawn.traces[0].points.tolist(),
        "framed_objects": list(drawn.framed),
    }


def render_html(
    problem: Problem,
    result: PlanResult | None,
    overlays: Iterable[Overlay] | None = None,
    **options,
) -> str:
    """The whole animated view as one self-contained HTML page (see `draw_plan`)."""
    options.setdefault("labels", False)  # the page has its own legend
    window = RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    drawn = draw_plan(vis, problem, result, overlays, **options)
    title = f"rkhs-planner: {problem.name}" if problem.name else "rkhs-planner"
    return window.html(
        title, legend_html(drawn, problem, result), plan_info(drawn, problem, result)
    )


def export_html(
    problem: Problem,
    result: PlanResult | None,
    path: str | Path,
    overlays: Iterable[Overlay] | None = None,
    **options,
) -> Path:
    """Write the animated view to one HTML file that opens offline; no server is started."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render_html(problem, result, overlays, **options), encoding="utf-8")
    return path


# --- live viewer -----------------------------------------------------------------------------


def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    """Linux: have the kernel send SIGTERM to this process when its parent exits."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def start_server(timeout: float = 30.0) -> tuple[subprocess.Popen, str, str]:
    """Start meshcat's server; returns (process, zmq_url, web_url).

    Unlike meshcat's own start-up, the server is tied to this process on Linux, so it
    stops even when this process is killed outright (it still runs in its own session,
    untouched by a Ctrl-C meant for this one).
    """
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "meshcat.servers.zmqserver"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
        preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
    )
    urls: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    try:
        while len(urls) < 2:
            line = proc.stdout.readline().decode("utf-8", "replace").strip()
            if not line and proc.poll() is not None:
                raise RuntimeError(f"the meshcat server exited with code {proc.returncode}")
            if time.monotonic() > deadline:
                raise RuntimeError("the meshcat server did not start")
            key, _, value = line.partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
    except BaseException:
        stop_server(proc)
        raise
    return proc, urls["zmq_url"], urls["web_url"]


def stop_server(proc: subprocess.Popen | None, timeout: float = 5.0) -> None:
    if proc is None:
        return
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if proc.stdout is not None:
        proc.stdout.close()


class LiveViewer:
    """A meshcat server subprocess and a client to it; `close()` stops the server.

    Use it as a context manager or close it in a finally block: the server outlives an
    interpreter that exits without closing it (on Linux it still goes when the process
    that started it exits).
    """

    def __init__(self):
        self.process, zmq_url, self.url = start_server()
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                self.vis = meshcat.Visualizer(zmq_url=zmq_url)
        except BaseException:
            stop_server(self.process)
            raise

    @property
    def running(self) -> bool:
        return self.process.poll() is None

    def close(self) -> None:
        socket = getattr(getattr(self, "vis", None), "window", None)
        socket = getattr(socket, "zmq_socket", None)
        if socket is not None:
            socket.close(linger=0)
        stop_server(self.process)

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Terminated(SystemExit):
    """SIGTERM, raised as an exception so that finally blocks (stopping the server) run."""


@contextlib.contextmanager
def sigterm_raises():
    """Within the block, SIGTERM raises Terminated (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated(128 + signum)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def show(
    problem: Problem,
    result: PlanResult | None,
    overlays: Iterable[Overlay] | None = None,
    *,
    block: bool = True,
    seconds: float | None = None,
    **options,
) -> LiveViewer:
    """Start meshcat, print its URL and draw the plan there (see `draw_plan`).

    With block (the default) it serves until Ctrl-C, SIGTERM or `seconds` have passed and
    then stops the server; without, it returns the running LiveViewer for the caller to
    close.
    """
    return serve(lambda vis: draw_plan(vis, problem, result, overlays, **options), block, seconds)


def serve(draw: Callable, block: bool = True, seconds: float | None = None) -> LiveViewer:
    """Start meshcat, print its URL, `draw(vis)` there, and serve as `show` does."""
    with sigterm_raises():
        viewer = LiveViewer()
        try:
            print(f"meshcat: {viewer.url}", flush=True)
            draw(viewer.vis)
            if not block:
                return viewer
            print("serving; Ctrl-C stops", flush=True)
            deadline = None if seconds is None else time.monotonic() + seconds
            try:
                while viewer.running and (deadline is None or time.monotonic() < deadline):
                    time.sleep(0.1)
            except (KeyboardInterrupt, Terminated):
                pass
        except BaseException:
            viewer.close()
            raise
        viewer.close()
    return viewer
