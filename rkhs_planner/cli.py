"""`rkhs-plan`: plan one problem from MoveIt scene and request files, write the trajectory."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .api import load_problem
from .errors import PlanningInputError
from .optimizer import PlannerOptions, plan
from .problem import DEFAULT_REQUEST, DEFAULT_SCENE
from .robot import DEFAULT_FINGER


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="rkhs-plan",
        description="Plan a smooth collision-free Panda trajectory by functional gradient "
        "descent in an RKHS. With no arguments, plans the default counter-top problem.",
    )
    p.add_argument("--scene", type=Path, default=DEFAULT_SCENE, help="MoveIt planning-scene YAML")
    p.add_argument(
        "--request", type=Path, default=DEFAULT_REQUEST, help="MoveIt motion-plan-request YAML"
    )
    p.add_argument("--out", type=Path, default=Path("trajectory.json"), help="trajectory JSON")
    p.add_argument(
        "--html", type=Path, default=None, help="also write a self-contained HTML playback"
    )
    p.add_argument(
        "--show", action="store_true", help="play the plan in meshcat (prints its URL) until Ctrl-C"
    )
    p.add_argument(
        "--finger", type=float, default=DEFAULT_FINGER, help="finger opening in m (MBM: 0.065)"
    )
    defaults = PlannerOptions()
    p.add_argument("--max-iterations", type=int, default=defaults.max_iterations)
    p.add_argument(
        "--step", type=float, default=defaults.step, help="lambda (larger: smaller steps)"
    )
    p.add_argument("--beta", type=float, default=defaults.beta, help="RKHS norm weight")
    p.add_argument("--width", type=float, default=defaults.width, help="Gaussian kernel width")
    p.add_argument("--sections", type=int, default=defaults.n_sections, help="N_x max points")
    p.add_argument("--coupling", choices=("inertia", "identity"), default=defaults.coupling)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        options = PlannerOptions(
            width=args.width,
            coupling=args.coupling,
            step=args.step,
            beta=args.beta,
            n_sections=args.sections,
            max_iterations=args.max_iterations,
        )
        problem = load_problem(args.scene, args.request, finger=args.finger)
        result = plan(problem, options)
    except PlanningInputError as exc:
        print(f"rkhs-plan: error: {exc}", file=sys.stderr)
        return 2
    print(result.summary())
    try:
        result.save_json(args.out)
        print(f"trajectory: {args.out}")
        if args.html is not None:
            from .visualize import export_html

            export_html(problem, result, args.html)
            print(f"playback: {args.html}")
    except OSError as exc:
        print(f"rkhs-plan: error: cannot write output: {exc}", file=sys.stderr)
        return 2
    if args.show:
        from .visualize import show

        show(problem, result)
    if not result.success:
        print(f"rkhs-plan: planning failed: {result.message}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
