"""Plan a problem and watch it: the Panda, the scene and the motion in meshcat.

    python scripts/plan_and_visualize.py [--scene S.yaml] [--request R.yaml]
        [--html plan.html] [--plots plan.png] [--no-show] [--seconds N]
        [--no-seed] [--overlay LABEL:COLOUR:TRAJ.json ...]

With no arguments it plans the default counter-top problem, starts a meshcat server,
prints its URL and plays the motion there with the end-effector trace of the plan
(orange), the kernel support points on it, and the straight-line seed (grey) for
comparison, until Ctrl-C. `--html` also writes the same view as one self-contained HTML
file, `--plots` the obstacle cost, smoothness, joint positions and velocities as a PNG.
`--overlay` adds another planner's trace from a trajectory JSON (as `rkhs-plan --out`
writes: uniform samples "q" on normalized time), e.g. `--overlay CHOMP:#1f77b4:chomp.json`.
Exits 1 when planning failed (the failed trajectory is still shown), 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from ..api import load_problem, plan
from ..errors import PlanningInputError
from ..optimizer import PlannerOptions
from ..problem import DEFAULT_REQUEST, DEFAULT_SCENE
from .colors import color_int
from .html import export_html
from .paths import Overlay, seed_overlay
from .server import show


def overlay_from_file(spec: str) -> Overlay:
    """LABEL:COLOUR:FILE.json -> (label, colour, (T, 7) array of the file's "q")."""
    try:
        label, color, path = spec.split(":", 2)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{spec!r} is not LABEL:COLOUR:FILE.json") from None
    try:
        color_int(color)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{color!r} in {spec!r} is not a colour") from None
    try:
        q = np.asarray(json.loads(Path(path).read_text())["q"], dtype=float)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise argparse.ArgumentTypeError(f"cannot read a trajectory from {path}: {exc}") from exc
    return label, color, q


def build_parser() -> argparse.ArgumentParser:
    """The command line of scripts/plan_and_visualize.py (see the module's docstring)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scene", type=Path, default=DEFAULT_SCENE)
    p.add_argument("--request", type=Path, default=DEFAULT_REQUEST)
    p.add_argument("--finger", type=float, default=None, help="default: the request's")
    p.add_argument(
        "--single",
        action="store_true",
        help="the paper's single run (default: the multi-start, as rkhs-plan)",
    )
    p.add_argument("--max-iterations", type=int, default=PlannerOptions().max_iterations)
    p.add_argument("--html", type=Path, help="write the animated view as one HTML file")
    p.add_argument("--plots", type=Path, help="write the per-plan plots as a PNG")
    p.add_argument("--no-show", action="store_true", help="do not start meshcat")
    p.add_argument("--seconds", type=float, help="stop the viewer after this long")
    p.add_argument("--duration", type=float, default=4.0, help="playback length in s")
    p.add_argument("--loop", action="store_true", help="repeat the playback")
    p.add_argument("--no-seed", action="store_true", help="do not overlay the straight line")
    p.add_argument(
        "--overlay",
        type=overlay_from_file,
        action="append",
        default=[],
        metavar="LABEL:COLOUR:TRAJ.json",
        help="overlay another trace (repeatable)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    """Plan, write the requested outputs and show the plan; returns the exit code."""
    args = build_parser().parse_args(argv)
    try:
        problem = load_problem(args.scene, args.request, finger=args.finger)
        options = PlannerOptions(max_iterations=args.max_iterations)
        result = plan(problem, options, method="single" if args.single else "multistart")
    except PlanningInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(result.summary())
    overlays = ([] if args.no_seed else [seed_overlay(problem)]) + args.overlay
    options = {"duration": args.duration, "repetitions": 10**6 if args.loop else 1}
    try:
        if args.html is not None:
            t0 = time.perf_counter()
            export_html(problem, result, args.html, overlays, **options)
            size = args.html.stat().st_size / 2**20
            print(f"playback: {args.html} ({size:.1f} MiB, {time.perf_counter() - t0:.2f} s)")
        if args.plots is not None:
            from ..plots import plot_result

            plot_result(result, args.plots, title=problem.name)
            print(f"plots: {args.plots}")
    except OSError as exc:
        print(f"error: cannot write output: {exc}", file=sys.stderr)
        return 2
    if not args.no_show:
        show(problem, result, overlays, seconds=args.seconds, **options)
    if not result.success:
        print(f"planning failed: {result.message}", file=sys.stderr)
        return 1
    return 0
