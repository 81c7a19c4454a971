"""`rkhs-plan`: plan one problem from MoveIt scene and request files, write the trajectory."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .api import load_problem
from .errors import PlanningInputError
from .multistart import MultiStartOptions, last_resort_seeds, plan_multistart
from .optimizer import KERNELS, PlannerOptions, chomp_options, plan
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
    p.add_argument(
        "--planner",
        choices=("rkhs", "chomp"),
        default="rkhs",
        help="rkhs (Gaussian kernels, max cost) or the CHOMP baseline (waypoints, integral cost)",
    )
    p.add_argument(
        "--multistart",
        action="store_true",
        help="rkhs: many seeds (via points, bold large-step runs, then the approach path, "
        "CHOMP's and RRT-Connect's paths) until one passes the dense check; for hard "
        "problems such as MotionBenchMaker",
    )
    ms = MultiStartOptions()
    p.add_argument(
        "--seeds",
        type=int,
        help=f"multi-start: random via-point seeds (default {ms.n_seeds + ms.n_bends})",
    )
    p.add_argument(
        "--time-limit",
        type=float,
        help="seconds the plan may take at most, set-up included (default: the request's "
        "allowed_planning_time, else none); it only cuts the search short",
    )
    p.add_argument(
        "--rng-seed",
        type=int,
        help=f"multi-start: seed of the random seeds (default {ms.rng_seed})",
    )
    p.add_argument("--kernel", choices=KERNELS, help="scalar kernel (default: gaussian)")
    p.add_argument("--cost", choices=("max", "quadrature", "integral"), help="obstacle reduce")
    p.add_argument("--max-iterations", type=int, help="iteration budget (default 200)")
    p.add_argument("--step", type=float, help="lambda: larger is a smaller step")
    p.add_argument("--beta", type=float, help="weight of the RKHS norm")
    p.add_argument("--width", type=float, help="Gaussian/Laplacian kernel width")
    p.add_argument("--sections", type=int, dest="n_sections", help="N_x max points")
    p.add_argument("--coupling", choices=("inertia", "identity"), help="joint coupling B")
    p.add_argument(
        "--time-parameterize",
        action="store_true",
        help="time the plan under the Panda's velocity, acceleration and jerk limits and "
        'write it in seconds (time_unit "s")',
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    return p


def planner_options(args: argparse.Namespace) -> PlannerOptions:
    """The chosen planner's defaults with the options given on the command line."""
    fields = ("kernel", "cost", "max_iterations", "step", "beta", "width", "n_sections")
    given = {f: getattr(args, f) for f in fields + ("coupling",) if getattr(args, f) is not None}
    return chomp_options(**given) if args.planner == "chomp" else PlannerOptions(**given)


def multistart_options(args: argparse.Namespace) -> MultiStartOptions:
    """MultiStartOptions with the --seeds and --rng-seed given (a third of the seeds
    through independent via points, the rest bends of the line, as by default)."""
    given = {}
    if args.seeds is not None and args.seeds < 0:
        raise PlanningInputError(f"--seeds must be at least 0, got {args.seeds}")
    if args.seeds is not None:
        given.update(n_seeds=args.seeds // 3, n_bends=args.seeds - args.seeds // 3)
    if args.rng_seed is not None:
        given["rng_seed"] = args.rng_seed
    return MultiStartOptions(**given)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; any failure is one line on stderr and a non-zero exit code."""
    args = build_parser().parse_args(argv)
    try:
        return _run(args)
    except BrokenPipeError:  # output piped into a command that stopped reading
        sys.stderr.close()
        return 1
    except Exception as exc:
        if args.debug:
            raise
        print(
            f"rkhs-plan: internal error: {exc!r} (rerun with --debug for details)", file=sys.stderr
        )
        return 3


def _run(args: argparse.Namespace) -> int:
    try:
        if args.multistart and args.planner != "rkhs":
            raise PlanningInputError(f"--multistart plans with rkhs, not {args.planner}")
        given = [
            f"--{name.replace('_', '-')}"
            for name in ("seeds", "rng_seed")
            if getattr(args, name) is not None
        ]
        if given and not args.multistart:
            raise PlanningInputError(f"{', '.join(given)} only apply with --multistart")
        options = planner_options(args)
        problem = load_problem(args.scene, args.request, finger=args.finger)
        if args.multistart:
            ms = multistart_options(args)
            result = plan_multistart(
                problem, options, ms, extra_seeds=last_resort_seeds, time_limit=args.time_limit
            )
        else:
            result = plan(problem, options, time_limit=args.time_limit)
    except PlanningInputError as exc:
        print(f"rkhs-plan: error: {exc}", file=sys.stderr)
        return 2
    print(result.summary())
    try:
        if args.time_parameterize and result.success:
            from . import timing

            limits = (timing.PANDA_ACCELERATION_LIMIT, timing.PANDA_JERK_LIMIT)
            timed = timing.time_parameterize(
                result.trajectory, problem.robot.velocity_limit, *limits
            )
            timing.save_timed_json(args.out, result, timed)
            v, a, j = timed.peak_ratios()
            print(f"motion time: {timed.duration:.3f} s (peak v {v:.3f}, a {a:.3f}, j {j:.3f})")
        else:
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
