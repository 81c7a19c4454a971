"""The meshcat view of a plan: HTML export (self-contained, animated), traces, plots, live."""

import base64
import re
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from rkhs_planner import PlannerOptions, load_problem, plan
from rkhs_planner.cli import main as cli_main
from rkhs_planner.plots import plot_result
from rkhs_planner.visualize import (
    CHOMP_COLOR,
    DURATION,
    FPS,
    RKHS_COLOR,
    ROBOT_NODE,
    LiveViewer,
    color_int,
    export_html,
    frame_positions,
    joint_path,
    seed_overlay,
    show,
    sphere_mesh,
    straight_line,
    support_times,
    tube_mesh,
)
from rkhs_planner.visualize.command import main as watch_main

# XML namespace names in three.js's source: identifiers, never fetched.
NAMESPACES = {"http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg"}


@pytest.fixture(scope="module")
def problem():
    return load_problem()


@pytest.fixture(scope="module")
def result(problem):
    return plan(problem)


@pytest.fixture(scope="module")
def exported(problem, result, tmp_path_factory):
    path = tmp_path_factory.mktemp("html") / "plan.html"
    export_html(problem, result, path)
    return path


def page_commands(text: str) -> list[dict]:
    """The meshcat commands embedded in an exported page, decoded."""
    block = text[text.index("var commands = [") : text.index("];", text.index("var commands"))]
    return [
        umsgpack.unpackb(base64.b64decode(s)) for s in re.findall(r'"([A-Za-z0-9+/=]+)"', block)
    ]


def test_export_is_one_self_contained_file(exported):
    text = exported.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    assert "new MeshCat.Viewer" in text
    # Nothing is loaded from elsewhere: no src/href to a URL, no URL but XML namespaces.
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", text, re.I)
    assert not re.search(r"<script[^>]*\ssrc\s*=", text, re.I)
    assert not re.search(r"<link[^>]*\shref\s*=", text, re.I)
    assert not re.search(r"""url\(\s*["']?(https?:)?//""", text, re.I)
    urls = set(re.findall(r"https?://[^\s\"'`<>)]+", text))
    assert urls <= NAMESPACES, urls - NAMESPACES
    assert exported.stat().st_size > 1_000_000  # the meshes are inline


def test_export_holds_robot_scene_traces_and_animation(exported, problem, result):
    commands = page_commands(exported.read_text(encoding="utf-8"))
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    visuals = [g.name for g in problem.robot.visual_model.geometryObjects]
    for name in visuals:
        assert f"/meshcat/{ROBOT_NODE}/visuals/{name}" in objects
    for obj in problem.scene.objects:
        assert f"/meshcat/scene/{obj.name}" in objects
    assert "/meshcat/traces/RKHS/tube" in objects
    assert "/meshcat/traces/straight-line_seed/tube" in objects
    if support_times(result).size:
        assert "/meshcat/traces/RKHS/support_points" in objects
    # The camera is set through the tree.
    assert any(
        c["type"] == "set_property" and c["path"] == "/Cameras/default/rotated/<object>"
        for c in commands
    )

    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    assert commands[-1] is anim  # after everything it animates
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    n_frames = int(round(DURATION * FPS)) + 1
    moved = 0
    for name in visuals:
        clip = clips[f"/meshcat/{ROBOT_NODE}/visuals/{name}"]
        assert clip["fps"] == FPS
        tracks = {t["name"]: t["keys"] for t in clip["tracks"]}
        assert set(tracks) == {".position", ".quaternion"}
        assert len(tracks[".position"]) == n_frames
        first, last = tracks[".position"][0]["value"], tracks[".position"][-1]["value"]
        moved += np.linalg.norm(np.subtract(first, last)) > 0.02
    assert moved >= 5  # the hand and the distal links travel


def test_animation_plays_the_trajectory(problem, result, tmp_path):
    """The hand's animated position at each frame is where the trajectory puts it."""
    path = export_html(problem, result, tmp_path / "p.html", duration=1.0, fps=10)
    (anim,) = [c for c in page_commands(path.read_text()) if c["type"] == "set_animation"]
    clip = {a["path"]: a["clip"] for a in anim["animations"]}[
        f"/meshcat/{ROBOT_NODE}/visuals/panda_hand_0"
    ]
    keys = {t["name"]: t["keys"] for t in clip["tracks"]}[".position"]
    t = np.array([k["time"] for k in keys]) / clip["fps"]
    np.testing.assert_allclose(t, np.linspace(0, 1, 11))
    robot = problem.robot
    data = robot.model.createData()
    gdata = robot.visual_model.createData()
    gid = robot.visual_model.getGeometryId("panda_hand_0")
    for k, tk in enumerate(t):
        q = robot.full_configuration(result.trajectory(np.array([tk]))[0])
        pin.forwardKinematics(robot.model, data, q)
        pin.updateGeometryPlacements(robot.model, data, robot.visual_model, gdata)
        np.testing.assert_allclose(keys[k]["value"], gdata.oMg[gid].translation, atol=1e-6)


def test_failed_plan_is_still_exported(problem, tmp_path):
    failed = plan(problem, PlannerOptions(max_iterations=0), method="single")
    assert not failed.success
    path = export_html(problem, failed, tmp_path / "failed.html")
    text = path.read_text()
    assert "failed: " in text  # the legend says so
    assert any(c["type"] == "set_animation" for c in page_commands(text))


def test_overlays_take_callables_and_arrays(problem, result, tmp_path):
    seed = straight_line(problem)
    shifted = result.trajectory(np.linspace(0, 1, 50)) + 0.05
    overlays = [
        ("CHOMP", CHOMP_COLOR, shifted),
        ("seed", "#808080", seed),
        ("other", (0.2, 0.6, 0.2), result.trajectory),
    ]
    path = export_html(problem, result, tmp_path / "o.html", overlays)
    text = path.read_text()
    objects = {c["path"] for c in page_commands(text) if c["type"] == "set_object"}
    for node in ("RKHS", "CHOMP", "seed", "other"):
        assert f"/meshcat/traces/{node}/tube" in objects
    for label in ("RKHS", "CHOMP", "seed", "other"):
        assert f"</span>{label}<" in text  # in the legend
    assert "#1f77b4" in text and "#ff7f0e" in text and "#339933" in text
    with pytest.raises(ValueError):
        export_html(problem, result, tmp_path / "bad.html", [("bad", 0, np.zeros(7))])


def test_colors_and_paths(problem, result):
    assert color_int(RKHS_COLOR) == 0xFF7F0E
    assert color_int("#1f77b4") == 0x1F77B4
    assert color_int((1.0, 0.5, 0.0)) == 0xFF8000
    t, Q = joint_path(result.trajectory, 30)
    assert Q.shape == (30, 7) and t[0] == 0 and t[-1] == 1
    t, Q = joint_path(np.zeros((5, 7)))
    np.testing.assert_allclose(t, np.linspace(0, 1, 5))
    label, color, source = seed_overlay(problem)
    np.testing.assert_allclose(source(np.array([0.0, 1.0])), [problem.start, problem.goal])
    # The trace is the hand's tool point, which starts and ends where start and goal put it.
    P = frame_positions(problem.robot, result.trajectory(np.array([0.0, 1.0])))
    data = problem.robot.model.createData()
    fid = problem.robot.model.getFrameId("panda_hand_tcp")
    for q, p in zip((problem.start, problem.goal), P, strict=True):
        pin.framesForwardKinematics(problem.robot.model, data, problem.robot.full_configuration(q))
        np.testing.assert_allclose(p, data.oMf[fid].translation, atol=1e-9)
    assert 0 < support_times(result).size <= len(result.support_points)


def test_tube_and_sphere_meshes():
    P = np.stack([np.linspace(0, 1, 20), np.sin(np.linspace(0, 3, 20)), np.zeros(20)], -1)
    V, F = tube_mesh(P, 0.01, sides=8)
    assert V.shape == (20 * 8 + 2, 3) and F.max() < len(V) and F.min() >= 0
    # Every ring vertex is one radius from its centre.
    ring = V[:-2].reshape(20, 8, 3)
    np.testing.assert_allclose(np.linalg.norm(ring - P[:, None], axis=2), 0.01, rtol=1e-9)
    V, F = sphere_mesh(np.zeros((3, 3)) + [[0, 0, 0], [1, 0, 0], [0, 1, 0]], 0.5)
    assert F.max() < len(V)
    np.testing.assert_allclose(np.linalg.norm(V[: len(V) // 3], axis=1), 0.5)


def test_plots_are_written(result, tmp_path):
    from PIL import Image

    path = plot_result(result, tmp_path / "sub" / "plan.png", title="request01")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(path) as im:
        w, h = im.size
        pixels = np.asarray(im.convert("RGB")).reshape(-1, 3)
    colors = len(np.unique(pixels, axis=0))
    assert w > 800 and h > 500 and colors > 20


def test_cli_writes_html(tmp_path):
    out, page = tmp_path / "t.json", tmp_path / "t.html"
    code = cli_main(["--out", str(out), "--html", str(page)])
    assert code in (0, 1)  # 1: planning failed, and the failure is still shown
    assert out.exists() and "new MeshCat.Viewer" in page.read_text()


def test_script_refuses_a_bad_colour_before_planning_and_an_unwritable_output(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        watch_main(["--no-show", "--overlay", f"x:notacolour:{tmp_path / 'none.json'}"])
    assert exit_.value.code == 2 and "'notacolour' in" in capsys.readouterr().err
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert watch_main(["--no-show", "--plots", str(blocked / "p.png")]) == 2
    assert capsys.readouterr().err.startswith("error: cannot write output")


def test_script_writes_html_and_plots(tmp_path, capsys):
    page, png = tmp_path / "s.html", tmp_path / "s.png"
    code = watch_main(["--no-show", "--html", str(page), "--plots", str(png)])
    assert code in (0, 1)
    assert page.stat().st_size > 1_000_000 and png.stat().st_size > 10_000
    assert "playback:" in capsys.readouterr().out


@pytest.fixture
def live():
    viewers = []
    yield viewers
    for v in viewers:  # teardown: the server would outlive the test otherwise
        v.close()


def test_live_viewer_serves_the_plan_and_stops(problem, result, live, capsys):
    viewer = show(problem, result, block=False)
    live.append(viewer)
    assert isinstance(viewer, LiveViewer) and viewer.running
    assert viewer.url.startswith("http://127.0.0.1:")
    assert viewer.url in capsys.readouterr().out
    # The server holds the whole scene: ask it for the static page it would serve.
    page = viewer.vis.static_html()
    assert page.count("fetch(") > 2 * len(problem.robot.visual_model.geometryObjects)
    viewer.close()
    assert not viewer.running


def test_blocking_show_stops_its_server(problem, result, capsys):
    viewer = show(problem, result, seconds=0.2)
    assert not viewer.running
    assert "meshcat: http" in capsys.readouterr().out


def test_live_viewer_server_dies_with_its_parent(tmp_path):
    """Killed outright (no finally), the process still takes the server with it (Linux)."""
    if not sys.platform.startswith("linux"):
        pytest.skip("PR_SET_PDEATHSIG is Linux only")
    import os
    import signal
    import subprocess
    import time

    code = (
        "import sys, time\n"
        "from rkhs_planner.visualize import LiveViewer\n"
        "v = LiveViewer()\n"
        "print(v.process.pid, flush=True)\n"
        "time.sleep(60)\n"
    )
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        server = int(child.stdout.readline())
        assert alive(server)
    finally:
        child.kill()
        child.wait()
    for _ in range(50):
        if not alive(server):
            break
        time.sleep(0.1)
    else:
        os.kill(server, signal.SIGKILL)
        pytest.fail("the meshcat server outlived its parent")


def alive(pid: int) -> bool:
    """Running, and not a zombie waiting for a parent that does not reap."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] not in "ZX"
