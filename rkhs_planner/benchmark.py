"""Benchmark sweeps: several planners over folders of MoveIt problems, side by side.

Every planner's output is judged by the same certified mesh check (of its polyline, 0.02
rad fine) and timed by the same parameterization under the Panda's limits. Sweeps run in
this process, over local worker processes, or on a Dask cluster; each task is a plain
tuple, so records do not depend on where they ran.
"""

from __future__ import annotations

import csv
import time
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, fields
from functools import cache
from pathlib import Path

import numpy as np

from .api import load_problem, plan, shortest_limit, time_left
from .api import warm_up as api_warm_up
from .errors import PlanningInputError, PlanningTimeLimit, PlanningWarning
from .multistart import RRT_TIME
from .optimizer import chomp_options
from .progress import progress
from .robot import DEFAULT_FINGER

PLANNERS = ("rkhs", "chomp", "rrtconnect")


@dataclass(frozen=True)
class Record:
    """One planner on one problem."""

    problem_class: str
    problem: str
    planner: str
    status: str  # success, failed or rejected
    reason: str
    planning_time_s: float = float("nan")
    iterations: int = 0
    seeds: int = 0
    seed: str = ""  # rkhs: the kind of seed that passed (straight, via-points, CHOMP path, ...)
    path_length: float = float("nan")  # joint-space length (rad)
    smoothness: float = float("nan")  # waypoint-space acceleration norm, 100 samples
    motion_time_s: float = float("nan")
    peak_velocity: float = float("nan")  # largest |v| / v_max after time parameterization
    peak_acceleration: float = float("nan")
    peak_jerk: float = float("nan")
    min_clearance_m: float = float("nan")
    certified_clearance_m: float = float("nan")  # lower bound over the continuous motion
    time_limit_s: float = float("inf")  # the limit the plan ran under (inf: none)
    refine_time_s: float = 0.0  # of planning_time_s, spent by `refine.shorten`
    refine_factor: float = float("nan")  # the deformation's scale it kept (1: unchanged)
    refine_joints: int = 0  # joints whose deformation its joint-wise shrink scaled down
    refine_redrawn: bool = False  # its refinement took a new sphere-sampler path
    report_time_s: float = 0.0  # after planning: measuring the clearances (`Clearances`)
    timing_time_s: float = float("nan")  # after planning: `timing.certified_timing`


TUNING_CLASSES = ("bookshelf_small", "bookshelf_tall", "box", "table_pick", "table_under_pick")
# the groups the benchmark scripts report apart: name -> whether a class belongs to it
CLASS_GROUPS = {
    "tuning": lambda c: c in TUNING_CLASSES,
    "checking": lambda c: c not in TUNING_CLASSES,
    "all": lambda c: True,
}
OVERRUN = 0.02  # s past its time limit that a plan may end (the robustness issue's target)


def find_problems(folders: Iterable[str | Path]) -> list[tuple[str, Path, Path]]:
    """(class, scene, request) for every requestNNNN.yaml with its sceneNNNN.yaml (or the
    folder's scene.yaml); a folder without requests stands for its class subfolders."""
    out = []
    for folder in map(Path, folders):
        if not folder.is_dir():
            raise PlanningInputError(f"no such problem folder: {folder}")
        if not any(folder.glob("request*.yaml")):  # a folder of problem classes
            classes = sorted(p for p in folder.iterdir() if p.is_dir())
            out += find_problems(classes)
            continue
        for request in sorted(folder.glob("request*.yaml")):
            scene = folder / request.name.replace("request", "scene", 1)
            if not scene.exists():
                scene = folder / "scene.yaml"  # one scene shared by all requests
            if not scene.exists():
                raise PlanningInputError(f"{request} has no scene file beside it")
            out.append((folder.name, scene, request))
    return out


def _solve(name: str, problem, settings: dict):
    """Run one planner through `api.plan`; returns (result, seeds tried, kind of the seed
    that ended it, seconds spent measuring the clearances after the plan)."""
    method = {"rkhs": "multistart", "chomp": "chomp", "rrtconnect": "rrtconnect"}.get(name)
    if method is None:
        raise PlanningInputError(f"unknown planner {name!r} (choose from {', '.join(PLANNERS)})")
    result = plan(
        problem,
        method=method,
        time_limit=settings.get("time_limit"),
        rrt_time=settings.get("rrt_time", RRT_TIME),
        refine=settings.get("refine"),
    )
    seeds, kind = (result.seeds_tried, result.seed_kind) if name == "rkhs" else (1, "")
    start = time.perf_counter()
    if result.validation is not None:
        result.validation.clearances  # noqa: B018  (measured on first read)
    return result, seeds, kind, time.perf_counter() - start


def as_pose_goal(
    problem, frame: str = "panda_hand", goal_set: bool = False, time_limit: float | None = None
):
    """The problem with its joint goal turned into that configuration's `frame` pose
    (1 mm, 0.01 rad), solved again by IK as a pose request is (`api.timed_pose_goal`),
    as cuRobo benchmarks MotionBenchMaker; and the IK's time, which counts as planning (the
    problem's time limit, or `time_limit` if shorter, bounds the IK, and what the IK leaves
    of it is the plan's, `api.time_left`)."""
    from dataclasses import replace

    from .api import timed_pose_goal
    from .pose_goal import PoseGoal

    goal = PoseGoal.at(frame, problem.robot.frame_pose(problem.goal, frame))
    within = shortest_limit(problem.time_limit, time_limit)
    q, spent = timed_pose_goal(problem.robot, problem.scene, problem.start, goal, goal_set, within)
    limit = time_left(problem.time_limit, spent)
    return replace(problem, goal=q, pose_goal=goal, goal_set=goal_set, time_limit=limit), spent


@cache
def warm_up(finger: float = DEFAULT_FINGER) -> None:
    """`api.warm_up`, then each baseline once on the default counter-top problem and the
    robot's hulls and motion radii (computed once per robot), once per process and finger
    opening: no record's planning time should hold them."""
    from .sampling import rrt_connect

    api_warm_up(finger)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlanningWarning)
        problem = load_problem(finger=finger)
    plan(problem, chomp_options(max_iterations=5), method="chomp")
    rrt_connect(problem, time_limit=0.5)
    _ = problem.robot.hulls, problem.robot.motion_radii  # cached properties, computed once


def run_task(task: tuple) -> Record:
    """One (class, scene, request, planner, finger, settings) task; never raises for a
    problem's own faults: a rejected request or a failed plan is a record with its reason.
    The first task in a process warms the planners up (`warm_up`), untimed."""
    klass, scene, request, name, finger, settings = task
    warm_up(finger)
    problem_name = Path(request).stem
    try:
        problem = load_problem(scene, request, finger=finger)
        ik_time, limit = 0.0, settings.get("time_limit")
        shortest = shortest_limit(limit, problem.time_limit)
        if settings.get("pose_goals"):
            t0 = time.perf_counter()
            try:
                problem, ik_time = as_pose_goal(problem, goal_set=bool(settings.get("goal_sets")),
                                                time_limit=limit)  # fmt: skip
            except PlanningTimeLimit as exc:
                spent = time.perf_counter() - t0
                return Record(klass, problem_name, name, "failed", str(exc), spent,
                              time_limit_s=shortest)  # fmt: skip
            settings = dict(settings, time_limit=time_left(limit, ik_time))
        result, seeds, kind, report_time = _solve(name, problem, settings)
        result.planning_time += ik_time
    except PlanningInputError as exc:
        return Record(klass, problem_name, name, "rejected", str(exc))
    if settings.get("save_dir") and hasattr(result, "save_json"):
        folder = Path(settings["save_dir"])
        folder.mkdir(parents=True, exist_ok=True)
        result.save_json(folder / f"{klass}_{problem_name}_{name}.json")
    record = dict(
        problem_class=klass,
        problem=problem_name,
        planner=name,
        status="success" if result.success else "failed",
        reason=result.message,
        planning_time_s=result.planning_time,
        iterations=result.nit,
        seeds=seeds,
        seed=kind if result.success else "",
        min_clearance_m=result.min_clearance,
        certified_clearance_m=result.certified_clearance,
        # the IK's and the plan's, as planning_time_s
        time_limit_s=float("inf") if shortest is None else shortest,
        report_time_s=report_time,
    )
    record["refine_time_s"] = result.timings.get("refine", 0.0)
    if result.success:
        try:
            result = _timing(problem, result, record)
        except (RuntimeError, ValueError) as exc:  # a failed timing is recorded, not fatal
            record["reason"] = f"time parameterization failed: {exc}"
        if result.refinement is not None:
            record["refine_factor"] = result.refinement.factor
            record["refine_joints"] = sum(r < 1.0 for r in result.refinement.joint_factors or ())
            record["refine_redrawn"] = result.refinement.redrawn
        traj = result.trajectory
        Q = traj(np.linspace(0.0, 1.0, 1000))
        record["path_length"] = float(np.linalg.norm(np.diff(Q, axis=0), axis=1).sum())
        record["smoothness"] = result.final_smoothness()
    return Record(**record)


def _timing(problem, result, record: dict):
    """Record the motion time and peak ratios of the plan timed and certified as written
    (`timing.certified_timing`); returns the plan whose path was timed."""
    from .timing import certified_timing

    t0 = time.perf_counter()
    done = certified_timing(problem, result)
    record["timing_time_s"] = time.perf_counter() - t0
    v, a, j = done.timed.peak_ratios()
    record.update(
        motion_time_s=done.timed.duration, peak_velocity=v, peak_acceleration=a, peak_jerk=j
    )
    return done.result


def run(
    tasks: Sequence[tuple], workers: int = 1, scheduler: str | None = None, bar: bool = True
) -> list[Record]:
    """Run tasks here (workers = 1), on local processes, or on a Dask scheduler; records
    come back in task order whichever way they ran."""
    done: dict[int, Record] = {}
    ticks = progress(range(len(tasks)), "sweep") if bar else range(len(tasks))
    if scheduler is not None:
        from distributed import Client, as_completed

        with Client(scheduler) as client:
            futures = client.map(run_task, list(tasks), pure=False)
            index = {f.key: i for i, f in enumerate(futures)}
            finished = as_completed(futures)
            for _ in ticks:
                future = next(finished)
                done[index[future.key]] = future.result()
    elif workers > 1:
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(run_task, t): i for i, t in enumerate(tasks)}
            finished = as_completed(futures)
            for _ in ticks:
                future = next(finished)
                done[futures[future]] = future.result()
    else:
        for i in ticks:
            done[i] = run_task(tasks[i])
    return [done[i] for i in range(len(tasks))]


def write_csv(records: Sequence[Record], path: str | Path) -> None:
    """The records as a CSV file, one column per Record field."""
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=[x.name for x in fields(Record)])
        writer.writeheader()
        for r in records:
            writer.writerow(asdict(r))


SUMMARY_COLUMNS = (
    "class",
    "planner",
    "success",
    "rejected",
    "median time (ms)",
    "p95 time (ms)",
    "median iterations",
    "median seeds",
    "solved from sphere RRT / CHOMP / RRT-Connect seed",
    "median path length (rad)",
    "median smoothness",
    "median motion time (s)",
    "largest peak ratios v / a / j",
    "median min clearance (mm)",
    "median certified clearance (mm)",
)


def summary(records: Sequence[Record]) -> str:
    """A markdown table per class and planner; medians over the successful plans, times
    over all planned (not rejected) problems."""
    lines = ["| " + " | ".join(SUMMARY_COLUMNS) + " |", "|---" * len(SUMMARY_COLUMNS) + "|"]
    keys = sorted({(r.problem_class, r.planner) for r in records}, key=lambda k: (k[0], k[1]))
    for klass, name in keys:
        rs = [r for r in records if r.problem_class == klass and r.planner == name]
        planned = [r for r in rs if r.status != "rejected"]
        ok = [r for r in planned if r.status == "success"]
        times = np.array([r.planning_time_s for r in planned]) * 1e3

        rate = f"{len(ok)}/{len(planned)} ({100 * len(ok) / max(len(planned), 1):.0f}%)"
        cells = [
            klass,
            name,
            rate,
            str(len(rs) - len(planned)),
            f"{np.median(times):.0f}" if times.size else "-",
            f"{np.percentile(times, 95):.0f}" if times.size else "-",
            _median(ok, "iterations", fmt="{:.0f}"),
            _median(ok, "seeds", fmt="{:.0f}"),
            _seed_counts(ok),
            _median(ok, "path_length"),
            _median(ok, "smoothness", fmt="{:.1f}"),
            _median(ok, "motion_time_s"),
            _peaks(ok),
            _median(ok, "min_clearance_m", 1e3, "{:.1f}"),
            _median(ok, "certified_clearance_m", 1e3, "{:.2f}"),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _median(records: Sequence[Record], attr: str, scale: float = 1.0, fmt: str = "{:.2f}") -> str:
    """The median of a field over the records, scaled and formatted ("-" for none)."""
    vals = [getattr(r, attr) for r in records]
    return fmt.format(scale * float(np.median(vals))) if vals else "-"


def _peaks(ok: Sequence[Record]) -> str:
    """The largest velocity, acceleration and jerk ratios to the limits over the timed
    successes (each at most 1 + the timing's tolerance)."""
    cells = []
    for attr in ("peak_velocity", "peak_acceleration", "peak_jerk"):
        vals = [getattr(r, attr) for r in ok if np.isfinite(getattr(r, attr))]
        cells.append(f"{max(vals):.3f}" if vals else "-")
    return " / ".join(cells)


def _seed_counts(ok: Sequence[Record]) -> str:
    return (
        f"{sum(r.seed.startswith('sphere RRT path') for r in ok)} / "
        f"{sum(r.seed.startswith('CHOMP path') for r in ok)} / "
        f"{sum(r.seed == 'RRT-Connect path' for r in ok)}"
    )


OVERVIEW_COLUMNS = (
    "classes",
    "planner",
    "success",
    "failed",
    "median time (ms)",
    "p95 (ms)",
    "p99 (ms)",
    "slowest (ms)",
    "worst class median (ms)",
    "median without refinement (ms)",
    "median motion time (s)",
    "median certified timing (ms)",
    f"past the limit by > {OVERRUN * 1e3:.0f} ms",
    "solved from sphere RRT / CHOMP / RRT-Connect seed",
)


def overview(records: Sequence[Record]) -> str:
    """A markdown table per planner over the tuning classes (TUNING_CLASSES), the classes
    kept for checking (all others) and all of them: success, the planning-time
    percentiles over every planned problem, the slowest class median, the median with the
    motion-time refinement's share taken out, the median motion time of the successes and
    the median time their certified timing took (after planning, not in its time), and the
    plans that ran past their time limit."""
    lines = ["| " + " | ".join(OVERVIEW_COLUMNS) + " |", "|---" * len(OVERVIEW_COLUMNS) + "|"]
    labels = {
        "tuning": "tuning (" + ", ".join(TUNING_CLASSES) + ")",
        "checking": "checking (the others)",
        "all": "all",
    }
    for name in sorted({r.planner for r in records}):
        for group, member in CLASS_GROUPS.items():
            label = labels[group]
            planned = [
                r
                for r in records
                if r.planner == name and r.status != "rejected" and member(r.problem_class)
            ]
            if not planned:
                continue
            ok = [r for r in planned if r.status == "success"]
            t = np.array([r.planning_time_s for r in planned]) * 1e3
            refine = np.array([r.refine_time_s for r in planned]) * 1e3
            per_class = [
                np.median([r.planning_time_s for r in planned if r.problem_class == c]) * 1e3
                for c in sorted({r.problem_class for r in planned})
            ]
            late = sum(r.planning_time_s > r.time_limit_s + OVERRUN for r in planned)
            cells = [
                label,
                name,
                f"{len(ok)}/{len(planned)}",
                str(len(planned) - len(ok)),
                f"{np.median(t):.0f}",
                f"{np.percentile(t, 95):.0f}",
                f"{np.percentile(t, 99):.0f}",
                f"{t.max():.0f}",
                f"{max(per_class):.0f}",
                f"{np.median(t - refine):.0f}",
                _median(ok, "motion_time_s"),
                _median(ok, "timing_time_s", 1e3, "{:.0f}"),
                str(late),
                _seed_counts(ok),
            ]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot_times(records: Sequence[Record], path: str | Path) -> None:
    """Success against planning time per planner: the fraction of planned problems solved
    within each time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    colours = {"rkhs": "tab:orange", "chomp": "tab:blue", "rrtconnect": "tab:green"}
    for name in sorted({r.planner for r in records}):
        planned = [r for r in records if r.planner == name and r.status != "rejected"]
        solved = np.sort([r.planning_time_s for r in planned if r.status == "success"])
        if not planned:
            continue
        frac = np.arange(1, solved.size + 1) / len(planned)
        ax.step(solved, frac, where="post", label=name, color=colours.get(name))
    ax.set_xscale("log")
    ax.set_xlabel("planning time (s)")
    ax.set_ylabel("fraction of problems solved")
    ax.set_ylim(0, 1.02)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
