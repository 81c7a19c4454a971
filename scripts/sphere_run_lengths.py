#!/usr/bin/env python3
"""Run lengths of the sphere sampler's draws, and what a restart schedule would make of them.

    python scripts/sphere_run_lengths.py scenes/mbm_panda [--seeds 8] [--units 512,1024,2048]

For every sample problem that a sweep's plan took to the last resorts (`--records`, at least
`--min-seeds` seeds tried), in one warm process: the samples the covering draw (RNG seed 1)
needs for a path, up to its SPHERE_SAMPLES[0], and the samples each of `--seeds` relaxed
draws (RNG seeds 2, 3, ...) needs, up to SPHERE_SAMPLES[1]. A draw's search is the same
whatever its budget (a budget only cuts it short), so the samples each schedule of relaxed
budgets spends until its first path are counted exactly, on the problems whose covering
draw finds none:

- the planner's: SPHERE_SAMPLES[1] for each of the relaxed draw and its SPHERE_RETRIES;
- Luby's universal restarts (Luby, Sinclair and Zuckerman, 1993) with a unit of samples,
  unit x (1, 1, 2, 1, 1, 2, 4, 1, ...), within the same total;
- doubling budgets from a unit, within the same total.

A problem whose schedule needs more draws than were measured counts as unresolved, with
what it spent. Samples stand in for time (one sample costs about the same in any draw of a
problem); whether the kernel certifies the path found is not modelled, so a schedule that
finds short paths sooner also pays one optimizer run for each that is not certified.
Tuning and checking classes apart.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from rkhs_planner import load_problem
from rkhs_planner.benchmark import CLASS_GROUPS, warm_up
from rkhs_planner.errors import PlanningInputError
from rkhs_planner.progress import progress
from rkhs_planner.settings import RELAXED_SHRINK, SPHERE_RETRIES, SPHERE_SAMPLES
from rkhs_planner.sphere_rrt import sphere_model, sphere_rrt_connect

RECORDS = Path(__file__).resolve().parent.parent / "docs" / "mbm" / "records.csv"


def luby(i: int) -> int:
    """The i-th term (i >= 1) of Luby's sequence 1, 1, 2, 1, 1, 2, 4, 1, 1, 2, ..."""
    k = 1
    while (1 << k) - 1 < i:
        k += 1
    if i == (1 << k) - 1:
        return 1 << (k - 1)
    return luby(i - (1 << (k - 1)) + 1)


def within(budgets, total: int) -> list[int]:
    """The budgets, in order, cut so that they sum to at most `total` samples."""
    out: list[int] = []
    for b in budgets:
        if sum(out) >= total:
            break
        out.append(min(b, total - sum(out)))
    return out


def schedules(units: list[int], draws: int) -> dict[str, list[int]]:
    """The relaxed draws' sample budgets: the planner's, and Luby's and doubling restarts
    for each unit, all within the planner's total."""
    now = [SPHERE_SAMPLES[1]] * (1 + SPHERE_RETRIES)
    total = sum(now)
    out = {"planner's": now}
    for u in units:
        out[f"Luby, unit {u}"] = within((u * luby(i) for i in range(1, 4 * total)), total)
        out[f"doubling from {u}"] = within((u << i for i in range(draws + 20)), total)
    return out


def spent(lengths: list[int | None], budgets: list[int]) -> tuple[int, str]:
    """Samples until the first path under `budgets` (one draw each, in order), and whether
    it was found, none was within the budgets, or more draws than measured were needed."""
    used = 0
    for k, budget in enumerate(budgets):
        if k >= len(lengths):
            return used, "unresolved"
        if lengths[k] is not None and lengths[k] <= budget:
            return used + lengths[k], "found"
        used += budget
    return used, "none"


def run_lengths(folder: Path, names: list[tuple[str, str]], seeds: int) -> list[dict]:
    """Per problem: the covering draw's samples to a path (None: none within its budget)
    and each relaxed draw's."""
    warm_up(0.065)
    rows = []
    for cls, num in progress(names, "draws"):
        scene, request = folder / cls / f"scene{num}.yaml", folder / cls / f"request{num}.yaml"
        problem = load_problem(scene, request, finger=0.065)
        covering = sphere_rrt_connect(problem, 1, SPHERE_SAMPLES[0], model=sphere_model(problem))
        relaxed = sphere_model(problem, RELAXED_SHRINK)
        lengths = []
        for seed in range(2, 2 + seeds):
            found = sphere_rrt_connect(problem, seed, SPHERE_SAMPLES[1], model=relaxed)
            lengths.append(found.samples if found.found else None)
        rows.append(
            {
                "class": cls,
                "problem": num,
                "covering": covering.samples if covering.found else None,
                "relaxed": lengths,
            }
        )
    return rows


def table(rows: list[dict], plans: dict[str, list[int]]) -> str:
    """Samples spent until the first relaxed path, by schedule, tuning and checking apart."""
    lines = [
        "| classes | schedule | problems | no path | unresolved | sum | median | p90 | max |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label in ("tuning", "checking"):
        got = [r for r in rows if CLASS_GROUPS[label](r["class"]) and r["covering"] is None]
        for name, budgets in plans.items() if got else ():
            runs = [spent(r["relaxed"], budgets) for r in got]
            used = np.array([u for u, _ in runs])
            lines.append(
                f"| {label} | {name} | {len(got)} | {sum(w == 'none' for _, w in runs)} | "
                f"{sum(w == 'unresolved' for _, w in runs)} | {used.sum()} | "
                f"{np.median(used):.0f} | {np.percentile(used, 90):.0f} | {used.max()} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("folder", type=Path, help="folder of problem classes")
    p.add_argument("--records", type=Path, default=RECORDS, help="a sweep's records.csv")
    p.add_argument("--min-seeds", type=int, default=5, help="seeds its plan tried, at least")
    p.add_argument("--seeds", type=int, default=8, help="relaxed draws measured per problem")
    p.add_argument("--units", default="512,1024,2048", help="restart units (samples)")
    args = p.parse_args(argv)
    try:
        units = [int(u) for u in args.units.split(",")]
        with args.records.open() as f:
            names = [
                (r["problem_class"], r["problem"].removeprefix("request"))
                for r in csv.DictReader(f)
                if r["planner"] == "rkhs" and int(r["seeds"] or 0) >= args.min_seeds
            ]
        if args.seeds < 1 or any(u < 1 for u in units):
            raise ValueError("--seeds and every unit must be at least 1")
        rows = run_lengths(args.folder, names, args.seeds)
    except (OSError, KeyError, ValueError, PlanningInputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    covered = sum(r["covering"] is not None for r in rows)
    print(f"{len(rows)} problems; the covering draw found a path on {covered}\n")
    print(table(rows, schedules(units, args.seeds)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
