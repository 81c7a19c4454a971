"""A manipulation task (`tasks.TaskResult`) played back as one meshcat animation: the arm
through every step in real time, the object it moves (on the counter, in the hand, put
down), the end-effector trace coloured by step, ghosts of the first and last state."""

from __future__ import annotations

import dataclasses
import html
import itertools
from pathlib import Path

import meshcat
import numpy as np
from meshcat.animation import Animation

from .attached import held_in_world
from .scene import Scene, SceneObject
from .tasks import TaskResult
from .visualize import (
    END_EFFECTOR_FRAME,
    FPS,
    ROBOT_NODE,
    SCENE_NODE,
    TRACE_NODE,
    MeshcatVisualizer,
    RecordingWindow,
    _homogeneous,
    aim_camera,
    color_hex,
    draw_ghosts,
    draw_scene,
    draw_trace,
    frame_positions,
    joint_positions,
)

OBJECT_NODE = "object"
OBJECT_COLOR = 0xF28C28
STEP_COLORS = (0x1F77B4, 0xFF7F0E, 0x2CA02C, 0xD62728, 0x9467BD, 0x8C564B, 0xE377C2)


@dataclasses.dataclass(frozen=True)
class DrawnTask:
    """What `draw_task` drew: per step its name, colour and start time (s), the whole
    duration (s), the frame rate and the camera."""

    steps: list[tuple[str, int, float]]
    duration: float
    fps: int
    target: np.ndarray
    eye: np.ndarray
    trace: np.ndarray  # (N, 3) end-effector positions over the whole task
    framed: tuple[str, ...] = ()  # the scene objects near the motion, kept in view


def _timeline(task: TaskResult) -> list[tuple[float, np.ndarray, np.ndarray, int]]:
    """(start time, times, positions, step index) of every timed step, back to back."""
    out, t0 = [], 0.0
    for k, step in enumerate(task.steps):
        if step.timing is None:
            continue
        timed = step.timing.timed
        out.append((t0, timed.times, timed.positions, k))
        t0 += float(timed.duration)
    return out


def _at(timeline, t: float) -> tuple[np.ndarray, int]:
    """The configuration at task time t and the index of its step."""
    for start, times, Q, k in timeline:
        if t <= start + times[-1] + 1e-12:
            local = np.clip(t - start, 0.0, times[-1])
            q = np.array([np.interp(local, times, Q[:, j]) for j in range(Q.shape[1])])
            return q, k
    _, times, Q, k = timeline[-1]
    return Q[-1], k


def draw_task(vis: meshcat.Visualizer, task: TaskResult, fps: int = FPS, play: bool = True):
    """Draw the task's robot, scene, moved object, traces and ghosts, and load its playback
    (real time: each step lasts its certified motion time)."""
    timeline = _timeline(task)
    if not timeline:
        raise ValueError("the task has no timed step to play")
    first = task.steps[0]
    robot = first.robot
    held = next((s.held for s in task.steps if s.held is not None), None)
    moved = held.name if held is not None else None
    scene = Scene(tuple(o for o in first.scene.objects if o.name != moved), first.scene.name)
    before = next((o for o in first.scene.objects if o.name == moved), None)
    after = next((o for o in task.steps[-1].scene.objects if o.name == moved), before)

    for node in (ROBOT_NODE, SCENE_NODE, TRACE_NODE, OBJECT_NODE, "ghosts"):
        vis[node].delete()
    viz = MeshcatVisualizer(robot.model, None, robot.visual_model)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=ROBOT_NODE)
    draw_scene(vis[SCENE_NODE], scene)
    if before is not None:
        local = dataclasses.replace(before, rotation=np.eye(3), translation=np.zeros(3))
        draw_scene(vis[OBJECT_NODE], Scene((local,)), color=OBJECT_COLOR, opacity=1.0)
        vis[OBJECT_NODE].set_transform(_homogeneous(before.rotation, before.translation))

    steps, points = [], []
    for (start, _, Q, k), color in zip(timeline, itertools.cycle(STEP_COLORS)):
        ee = frame_positions(robot, Q[:: max(1, len(Q) // 200)], END_EFFECTOR_FRAME)
        draw_trace(vis[TRACE_NODE][f"step{k}"], ee, color)
        steps.append((task.steps[k].name, color, start))
        points.append(ee)
    trace = np.vstack(points)
    all_q = np.vstack([Q for _, _, Q, _ in timeline])
    draw_ghosts(vis, robot, {"start": all_q[0], "goal": all_q[-1]})

    body = joint_positions(robot, all_q[:: max(1, len(all_q) // 40)]).reshape(-1, 3)
    target, eye, framed = aim_camera(vis, first.scene, body, [trace])

    duration = sum(times[-1] for _, times, _, _ in timeline)
    n_frames = max(2, int(np.ceil(duration * fps)) + 1)
    animation = Animation(default_framerate=fps)
    for f in range(n_frames):
        q, k = _at(timeline, min(f / fps, duration))
        step = task.steps[k]
        with animation.at_frame(vis, f) as frame:
            viz.viewer = frame
            viz.display(robot.full_configuration(q))
            if before is not None:
                frame[OBJECT_NODE].set_transform(_object_pose(step, q, k, task, before, after))
    viz.viewer = vis
    vis.set_animation(animation, play=play, repetitions=1)
    framed = tuple(name for name in framed if name != moved)  # the moved one is not in it
    return DrawnTask(steps, float(duration), fps, target, eye, trace, framed)


def _object_pose(step, q, k: int, task: TaskResult, before: SceneObject, after: SceneObject):
    if step.held is not None:
        part = held_in_world(step.robot, q, step.held)[0]
    else:
        grasped = any(s.held is not None for s in task.steps[:k])
        part = after if grasped else before
    return _homogeneous(part.rotation, part.translation)


def render_task_html(task: TaskResult, title: str = "rkhs-planner: pick and place") -> str:
    """The task's animation as one self-contained HTML page."""
    window = RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    drawn = draw_task(vis, task)
    rows = [
        f"<b>{html.escape(title)}</b> &mdash; "
        + ("success" if task.success else f"failed: {html.escape(task.message)}")
        + f", planned in {task.planning_time * 1e3:.0f} ms, motion {task.motion_time:.2f} s"
    ]
    for name, color, start in drawn.steps:
        rows.append(
            f'<span class="swatch" style="background:{color_hex(color)}"></span>'
            f"{html.escape(name)} (from {start:.2f} s)"
        )
    info = {
        "problem": "pick and place",
        "status": "success" if task.success else "failed",
        "success": bool(task.success),
        "duration": drawn.duration,
        "fps": drawn.fps,
        "robot_node": ROBOT_NODE,
        "visuals": [g.name for g in task.steps[0].robot.visual_model.geometryObjects],
        "steps": [{"name": n, "color": color_hex(c), "start": s} for n, c, s in drawn.steps],
        "camera": {"target": drawn.target.tolist(), "eye": drawn.eye.tolist()},
        "trace": drawn.trace.tolist(),
        "framed_objects": list(drawn.framed),
    }
    return window.html(title, '<div id="legend">' + "<br>".join(rows) + "</div>", info)


def export_task_html(task: TaskResult, path: str | Path, **options) -> Path:
    """Write the task's playback to one HTML file that opens offline."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render_task_html(task, **options), encoding="utf-8")
    return path
