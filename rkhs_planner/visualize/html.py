"""The HTML export: meshcat commands recorded in process (no server), written after
meshcat's bundled viewer script into one page that opens offline and requests nothing,
with an HTML legend and what the page knows about the plan (`rkhsPlan`)."""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import umsgpack

from ..problem import Problem
from ..result import PlanResult
from ..robot import Robot
from .colors import color_hex, marker_color
from .legend import plan_status
from .meshcat_imports import SceneTree, find_node, meshcat, walk
from .paths import Overlay
from .scene import ROBOT_NODE, DrawnPlan, draw_plan


class RecordingWindow:
    """Stands in for meshcat's ViewerWindow: keeps the scene tree as meshcat's server does.

    `Visualizer(window=RecordingWindow())` accepts the usual calls; `html()` writes what a
    browser connected to a server would have been sent, after meshcat's bundled viewer.
    """

    web_url = None

    def __init__(self):
        self.tree = SceneTree()

    def send(self, command) -> None:
        """Apply one meshcat command to the recorded scene tree."""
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
        """The recorded scene as one page (`static_html`)."""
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


def recorded(draw: Callable[[meshcat.Visualizer], object]) -> tuple[RecordingWindow, object]:
    """`draw(vis)` into a visualizer that records instead of sending; returns the recording
    and what draw returned."""
    window = RecordingWindow()
    return window, draw(meshcat.Visualizer(window=window))


def swatch(color: int, text: str, kind: str = "swatch") -> str:
    """One legend row: a swatch (or a dot) of the colour and the text, escaped."""
    return f'<span class="{kind}" style="background:{color_hex(color)}"></span>{html.escape(text)}'


def legend_div(rows: Iterable[str]) -> str:
    """The page's legend box holding the given rows."""
    return '<div id="legend">' + "<br>".join(rows) + "</div>"


def legend_html(drawn: DrawnPlan, problem: Problem, result: PlanResult | None) -> str:
    """The page's legend: the plan's status, a swatch per trace, the support markers."""
    rows = []
    if result is not None:
        name = html.escape(problem.name or "plan")
        rows.append(f"<b>{name}</b> &mdash; {html.escape(plan_status(result))}")
    rows += [swatch(tr.color, tr.label) for tr in drawn.traces]
    if drawn.support_times.size:
        marker = marker_color(drawn.traces[0].color)
        text = f"kernel support points ({drawn.support_times.size} times)"
        rows.append(swatch(marker, text, "dot"))
    return legend_div(rows)


def page_info(name, status, success, robot: Robot, drawn, listing: dict) -> dict:
    """What a page knows about what it plays (`rkhsPlan`; tests read it): the name and
    status, the playback, the robot's visuals, `listing` (the traces or the steps), the
    camera, the end-effector trace and the scene objects framed."""
    return {
        "problem": name,
        "status": status,
        "success": success,
        "duration": drawn.duration,
        "fps": drawn.fps,
        "robot_node": ROBOT_NODE,
        "visuals": [g.name for g in robot.visual_model.geometryObjects],
        **listing,
        "camera": {"target": drawn.target.tolist(), "eye": drawn.eye.tolist()},
        "trace": drawn.trace.tolist(),
        "framed_objects": list(drawn.framed),
    }


def plan_info(drawn: DrawnPlan, problem: Problem, result: PlanResult | None) -> dict:
    """What the page knows about the plan (`rkhsPlan` in the page; tests read it)."""
    listing = {
        "traces": [{"label": t.label, "color": color_hex(t.color)} for t in drawn.traces],
        "support_times": drawn.support_times.tolist(),
    }
    status = None if result is None else result.status
    success = None if result is None else bool(result.success)
    return page_info(problem.name, status, success, problem.robot, drawn, listing)


def render_html(
    problem: Problem,
    result: PlanResult | None,
    overlays: Iterable[Overlay] | None = None,
    **options,
) -> str:
    """The whole animated view as one self-contained HTML page (see `draw_plan`)."""
    options.setdefault("labels", False)  # the page has its own legend
    window, drawn = recorded(lambda vis: draw_plan(vis, problem, result, overlays, **options))
    title = f"rkhs-planner: {problem.name}" if problem.name else "rkhs-planner"
    return window.html(
        title, legend_html(drawn, problem, result), plan_info(drawn, problem, result)
    )


def write_page(path: str | Path, text: str) -> Path:
    """Write a page to path, making its folder as needed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def export_html(
    problem: Problem,
    result: PlanResult | None,
    path: str | Path,
    overlays: Iterable[Overlay] | None = None,
    **options,
) -> Path:
    """Write the animated view to one HTML file that opens offline; no server is started."""
    return write_page(path, render_html(problem, result, overlays, **options))
