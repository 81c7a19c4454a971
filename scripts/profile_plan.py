#!/usr/bin/env python3
"""Where one multi-start plan's time goes, phase by phase (ms, the median of several runs).

    python scripts/profile_plan.py scenes/mbm_panda box/0007 table_under_pick/0005

Each problem is CLASS/NNNN inside the folder (sceneNNNN.yaml, requestNNNN.yaml). The
phases are those the planner clocks for its winning run: setup, kinematics, distance,
jacobian, update, validation (the dense check); "other" is everything else in the plan:
seed generation and ordering, the runs that did not win, the last resorts.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rkhs_planner import load_problem
from rkhs_planner.errors import PlanningInputError
from rkhs_planner.multistart import last_resort_seeds, plan_multistart

PHASES = ("setup", "kinematics", "distance", "jacobian", "update", "validation")


def median_plan(problem, runs: int):
    """The multi-start plan (with the benchmark's last resorts) of median planning time
    over `runs`, after one untimed plan (numba's first-run compilation, caches)."""
    plan_multistart(problem, extra_seeds=last_resort_seeds)
    results = [plan_multistart(problem, extra_seeds=last_resort_seeds) for _ in range(runs)]
    return sorted(results, key=lambda r: r.planning_time)[len(results) // 2]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("folder", type=Path, help="folder of problem classes")
    p.add_argument("problems", nargs="+", help="CLASS/NNNN")
    p.add_argument("--runs", type=int, default=5, help="timed runs per problem (median)")
    p.add_argument("--finger", type=float, default=0.065, help="finger opening (MBM: 0.065)")
    args = p.parse_args(argv)
    print("| problem | seed | iterations | total | " + " | ".join(PHASES) + " | other |")
    print("|---" * (len(PHASES) + 5) + "|")
    for name in args.problems:
        klass, _, number = name.partition("/")
        folder = args.folder / klass
        try:
            problem = load_problem(
                folder / f"scene{number}.yaml", folder / f"request{number}.yaml", finger=args.finger
            )
            r = median_plan(problem, max(args.runs, 1))
        except (PlanningInputError, OSError) as exc:
            print(f"profile_plan: {name}: {exc}", file=sys.stderr)
            return 2
        other = r.planning_time - sum(r.timings.values())
        cells = " | ".join(f"{1e3 * r.timings.get(k, 0.0):.1f}" for k in PHASES)
        print(
            f"| {name} | {r.seed_kind} | {r.nit} | {1e3 * r.planning_time:.1f} | {cells} "
            f"| {1e3 * other:.1f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
