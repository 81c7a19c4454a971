"""A manipulation task (`tasks.TaskResult`) played back as one meshcat animation: the arm
through every step in real time, the object it moves (on the counter, in the hand, put
down), the end-effector trace coloured by step, ghosts of the first and last state."""

from __future__ import annotations

import dataclasses
import html
import itertools
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..attached import held_in_world
from ..scene import Scene, SceneObject
from .camera import aim_camera
from .colors import color_hex
from .geometry import homogeneous
from .html import legend_div, page_info, recorded, swatch, write_page
from .meshcat_imports import meshcat
from .paths import END_EFFECTOR_FRAME, frame_positions, joint_positions
from .scene import (
    FPS,
    GHOST_NODE,
    ROBOT_NODE,
    SCENE_NODE,
    TRACE_NODE,
    animate,
    draw_ghosts,
    draw_robot,
    draw_scene,
    draw_trace,
)

if TYPE_CHECKING:
    from ..tasks import TaskResult, TaskStep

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


def draw_task(
    vis: meshcat.Visualizer, task: TaskResult, fps: int = FPS, play: bool = True
) -> DrawnTask:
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

    viz = draw_robot(vis, robot, (ROBOT_NODE, SCENE_NODE, TRACE_NODE, OBJECT_NODE, GHOST_NODE))
    draw_scene(vis[SCENE_NODE], scene)
    if before is not None:
        local = dataclasses.replace(before, rotation=np.eye(3), translation=np.zeros(3))
        draw_scene(vis[OBJECT_NODE], Scene((local,)), color=OBJECT_COLOR, opacity=1.0)
        vis[OBJECT_NODE].set_transform(homogeneous(before.rotation, before.translation))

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
    states = [_at(timeline, min(f / fps, duration)) for f in range(n_frames)]

    def move_object(frame: meshcat.Visualizer, f: int) -> None:
        q, k = states[f]
        frame[OBJECT_NODE].set_transform(_object_pose(task.steps[k], q, k, task, before, after))

    configurations = (robot.full_configuration(q) for q, _ in states)
    animate(vis, viz, configurations, fps, play, 1, move_object if before is not None else None)
    framed = tuple(name for name in framed if name != moved)  # the moved one is not in it
    return DrawnTask(steps, float(duration), fps, target, eye, trace, framed)


def _object_pose(
    step: TaskStep, q, k: int, task: TaskResult, before: SceneObject, after: SceneObject
) -> np.ndarray:
    if step.held is not None:
        part = held_in_world(step.robot, q, step.held)[0]
    else:
        grasped = any(s.held is not None for s in task.steps[:k])
        part = after if grasped else before
    return homogeneous(part.rotation, part.translation)


def render_task_html(task: TaskResult, title: str = "rkhs-planner: pick and place") -> str:
    """The task's animation as one self-contained HTML page."""
    window, drawn = recorded(lambda vis: draw_task(vis, task))
    rows = [
        f"<b>{html.escape(title)}</b> &mdash; "
        + ("success" if task.success else f"failed: {html.escape(task.message)}")
        + f", planned in {task.planning_time * 1e3:.0f} ms, motion {task.motion_time:.2f} s"
    ]
    rows += [swatch(color, f"{name} (from {start:.2f} s)") for name, color, start in drawn.steps]
    listing = {"steps": [{"name": n, "color": color_hex(c), "start": s} for n, c, s in drawn.steps]}
    status = "success" if task.success else "failed"
    robot = task.steps[0].robot
    info = page_info("pick and place", status, bool(task.success), robot, drawn, listing)
    return window.html(title, legend_div(rows), info)


def export_task_html(task: TaskResult, path: str | Path, **options) -> Path:
    """Write the task's playback to one HTML file that opens offline."""
    return write_page(path, render_task_html(task, **options))
