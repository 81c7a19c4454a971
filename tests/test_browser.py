"""The plan's view in a real browser: headless Chromium (Debian's package, through
Playwright's Python API, no browser download) loads the exported page offline (and the
live meshcat server's page), the meshes load, the robot is drawn where the camera should
see it, and it moves between two instants of the animation.

WebGL runs on SwiftShader (--enable-unsafe-swiftshader; plain --use-gl=swiftshader gives a
white page). The network flags keep Chromium from calling out, and the test also checks
that the page itself asks for nothing but its own file.
"""

import io
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from playwright.sync_api import sync_playwright

from rkhs_planner import load_problem, plan
from rkhs_planner.visualize import ROBOT_NODE, export_html, show

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless=new",
    "--no-sandbox",  # required as root
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
    "--disable-default-apps",
    "--disable-extensions",
]
VIEWPORT = {"width": 960, "height": 640}
LOAD_TIMEOUT_MS = 120_000
# Set to a folder to keep the screenshots for a look.
SHOTS = os.environ.get("RKHS_BROWSER_SHOTS")

MESHES_LOADED = """(names) => {
  if (window.rkhsPlan && !window.rkhsPlan.loaded) return false;  // the exported page
  if (!window.viewer || viewer.animator.actions.length === 0) return false;
  const root = viewer.scene_tree.children["meshcat"];
  const robot = root && root.children[ROBOT];
  const visuals = robot && robot.children["visuals"];
  if (!visuals) return false;
  for (const name of names) {
    const node = visuals.children[name] && visuals.children[name].children["<object>"];
    if (!node || !node.object.isMesh) return false;
    const position = node.object.geometry.attributes.position;
    if (!position || position.count < 100) return false;
  }
  return true;
}""".replace("ROBOT", repr(ROBOT_NODE))

# Where the robot must appear: its bounding box projected by the page's own camera.
ROBOT_SCREEN_BOX = """() => {
  const THREE = MeshCat.THREE;
  const robot = viewer.scene_tree.children["meshcat"].children[ROBOT].object;
  const box = new THREE.Box3().setFromObject(robot);
  viewer.camera.updateMatrixWorld();
  const w = viewer.renderer.domElement.clientWidth, h = viewer.renderer.domElement.clientHeight;
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (const x of [box.min.x, box.max.x]) for (const y of [box.min.y, box.max.y])
    for (const z of [box.min.z, box.max.z]) {
      const p = new THREE.Vector3(x, y, z).project(viewer.camera);
      const u = (p.x + 1) / 2 * w, v = (1 - p.y) / 2 * h;
      x0 = Math.min(x0, u); x1 = Math.max(x1, u); y0 = Math.min(y0, v); y1 = Math.max(y1, v);
    }
  return [x0, y0, x1, y1, w, h];
}""".replace("ROBOT", repr(ROBOT_NODE))


def seek(page, seconds: float) -> None:
    """Stop playback, show the instant `seconds` of the animation, wait for two frames."""
    page.evaluate(
        """(t) => new Promise((done) => {
             viewer.animator.pause();
             viewer.animator.seek(t);
             requestAnimationFrame(() => requestAnimationFrame(done));
           })""",
        seconds,
    )


def robot_visible(page, visible: bool) -> None:
    page.evaluate(
        """([name, v]) => new Promise((done) => {
             viewer.scene_tree.children["meshcat"].children[name].object.visible = v;
             viewer.set_dirty();
             requestAnimationFrame(() => requestAnimationFrame(done));
           })""",
        [ROBOT_NODE, visible],
    )


def screenshot(page, name: str) -> np.ndarray:
    png = page.screenshot(type="png")
    if SHOTS:
        Path(SHOTS).mkdir(parents=True, exist_ok=True)
        Path(SHOTS, f"{name}.png").write_bytes(png)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def changed(a: np.ndarray, b: np.ndarray, tol: int = 24) -> np.ndarray:
    """Pixels whose colour differs by more than tol in some channel."""
    return np.abs(a - b).max(axis=2) > tol


@pytest.fixture(scope="module")
def page_file(tmp_path_factory):
    problem = load_problem()
    result = plan(problem)  # drawn whether or not the planner succeeded
    path = tmp_path_factory.mktemp("browser") / "plan.html"
    export_html(problem, result, path)
    return path, (problem, result), [g.name for g in problem.robot.visual_model.geometryObjects]


@pytest.fixture(scope="module")
def browser():
    assert Path(CHROMIUM).exists(), (
        f"no Chromium at {CHROMIUM}: apt-get install -y chromium (CI's script does)"
    )
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        try:
            yield b
        finally:
            b.close()


def open_and_check(
    browser, url: str, visuals: list[str], name: str, min_robot: float = 0.02
) -> list[str]:
    """Load url, wait for the meshes, check the robot is drawn (on at least `min_robot` of
    the page) and moves; return the page's requests."""
    started = time.perf_counter()
    context = browser.new_context(viewport=VIEWPORT, device_scale_factor=1)
    page = context.new_page()
    requests, errors = [], []
    page.on("request", lambda r: requests.append(r.url))
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(url, wait_until="load", timeout=LOAD_TIMEOUT_MS)
        # The meshes are parsed by the page's script and can finish after the load event.
        page.wait_for_function(MESHES_LOADED, arg=visuals, timeout=LOAD_TIMEOUT_MS)
        loaded = time.perf_counter() - started
        duration = page.evaluate("viewer.animator.duration")
        assert duration > 0 and page.evaluate("viewer.animator.actions.length") >= len(visuals)

        seek(page, 0.0)
        start = screenshot(page, f"{name}_start")
        seek(page, duration)
        end = screenshot(page, f"{name}_end")
        robot_visible(page, False)
        background = screenshot(page, f"{name}_background")
        robot_visible(page, True)
        x0, y0, x1, y1, w, h = page.evaluate(ROBOT_SCREEN_BOX)
    finally:
        context.close()

    H, W, _ = start.shape
    assert (W, H) == (VIEWPORT["width"], VIEWPORT["height"])
    # The page is not blank, and not white (a failed WebGL context draws nothing).
    for shot in (start, end):
        white = (shot.min(axis=2) > 235).mean()
        assert white < 0.25, f"{white:.0%} of the page is white"
        assert shot.std(axis=(0, 1)).max() > 20, "the page is one flat colour"

    # The robot: what changes when it is hidden (the scene and traces stay).
    m0, m1 = changed(start, background), changed(end, background)
    for m in (m0, m1):
        assert m.mean() > min_robot, f"the robot covers only {m.mean():.2%} of the page"
    # ... and it is where the camera should see it: inside its projected bounding box,
    # which lies in the page.
    assert 0 <= x0 < x1 <= W and 0 <= y0 < y1 <= H, (x0, y0, x1, y1)
    box = np.zeros((H, W), bool)
    box[max(0, int(y0) - 2) : int(np.ceil(y1)) + 2, max(0, int(x0) - 2) : int(np.ceil(x1)) + 2] = 1
    for m in (m0, m1):
        inside = (m & box).sum() / m.sum()
        assert inside > 0.97, f"only {inside:.0%} of the robot's pixels are in its box"
    # Robot pixels look like the Panda: mostly white and grey links.
    light = (start[m0].min(axis=1) > 150).mean()
    assert light > 0.3, f"only {light:.0%} of the robot's pixels are light"

    # It moved between the two instants: its silhouettes differ, and so do the pages.
    moved = (m0 ^ m1).sum() / (m0 | m1).sum()
    assert moved > 0.15, f"the silhouettes at 0 s and {duration} s differ by {moved:.0%}"
    assert changed(start, end).mean() > 0.01
    assert not errors, errors
    print(f"{name}: meshes loaded in {loaded:.1f} s, robot {m0.mean():.1%} of the page")
    return requests


def test_exported_page_draws_the_robot_and_its_motion(page_file, browser):
    path, _, visuals = page_file
    requests = open_and_check(browser, path.as_uri(), visuals, "export")
    # Nothing left the file: one request, for the page itself.
    assert requests == [path.as_uri()], requests


def test_live_viewer_draws_the_robot_and_its_motion(page_file, browser):
    _, (problem, result), visuals = page_file
    viewer = show(problem, result, block=False)
    try:
        requests = open_and_check(browser, viewer.url, visuals, "live")
    finally:
        viewer.close()  # the server would outlive the test otherwise
    assert not viewer.running
    assert all(r.startswith("http://127.0.0.1:") for r in requests), requests


FRAMING_VIEWPORT = {"width": 1280, "height": 800}
SMALL_OBJECT = 0.4  # m: a framed object no larger than this must be wholly in view

PROJECTED = """() => {
  const THREE = MeshCat.THREE;
  const root = viewer.scene_tree.children["meshcat"];
  root.object.updateMatrixWorld(true);
  viewer.camera.updateMatrixWorld();
  const w = viewer.renderer.domElement.clientWidth, h = viewer.renderer.domElement.clientHeight;
  const screen = (v) => {
    const p = v.project(viewer.camera);
    return [(p.x + 1) / 2 * w, (1 - p.y) / 2 * h];
  };
  const world = root.object.matrixWorld;
  const trace = rkhsPlan.trace.map((p) => screen(new THREE.Vector3(...p).applyMatrix4(world)));
  const objects = rkhsPlan.framed_objects.map((name) => {
    const box = new THREE.Box3().setFromObject(root.children["scene"].children[name].object);
    const size = new THREE.Vector3(); box.getSize(size);
    const corners = [];
    for (const x of [box.min.x, box.max.x]) for (const y of [box.min.y, box.max.y])
      for (const z of [box.min.z, box.max.z]) corners.push(screen(new THREE.Vector3(x, y, z)));
    return [name, Math.max(size.x, size.y, size.z), corners];
  });
  return {trace, objects, w, h};
}"""


def _hide(page, names: list[str], hidden: bool) -> None:
    page.evaluate(
        """([names, hidden]) => new Promise((done) => {
             const root = viewer.scene_tree.children["meshcat"];
             for (const n of names) if (root.children[n]) root.children[n].object.visible = !hidden;
             viewer.set_dirty();
             requestAnimationFrame(() => requestAnimationFrame(done));
           })""",
        [names, hidden],
    )


def check_framing(browser, url: str, name: str) -> None:
    """At 1280x800: the robot, the small objects near the motion and every trace point are
    in the frame, and the trace is drawn along its whole projected length (trace pixels
    within a few pixels of 95% of its projected points, with the rest of the view hidden)."""
    context = browser.new_context(viewport=FRAMING_VIEWPORT, device_scale_factor=1)
    page = context.new_page()
    try:
        page.goto(url, wait_until="load", timeout=LOAD_TIMEOUT_MS)
        page.wait_for_function(
            "window.rkhsPlan && rkhsPlan.loaded && viewer.animator.actions.length > 0",
            timeout=LOAD_TIMEOUT_MS,
        )
        seek(page, 0.0)
        x0, y0, x1, y1, w, h = page.evaluate(ROBOT_SCREEN_BOX)
        got = page.evaluate(PROJECTED)
        others = [ROBOT_NODE, "ghosts", "scene", "object"]
        _hide(page, others, True)
        traced = screenshot(page, f"{name}_trace_only")
        _hide(page, ["traces"], True)
        empty = screenshot(page, f"{name}_nothing")
        _hide(page, others + ["traces"], False)
        screenshot(page, f"{name}_framed")
    finally:
        context.close()
    assert 0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h, ("robot", x0, y0, x1, y1)
    trace = np.array(got["trace"])
    assert trace.size and np.all((trace >= 0) & (trace <= [w, h])), "the trace leaves the frame"
    for label, size, corners in got["objects"]:
        c = np.array(corners)
        if size <= SMALL_OBJECT:
            assert np.all((c >= 0) & (c <= [w, h])), f"{label} is cut off"
        else:  # a counter or a wall: in view, not necessarily whole
            assert c[:, 0].max() > 0 and c[:, 0].min() < w and c[:, 1].max() > 0, label
    drawn = changed(traced, empty)
    H, W = drawn.shape
    r = 6
    near = []
    for u, v in trace[:: max(1, len(trace) // 120)]:
        i, j = int(round(v)), int(round(u))
        near.append(drawn[max(0, i - r) : i + r + 1, max(0, j - r) : j + r + 1].any())
    assert np.mean(near) >= 0.95, f"the trace shows at {np.mean(near):.0%} of its points"


def test_the_plan_page_frames_the_robot_the_nearby_objects_and_the_whole_trace(page_file, browser):
    path, _, _ = page_file
    check_framing(browser, path.as_uri(), "framing")


@pytest.fixture(scope="module")
def task_page(tmp_path_factory):
    from rkhs_planner import load_scene
    from rkhs_planner.problem import SCENES_DIR
    from rkhs_planner.tasks import pick_and_place
    from rkhs_planner.visualize import export_task_html

    problem = load_problem()
    scene = load_scene(SCENES_DIR / "countertop" / "pick_and_place.yaml")
    task = pick_and_place(scene, problem.start, "can", (0.30, -0.25), robot=problem.robot)
    path = tmp_path_factory.mktemp("task") / "pick_and_place.html"
    export_task_html(task, path)
    return path, [g.name for g in problem.robot.visual_model.geometryObjects]


def test_the_pick_and_place_page_plays_the_task_and_frames_it(task_page, browser):
    path, visuals = task_page
    # The task's view frames the whole counter-top work, so the arm is smaller in it.
    requests = open_and_check(browser, path.as_uri(), visuals, "task", min_robot=0.01)
    assert requests == [path.as_uri()], requests
    check_framing(browser, path.as_uri(), "task_framing")
