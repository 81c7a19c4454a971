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

Modules: `colors`, `paths` (sampled motions, frame positions, the seed, support times),
`geometry` (tube, sphere and plane meshes, transforms), `camera` (view direction, framing,
aiming), `legend` (the in-scene legend picture), `scene` (drawing the scene, traces,
markers, ghosts, the robot's playback and a whole plan), `html` (the recorded, offline
page), `server` (the live viewer), `task` (a pick-and-place task's playback), `command`
(the plan-and-watch command line of scripts/plan_and_visualize.py).
"""

from .camera import CAMERA_DIRECTION, aim_camera, camera_view, set_camera, view_direction
from .colors import CHOMP_COLOR, RKHS_COLOR, SEED_COLOR, Color, color_hex, color_int
from .geometry import sphere_mesh, tube_mesh
from .html import RecordingWindow, export_html, plan_info, render_html, static_html
from .legend import draw_legend, legend_image
from .paths import (
    END_EFFECTOR_FRAME,
    Overlay,
    frame_positions,
    joint_path,
    seed_overlay,
    straight_line,
    support_times,
)
from .scene import (
    DURATION,
    FPS,
    ROBOT_NODE,
    DrawnPlan,
    Trace,
    draw_ghosts,
    draw_markers,
    draw_plan,
    draw_scene,
    draw_trace,
)
from .server import LiveViewer, Terminated, serve, show, sigterm_raises, start_server, stop_server
from .task import DrawnTask, draw_task, export_task_html, render_task_html

__all__ = [
    "CAMERA_DIRECTION",
    "CHOMP_COLOR",
    "DURATION",
    "END_EFFECTOR_FRAME",
    "FPS",
    "RKHS_COLOR",
    "ROBOT_NODE",
    "SEED_COLOR",
    "Color",
    "DrawnPlan",
    "DrawnTask",
    "LiveViewer",
    "Overlay",
    "RecordingWindow",
    "Terminated",
    "Trace",
    "aim_camera",
    "camera_view",
    "color_hex",
    "color_int",
    "draw_ghosts",
    "draw_legend",
    "draw_markers",
    "draw_plan",
    "draw_scene",
    "draw_task",
    "draw_trace",
    "export_html",
    "export_task_html",
    "frame_positions",
    "joint_path",
    "legend_image",
    "plan_info",
    "render_html",
    "render_task_html",
    "seed_overlay",
    "serve",
    "set_camera",
    "show",
    "sigterm_raises",
    "sphere_mesh",
    "start_server",
    "static_html",
    "stop_server",
    "straight_line",
    "support_times",
    "tube_mesh",
    "view_direction",
]
