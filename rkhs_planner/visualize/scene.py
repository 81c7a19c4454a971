"""Drawing into a meshcat visualizer: the scene's objects, tubes for traces, spheres for
markers, ghosts of the arm, the robot's playback, and `draw_plan`, which draws a whole plan."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..problem import Problem
from ..result import PlanResult
from ..robot import Robot
from ..scene import Scene
from .camera import ZOOM, aim_camera
from .colors import RKHS_COLOR, SCENE_COLOR, SCENE_OPACITY, Color, color_int, marker_color, shade
from .geometry import homogeneous, sphere_mesh, tube_mesh
from .legend import draw_legend, status_line
from .meshcat_imports import Animation, MeshcatVisualizer, meshcat, mg
from .paths import (
    Overlay,
    frame_positions,
    joint_path,
    joint_positions,
    seed_overlay,
    straight_line,
    support_times,
)

ROBOT_NODE = "panda"
SCENE_NODE = "scene"
TRACE_NODE = "traces"
LEGEND_NODE = "legend"
GHOST_NODE = "ghosts"
DURATION = 4.0  # seconds of playback for the whole trajectory
FPS = 30
TRACE_RADIUS = 0.011  # m: about 4 px at 1280x800 with the whole robot in view
MARKER_RADIUS = 0.018
GHOST_ALPHA = 0.25  # opacity of the start and goal ghosts of the arm
GHOST_COLORS = {"start": (0.35, 0.55, 0.95), "goal": (0.3, 0.75, 0.35)}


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
    y_to_z = homogeneous(np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]]))
    for k, obj in enumerate(scene.objects):
        material = mg.MeshLambertMaterial(color=shade(base, 0.82 + 0.06 * (k % 4)), opacity=opacity)
        node = vis[obj.name]
        T = homogeneous(obj.rotation, obj.translation)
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
    """A sphere at each point, as one mesh (nothing drawn for no points)."""
    if len(points) == 0:
        return
    V, F = sphere_mesh(points, radius)
    vis.set_object(mg.TriangularMeshGeometry(V, F), mg.MeshPhongMaterial(color=color_int(color)))


def draw_ghosts(vis: meshcat.Visualizer, robot: Robot, states: dict[str, np.ndarray]) -> None:
    """Translucent copies of the arm at the given configurations (start and goal), drawn
    from its collision meshes (the visual meshes carry their own opaque materials)."""
    for name, q in states.items():
        ghost = MeshcatVisualizer(robot.model, None, robot.collision_model)
        ghost.initViewer(viewer=vis)
        rgb = GHOST_COLORS.get(name, (0.6, 0.6, 0.6))
        ghost.loadViewerModel(f"{GHOST_NODE}/{name}", visual_color=[*rgb, GHOST_ALPHA])
        ghost.display(robot.full_configuration(np.asarray(q, dtype=float)))


def draw_robot(vis: meshcat.Visualizer, robot: Robot, clear: Sequence[str]) -> MeshcatVisualizer:
    """Delete the nodes `clear` (an earlier drawing's) and load the robot's visual meshes
    under ROBOT_NODE; returns pinocchio's visualizer that moves them."""
    for node in clear:
        vis[node].delete()
    viz = MeshcatVisualizer(robot.model, None, robot.visual_model)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=ROBOT_NODE)
    return viz


def animate(
    vis: meshcat.Visualizer,
    viz: MeshcatVisualizer,
    configurations: Iterable[np.ndarray],
    fps: int,
    play: bool = True,
    repetitions: int = 1,
    each: Callable[[meshcat.Visualizer, int], None] | None = None,
) -> None:
    """Load the playback of the robot through full configurations, one a frame at `fps`;
    `each(frame, k)` adds what else moves in frame k."""
    animation = Animation(default_framerate=fps)
    for k, q in enumerate(configurations):
        with animation.at_frame(vis, k) as frame:
            viz.viewer = frame
            viz.display(q)
            if each is not None:
                each(frame, k)
    viz.viewer = vis
    vis.set_animation(animation, play=play, repetitions=repetitions)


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

    @property
    def trace(self) -> np.ndarray:
        """The plan's end-effector positions (N, 3)."""
        return self.traces[0].points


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

    clear = (ROBOT_NODE, SCENE_NODE, TRACE_NODE, LEGEND_NODE, GHOST_NODE)
    viz = draw_robot(vis, robot, clear)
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
    marker = marker_color(traces[0].color)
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
        draw_legend(vis[LEGEND_NODE], entries, target, eye, status_line(problem, result))

    n_frames = max(2, int(round(duration * fps)) + 1)
    Qf = robot.full_configuration(motion(np.linspace(0.0, 1.0, n_frames)))
    viz.display(Qf[0])
    animate(vis, viz, Qf, fps, play, repetitions)
    return DrawnPlan(traces, s_times, s_points, (n_frames - 1) / fps, fps, target, eye, framed)
