"""The MotionBenchMaker sweep's command line (`scripts/bench_mbm.py`): rkhs, chomp and
RRT-Connect side by side in one run.

    python scripts/bench_mbm.py scenes/mbm_panda --workers 2 --out docs/mbm

Writes records.csv (one row per planner and problem), summary.md (a table per class and
planner) and times.png (success against planning time) into --out. Every planner's path
is judged by the same certified mesh check (of its polyline, 0.02 rad fine) and timed by
the same parameterization.
--workers N runs N local processes; --scheduler ADDRESS runs on a Dask cluster.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .benchmark import (
    PLANNERS,
    find_problems,
    overview,
    plot_times,
    run,
    summary,
    write_csv,
)
from .errors import PlanningInputError
from .multistart import RRT_TIME


def main(argv: list[str] | None = None) -> int:
    """Run the sweep that argv asks for; 0 on success, 2 on bad input."""
    p = argparse.ArgumentParser(
        description="MotionBenchMaker sweep: rkhs, chomp and RRT-Connect side by side in one run."
    )
    p.add_argument("folders", nargs="+", type=Path, help="folders of sceneNNNN/requestNNNN.yaml")
    p.add_argument("--planners", default=",".join(PLANNERS), help="comma-separated")
    p.add_argument("--out", type=Path, default=Path("docs/mbm"))
    p.add_argument("--finger", type=float, default=0.065, help="finger opening (MBM: 0.065)")
    p.add_argument("--workers", type=int, default=1, help="local worker processes")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address")
    p.add_argument("--limit", type=int, default=None, help="first N problems per class")
    p.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="rkhs: seconds a plan may take (default: each request's allowed_planning_time)",
    )
    p.add_argument(
        "--rrt-time",
        type=float,
        default=RRT_TIME,
        help="RRT-Connect's time limit as a planner (s); 0 also turns off rkhs's RRT-Connect "
        "last resort, which is budgeted in state checks (settings.RRT_STATES)",
    )
    p.add_argument(
        "--goal-sets",
        action="store_true",
        help="with --pose-goals: the plan's end slides along the configurations that meet the "
        "pose (a goal set) instead of staying at the best IK solution",
    )
    p.add_argument(
        "--no-refine",
        action="store_true",
        help="rkhs: keep the first certified plan (no motion-time refinement)",
    )
    p.add_argument("--save", type=Path, default=None, help="write every trajectory here")
    p.add_argument(
        "--pose-goals",
        action="store_true",
        help="turn each joint goal into its panda_hand pose and plan to that (IK time counts)",
    )
    args = p.parse_args(argv)
    planners = [x.strip() for x in args.planners.split(",") if x.strip()]
    try:
        unknown = [x for x in planners if x not in PLANNERS]
        if unknown:
            raise PlanningInputError(f"unknown planner(s) {', '.join(unknown)}")
        problems = find_problems(args.folders)
        if args.limit:
            problems = [
                p
                for k in dict.fromkeys(c for c, _, _ in problems)
                for p in [x for x in problems if x[0] == k][: args.limit]
            ]
    except PlanningInputError as exc:
        print(f"bench_mbm: error: {exc}", file=sys.stderr)
        return 2
    settings = {"time_limit": args.time_limit, "rrt_time": args.rrt_time}
    if args.save is not None:
        settings["save_dir"] = str(args.save)
    if args.pose_goals:
        settings["pose_goals"] = True
    if args.goal_sets:
        settings["goal_sets"] = True
    if args.no_refine:
        settings["refine"] = False
    tasks = [
        (klass, str(scene), str(request), name, args.finger, settings)
        for klass, scene, request in problems
        for name in planners
    ]
    start = time.perf_counter()
    records = run(tasks, workers=args.workers, scheduler=args.scheduler)
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(records, args.out / "records.csv")
    table = overview(records) + "\n\n" + summary(records)
    (args.out / "summary.md").write_text(table + "\n")
    plot_times(records, args.out / "times.png")
    print(table)
    print(f"\n{len(tasks)} runs in {time.perf_counter() - start:.0f} s; written to {args.out}")
    return 0
