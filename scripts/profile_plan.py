#!/usr/bin/env python3
"""Where one multi-start plan's time goes, phase by phase (ms, the median of several runs).

    python scripts/profile_plan.py scenes/mbm_panda box/0007 table_under_pick/0005
    python scripts/profile_plan.py scenes/mbm_panda --slowest 5 --runs 1

Each problem is CLASS/NNNN inside the folder (sceneNNNN.yaml, requestNNNN.yaml);
`--slowest N` adds the N slowest rkhs plans of a sweep's records (`--records`, by default
docs/mbm/records.csv). Two tables:
- the clocks of the winning run: setup, kinematics, distance, jacobian, update, validation
  (the dense check); "other" is everything else in the plan: seed generation and
  ordering, the runs that did not win, the last resorts;
- the multi-start's phases (`PlanResult.phases`): the first round (with the last resorts it
  reaches), the last resorts after it, the bold runs, the later rounds, the final
  last resorts.
The refinement, which runs after the plan, is not in either.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

from rkhs_planner import load_problem
from rkhs_planner.errors import PlanningInputError
from rkhs_planner.multistart import last_resort_seeds, plan_multistart

CLOCKS = ("setup", "kinematics", "distance", "jacobian", "update", "validation")
PHASES = ("first round", "last resorts", "bold runs", "later rounds", "final last resorts")
RECORDS = Path(__file__).resolve().parent.parent / "docs" / "mbm" / "records.csv"


def median_plan(problem, runs: int):
    """The multi-start plan (with the benchmark's last resorts) of median planning time
    over `runs`, after one untimed plan (numba's first-run compilation, caches)."""
    plan_multistart(problem, extra_seeds=last_resort_seeds)
    results = [plan_multistart(problem, extra_seeds=last_resort_seeds) for _ in range(runs)]
    return sorted(results, key=lambda r: r.planning_time)[len(results) // 2]


def slowest(records: Path, n: int) -> list[str]:
    """CLASS/NNNN of the n slowest rkhs plans in a sweep's records."""
    rows = [r for r in csv.DictReader(records.open()) if r["planner"] == "rkhs"]
    rows.sort(key=lambda r: -float(r["planning_time_s"] or 0.0))
    return [f"{r['problem_class']}/{r['problem'].removeprefix('request')}" for r in rows[:n]]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("folder", type=Path, help="folder of problem classes")
    p.add_argument("problems", nargs="*", help="CLASS/NNNN")
    p.add_argument("--runs", type=int, default=5, help="timed runs per problem (median)")
    p.add_argument("--finger", type=float, default=0.065, help="finger opening (MBM: 0.065)")
    p.add_argument("--slowest", type=int, default=0, help="also the N slowest of --records")
    p.add_argument("--records", type=Path, default=RECORDS, help="a sweep's records.csv")
    args = p.parse_args(argv)
    try:
        names = args.problems + (slowest(args.records, args.slowest) if args.slowest else [])
    except (OSError, KeyError, ValueError) as exc:
        print(f"profile_plan: {args.records}: {exc}", file=sys.stderr)
        return 2
    if not names:
        p.error("give problems or --slowest N")
    plans = []
    for name in names:
        klass, _, number = name.partition("/")
        folder = args.folder / klass
        try:
            problem = load_problem(
                folder / f"scene{number}.yaml", folder / f"request{number}.yaml", finger=args.finger
            )
            plans.append((name, median_plan(problem, max(args.runs, 1))))
        except (PlanningInputError, OSError) as exc:
            print(f"profile_plan: {name}: {exc}", file=sys.stderr)
            return 2
    print("| problem | seed | iterations | total | " + " | ".join(CLOCKS) + " | other |")
    print("|---" * (len(CLOCKS) + 5) + "|")
    for name, r in plans:
        other = r.planning_time - sum(r.timings.values())
        cells = " | ".join(f"{1e3 * r.timings.get(k, 0.0):.1f}" for k in CLOCKS)
        print(
            f"| {name} | {r.seed_kind} | {r.nit} | {1e3 * r.planning_time:.1f} | {cells} "
            f"| {1e3 * other:.1f} |"
        )
    print("\n| problem | success | iterations of all runs | total | " + " | ".join(PHASES) + " |")
    print("|---" * (len(PHASES) + 4) + "|")
    for name, r in plans:
        cells = " | ".join(f"{1e3 * r.phases[k]:.1f}" if k in r.phases else "-" for k in PHASES)
        print(
            f"| {name} | {r.success} | {r.total_iterations} | {1e3 * r.planning_time:.1f} "
            f"| {cells} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
