"""`rkhs-plan`: plan one problem from MoveIt scene and request files, write the trajectory.

Exit codes: 0 planned, 1 planning failed (the reason on stderr), 2 bad input or an output
that cannot be written, 3 an internal error, 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
import warnings
from contextlib import contextmanager
from pathlib import Path

from .api import load_problem, plan, warm_up
from .errors import PlanningInputError, PlanningTimeLimit, PlanningWarning
from .multistart import MultiStartOptions
from .optimizer import KERNELS, PlannerOptions, chomp_options
from .problem import DEFAULT_REQUEST, DEFAULT_SCENE, load_request
from .robot import DEFAULT_FINGER, load_panda
from .scene import load_scene

PROGRESS_AFTER = 1.0  # s of planning before the first progress line on stderr
# The warm-up loads numba's compiled kernels from their cache in well under a second; on a
# machine that has none yet it compiles them, about a minute on two cores (56 s measured).
LOADING = "loading the compiled kernels (a new machine compiles them once: about a minute)"
LOADING_EVERY = 10.0  # s between the loading's progress lines
_UMASK = os.umask(0)
os.umask(_UMASK)


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Defaults shown where a flag has one and its help does not already say it."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default in (None, False, argparse.SUPPRESS) or "default" in text:
            return text
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    """The command line of `rkhs-plan`."""
    p = argparse.ArgumentParser(
        prog="rkhs-plan",
        description="Plan a smooth collision-free Panda trajectory by functional gradient "
        "descent in an RKHS. With no arguments, plans the default counter-top problem. "
        "Exit codes: 0 planned, 1 planning failed, 2 bad input or unwritable output, "
        "3 internal error, 130 interrupted.",
        formatter_class=_Help,
    )
    p.add_argument("--scene", type=Path, default=DEFAULT_SCENE, help="MoveIt planning-scene YAML")
    p.add_argument(
        "--request", type=Path, default=DEFAULT_REQUEST, help="MoveIt motion-plan-request YAML"
    )
    p.add_argument("--out", type=Path, default=Path("trajectory.json"), help="trajectory JSON")
    p.add_argument(
        "--out-failed",
        type=Path,
        default=None,
        help="where a failed plan's trajectory goes (default: OUT with .failed.json)",
    )
    p.add_argument(
        "--html", type=Path, default=None, help="also write a self-contained HTML playback"
    )
    p.add_argument(
        "--show", action="store_true", help="play the plan in meshcat (prints its URL) until Ctrl-C"
    )
    p.add_argument(
        "--finger",
        type=float,
        default=None,
        help="finger opening in m (default: the request's start state, else 0.04)",
    )
    p.add_argument(
        "--planner",
        choices=("rkhs", "chomp"),
        default="rkhs",
        help="rkhs (Gaussian kernels, max cost) or the CHOMP baseline (waypoints, integral cost)",
    )
    p.add_argument(
        "--single",
        action="store_true",
        help="rkhs: the paper's single run from the straight line, instead of the default "
        "multi-start (many seeds, then the approach path, the sphere sampler's, bold runs, "
        "CHOMP's and RRT-Connect's paths)",
    )
    p.add_argument(
        "--no-refine",
        action="store_true",
        help="multi-start: keep the first certified plan; by default its kernel expansion is "
        "shrunk toward the straight line while the certificate holds (shorter motions)",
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
        "allowed_planning_time, else none); it only cuts the search short. The process's "
        "one-time loading of the compiled kernels comes before the plan's clock starts",
    )
    p.add_argument(
        "--rng-seed",
        type=int,
        help=f"multi-start: seed of the random seeds (default {ms.rng_seed})",
    )
    p.add_argument("--kernel", choices=KERNELS, help="scalar kernel (default: gaussian)")
    p.add_argument("--cost", choices=("max", "quadrature", "integral"), help="obstacle reduce")
    p.add_argument(
        "--max-iterations",
        type=int,
        help=f"iterations of a single run (default {PlannerOptions.max_iterations})",
    )
    p.add_argument("--step", type=float, help=f"lambda (default {PlannerOptions.step:g})")
    p.add_argument("--beta", type=float, help=f"RKHS norm weight (default {PlannerOptions.beta:g})")
    p.add_argument("--width", type=float, help=f"kernel width (default {PlannerOptions.width:g})")
    p.add_argument(
        "--sections",
        type=int,
        dest="n_sections",
        help=f"N_x max points (default {PlannerOptions.n_sections})",
    )
    p.add_argument("--coupling", choices=("inertia", "identity"), help="joint coupling B")
    p.add_argument(
        "--time-parameterize",
        action="store_true",
        help="time the plan under the Panda's velocity, acceleration and jerk limits and "
        'write it in seconds (time_unit "s")',
    )
    p.add_argument(
        "--format",
        choices=("json", "ros", "csv"),
        default="json",
        help="json: the planner's record; ros: trajectory_msgs/JointTrajectory (YAML for a "
        ".yaml OUT, else JSON; timed); csv: one row per sample",
    )
    p.add_argument(
        "--plots",
        type=Path,
        default=None,
        help="also write a PNG: the timed profiles over their limits when timed, else the "
        "optimizer's history and the joint motion",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    return p


FLAG_CHECKS = (  # (flag, attribute, test, what it needs)
    ("--sections", "n_sections", lambda v: v >= 1, "at least 1"),
    ("--max-iterations", "max_iterations", lambda v: v >= 0, "at least 0"),
    ("--step", "step", lambda v: v > 0, "positive"),
    ("--beta", "beta", lambda v: v >= 0, "at least 0"),
    ("--width", "width", lambda v: v >= 1e-4, "at least 1e-4 (normalized time)"),
    ("--seeds", "seeds", lambda v: v >= 0, "at least 0"),
    ("--rng-seed", "rng_seed", lambda v: v >= 0, "at least 0"),
    ("--time-limit", "time_limit", lambda v: v > 0, "positive"),
    ("--finger", "finger", lambda v: 0 <= v <= 0.1, "in [0, 0.1] m"),
)


def check_flags(args: argparse.Namespace) -> None:
    """Each numeric flag within its range, named as the user typed it."""
    import math

    for flag, attr, test, need in FLAG_CHECKS:
        value = getattr(args, attr)
        if value is not None and not (math.isfinite(value) and test(value)):
            raise PlanningInputError(f"{flag} must be {need}, got {value:.6g}")
    if args.beta is not None and args.step is not None and args.beta >= args.step:
        raise PlanningInputError(f"--beta must be below --step, got {args.beta:g} >= {args.step:g}")
    given = [
        f"--{n.replace('_', '-')}" for n in ("seeds", "rng_seed") if getattr(args, n) is not None
    ]
    if given and (args.single or args.planner != "rkhs"):
        raise PlanningInputError(f"{', '.join(given)} only apply to the multi-start")
    if args.single and args.planner != "rkhs":
        raise PlanningInputError(f"--single plans with rkhs, not {args.planner}")
    inputs = {args.scene.resolve(), args.request.resolve()}
    for flag, path in (
        ("--out", args.out),
        ("--html", args.html),
        ("--out-failed", args.out_failed),
    ):
        if path is not None and path.resolve() in inputs:
            raise PlanningInputError(f"{flag} {path} is one of the input files")


def planner_options(args: argparse.Namespace) -> PlannerOptions:
    """The chosen planner's defaults with the options given on the command line."""
    fields = ("kernel", "cost", "max_iterations", "step", "beta", "width", "n_sections")
    given = {f: getattr(args, f) for f in fields + ("coupling",) if getattr(args, f) is not None}
    return chomp_options(**given) if args.planner == "chomp" else PlannerOptions(**given)


def multistart_options(args: argparse.Namespace) -> MultiStartOptions:
    """MultiStartOptions with the --seeds and --rng-seed given (a third of the seeds
    through independent via points, the rest bends of the line, as by default)."""
    given = {}
    if args.seeds is not None:
        given.update(n_seeds=args.seeds // 3, n_bends=args.seeds - args.seeds // 3)
    if args.rng_seed is not None:
        given["rng_seed"] = args.rng_seed
    return MultiStartOptions(**given)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; any failure is one line on stderr and a non-zero exit code."""
    args = build_parser().parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # numpy's, from extreme inputs
            warnings.showwarning = _one_line_warning
            return _run(args)
    except KeyboardInterrupt:
        print("rkhs-plan: interrupted", file=sys.stderr)
        return 130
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


def _one_line_warning(message, category, *_args, **_kwargs) -> None:
    label = "warning" if issubclass(category, PlanningWarning) else category.__name__
    print(f"rkhs-plan: {label}: {message}", file=sys.stderr)


@contextmanager
def _progress(quiet: bool, what: str = "planning", every: float | None = None):
    """A line on stderr once `what` has taken PROGRESS_AFTER seconds, then every `every`
    seconds (PROGRESS_AFTER's by default)."""
    done = threading.Event()
    start = time.perf_counter()

    def report():
        wait = PROGRESS_AFTER
        while not done.wait(wait):
            print(f"rkhs-plan: {what} ({time.perf_counter() - start:.0f} s) ...", file=sys.stderr)
            wait = PROGRESS_AFTER if every is None else every

    thread = None if quiet else threading.Thread(target=report, daemon=True)
    if thread is not None:
        thread.start()
    try:
        yield
    finally:
        done.set()
        if thread is not None:
            thread.join()


def _run(args: argparse.Namespace) -> int:
    try:
        check_flags(args)
        options = planner_options(args)
        load_scene(args.scene)  # bad input is refused before the loading below
        finger = args.finger
        if finger is None:
            finger = load_request(args.request, load_panda(DEFAULT_FINGER)).finger
        with _progress(args.quiet, LOADING, every=LOADING_EVERY):
            warm_up(DEFAULT_FINGER if finger is None else finger)  # not the plan's time
        # a pose goal's IK counts in the time limit, and runs with the kernels loaded
        problem = load_problem(args.scene, args.request, args.finger, args.time_limit)
        method = "chomp" if args.planner == "chomp" else "single" if args.single else "multistart"
        _ = problem.robot.hulls, problem.robot.motion_radii  # computed once per robot
        with _progress(args.quiet):
            result = plan(
                problem,
                options,
                method=method,
                multistart=multistart_options(args) if method == "multistart" else None,
                time_limit=args.time_limit,
                refine=False if args.no_refine else None,
            )
    except PlanningInputError as exc:
        print(f"rkhs-plan: error: {exc}", file=sys.stderr)
        return 2
    except PlanningTimeLimit as exc:
        print(f"rkhs-plan: planning failed: {exc}", file=sys.stderr)
        return 1
    print(result.summary())
    out = args.out if result.success else _failed_path(args)
    try:
        done = _timed(args, problem, result)
        result = result if done is None else done.result  # the path that timed shorter
        outputs = {out: lambda path: _write_trajectory(path, args, problem, result, done)}
        if args.html is not None:
            from .visualize import export_html

            outputs[args.html] = lambda path: export_html(problem, result, path)
        if args.plots is not None:
            outputs[args.plots] = lambda path: _write_plots(path, problem, result, done)
        _write_all(outputs)
    except TimingFailed as exc:
        print(f"rkhs-plan: planning failed: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"rkhs-plan: error: cannot write output: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:  # --plots without matplotlib (the `plot` extra)
        print(f"rkhs-plan: error: {exc}", file=sys.stderr)
        return 2
    print(f"trajectory: {out}" + ("" if result.success else " (failed plan)"))
    if args.html is not None:
        print(f"playback: {args.html}")
    if args.plots is not None:
        print(f"plots: {args.plots}")
    if args.show:
        from .visualize import show

        show(problem, result)
    if not result.success:
        print(f"rkhs-plan: planning failed: {result.message}", file=sys.stderr)
        return 1
    return 0


def _failed_path(args: argparse.Namespace) -> Path:
    """Where a failed plan is written: --out-failed, or OUT's name with .failed.json; the
    last good trajectory at --out is left as it was."""
    if args.out_failed is not None:
        return args.out_failed
    return args.out.with_name(args.out.name.removesuffix(".json") + ".failed.json")


def _timed(args, problem, result):
    """The certified timing when asked for (--time-parameterize, or --format ros)."""
    if not (result.success and (args.time_parameterize or args.format == "ros")):
        return None
    from . import timing

    try:
        done = timing.certified_timing(problem, result)
    except RuntimeError as exc:
        raise TimingFailed(str(exc)) from exc
    v, a, j = done.timed.peak_ratios()
    clearance = done.certificate.certified_clearance * 1e3
    scaled = (problem.velocity_scaling, problem.acceleration_scaling) != (1.0, 1.0)
    limits = (
        f" of the limits scaled by {problem.velocity_scaling:g} (v) and "
        f"{problem.acceleration_scaling:g} (a)"
        if scaled
        else ""
    )
    print(
        f"motion time: {done.timed.duration:.3f} s (peak v {v:.3f}, a {a:.3f}, j {j:.3f}"
        f"{limits}); timed samples certified, clearance {clearance:.2f} mm"
    )
    return done


def _write_trajectory(path: Path, args, problem, result, done) -> None:
    from . import export, timing

    names = problem.robot.joint_names
    if args.format == "ros" and done is not None:
        export.write_joint_trajectory(path, names, done.timed)
    elif args.format == "csv":
        if done is not None:
            timed = done.timed
            export.write_csv(
                path, names, timed.times, timed.positions, timed.velocities, timed.accelerations
            )
        else:
            export.write_csv(path, names, *result.path(), time_unit="normalized")
    elif done is not None:
        timing.save_timed_json(path, result, done.timed, certificate=done.certificate)
    else:
        result.save_json(path)


def _write_plots(path: Path, problem, result, done) -> None:
    from . import plots

    if done is not None:
        robot = problem.robot
        plots.plot_timed(done.timed, path, robot.joint_names, robot.lower, robot.upper)
    else:
        plots.plot_result(result, path, title=problem.name)


class TimingFailed(Exception):
    """A plan that succeeded but whose timed samples could not be certified."""


def _write_all(outputs: dict) -> None:
    """Write every output to a temporary file beside it (folders made as needed), then
    rename them all into place: a failure leaves no output half written or alone."""
    staged = []
    try:
        for path, write in outputs.items():
            path = Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
            os.close(fd)
            os.chmod(tmp, 0o666 & ~_UMASK)  # as a plain open() would have made it
            staged.append((Path(tmp), path))
            write(Path(tmp))
        for tmp, path in staged:
            os.replace(tmp, path)
    finally:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)


if __name__ == "__main__":
    sys.exit(main())
