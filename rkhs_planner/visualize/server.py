"""The live viewer: meshcat's server as a subprocess tied to this one, a client to it, and
`show`/`serve`, which draw there and serve until Ctrl-C, SIGTERM or a time limit."""

from __future__ import annotations

import contextlib
import io
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterable

from ..problem import Problem
from ..result import PlanResult
from .meshcat_imports import meshcat
from .paths import Overlay
from .scene import draw_plan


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
    """Terminate the server (killed if it does not stop within timeout) and close its pipe."""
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
        """Whether the server is still up."""
        return self.process.poll() is None

    def close(self) -> None:
        """Close the client's socket and stop the server."""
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
