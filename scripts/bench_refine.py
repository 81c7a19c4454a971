"""What each motion-time lever gives, side by side on the same first plans.

    python scripts/bench_refine.py scenes/mbm_panda [--every 3] [--vary min_gain=0.005,0.02]
        [--vary joint_candidates=0,4] [--repair 4]

For every `--every`-th problem of each class, in one warm process: the multi-start's first
certified plan (no refinement), then each lever applied to that same plan, every result
timed by `timing.certified_timing` (TOPP-RA, jerk smoothing, certificate of the timed
samples as written; a lever's result that does not certify counts as no gain):

- refined: `refine.shorten`, the product's refinement (for a plan that detours the refitted
  shortcut below or a new sphere-sampler path, then the shrinks below, as it applies them);
- refined, repaired: the same with `--repair` iterations of the repair (`refine.repaired`:
  the deformation halved past the obstacle that stopped the shrink, optimized back out),
  off in the product by default;
- shrink: the kernel expansion scaled toward the line while the certificate holds, joint by
  joint and then as a whole, alone (no shortcut);
- shortcut: OMPL's vertex reduction of the plan's 100 samples (`sampling.shortened`), the
  polyline then timed with its corners cut within the timing's deviation budget;
- shortcut, refitted: the same reduction refitted in the kernel and optimized until
  certified (`refine`'s shortcut), applied to every plan, not only those that detour;
- the straight line's motion time (a floor that ignores the obstacles) and TOPP-RA's
  velocity/acceleration optimum of the refined path (what a perfect jerk-limited timing
  could at most give back).

Prints median motion times, mean ratios to the first plan and the median costs of the
refinement (with and without the repair) and of OMPL's shortcut, for the tuning classes,
the checking classes and all; then, with `--vary`, the refinement's motion time and cost
with each option value given.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

from rkhs_planner import load_problem, plan
from rkhs_planner.benchmark import CLASS_GROUPS, find_problems
from rkhs_planner.errors import PlanningInputError
from rkhs_planner.optimizer import PlannerOptions, make_kernel
from rkhs_planner.progress import progress
from rkhs_planner.refine import RefineOptions, optimal_duration, shortcut_refit, shorten
from rkhs_planner.sampling import shortened
from rkhs_planner.timing import (
    PANDA_ACCELERATION_LIMIT,
    PANDA_JERK_LIMIT,
    certified_timing,
    time_parameterize,
)
from rkhs_planner.trajectory import KernelTrajectory, PolylineTrajectory
from rkhs_planner.validation import CollisionChecker

COLUMNS = (
    "first plan",
    "refined",
    "refined, repaired",
    "shrink",
    "shortcut",
    "shortcut, refitted",
    "straight line",
    "refined, v/a optimum",
)


def _timed(problem, result, checker) -> float:
    try:
        return certified_timing(problem, result, checker).timed.duration
    except (RuntimeError, ValueError):
        return float("inf")


def measure(
    problem, variants: dict[str, RefineOptions] | None = None, repair: int = 4
) -> dict | None:
    """Motion times (s) and costs (s) of the levers on one problem, and of the refinement
    with each of `variants` (label: options) and with `repair` iterations of the repair;
    None if it failed."""
    first = plan(problem, refine=False)
    if not first.success:
        return None
    checker = CollisionChecker(problem.robot, problem.scene)
    base = _timed(problem, first, checker)
    t0 = time.perf_counter()
    refined = shorten(problem, first, checker=checker)
    refine_cost = time.perf_counter() - t0
    t0 = time.perf_counter()
    repaired = shorten(problem, first, RefineOptions(repair_iterations=repair), checker=checker)
    repair_cost = time.perf_counter() - t0
    shrunk = shorten(problem, first, RefineOptions(shortcut_iterations=0), checker=checker)
    robot = problem.robot
    duration = optimal_duration(first.trajectory, robot.velocity_limit, robot.acceleration_limit)
    refit = shortcut_refit(
        problem, first.trajectory, duration, RefineOptions(detour=1.0), checker, None
    )
    t0 = time.perf_counter()
    waypoints = shortened(problem, first.trajectory.sample(100)[1], checker)
    shortcut_cost = time.perf_counter() - t0
    polyline = dataclasses.replace(first, trajectory=PolylineTrajectory(waypoints))
    limits = (problem.robot.velocity_limit, PANDA_ACCELERATION_LIMIT, PANDA_JERK_LIMIT)
    line = KernelTrajectory.straight(
        problem.start, problem.goal, make_kernel(problem, PlannerOptions())
    )
    refined_timed = certified_timing(problem, refined, checker).timed
    gated = {}
    for label, options in (variants or {}).items():
        t0 = time.perf_counter()
        result = shorten(problem, first, options, checker=checker)
        gated[f"{label} cost"] = time.perf_counter() - t0
        gated[label] = _timed(problem, result, checker)
    return gated | {
        "first plan": base,
        "refined": refined_timed.duration,
        "refined, repaired": min(refined_timed.duration, _timed(problem, repaired, checker)),
        "shrink": min(base, _timed(problem, shrunk, checker)),
        "shortcut": min(base, _timed(problem, polyline, checker)),
        "shortcut, refitted": min(base, _timed(problem, refit[0], checker)) if refit else base,
        "straight line": time_parameterize(line, *limits).duration,
        "refined, v/a optimum": refined_timed.optimal_duration,
        "refine cost": refine_cost,
        "repaired cost": repair_cost,
        "shortcut cost": shortcut_cost,
    }


def table(rows: list[tuple[str, dict]]) -> str:
    """The levers' table, tuning and checking classes apart."""
    head = (
        "| classes | problems | "
        + " | ".join(f"{c} (s)" for c in COLUMNS)
        + " | refined / first | repaired / first | shrink / first | refitted shortcut / first"
        + " | refine cost (ms) | repaired cost (ms) | shortcut cost (ms) |"
    )
    lines = [head, "|---" * (len(COLUMNS) + 9) + "|"]
    for label, member in CLASS_GROUPS.items():
        got = [m for c, m in rows if member(c)]
        if not got:
            continue

        def med(key, scale=1.0, got=got):
            return float(np.median([m[key] for m in got])) * scale

        def ratio(key, got=got):
            return float(np.mean([m[key] / m["first plan"] for m in got]))

        cells = [label, str(len(got))] + [f"{med(c):.3f}" for c in COLUMNS]
        levers = ("refined", "refined, repaired", "shrink", "shortcut, refitted")
        cells += [f"{ratio(k):.4f}" for k in levers]
        costs = ("refine cost", "repaired cost", "shortcut cost")
        cells += [f"{med(k, 1e3):.1f}" for k in costs]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def variant_table(rows: list[tuple[str, dict]], labels: list[str]) -> str:
    """The refinement's motion time and cost by variant beside the defaults ("refined"),
    tuning and checking apart; the means weigh a variant by the rule a millisecond of
    planning is one of motion (`RefineOptions`)."""
    lines = [
        "| classes | variant | median motion (s) | motion / first plan | mean motion (s) "
        "| refine cost, median (ms) | refine cost, mean (ms) |",
        "|---|---|---|---|---|---|---|",
    ]
    for group in ("tuning", "checking"):
        member = CLASS_GROUPS[group]
        got = [m for c, m in rows if member(c)]
        for key in ["refined", *labels] if got else ():
            ratio = np.mean([m[key] / m["first plan"] for m in got])
            costs = [m["refine cost" if key == "refined" else key + " cost"] for m in got]
            lines.append(
                f"| {group} | {key} | {np.median([m[key] for m in got]):.3f} | {ratio:.4f}"
                f" | {np.mean([m[key] for m in got]):.4f} | {1e3 * np.median(costs):.1f}"
                f" | {1e3 * np.mean(costs):.1f} |"
            )
    return "\n".join(lines)


def variants_of(specs: list[str]) -> dict[str, RefineOptions]:
    """{"field value": RefineOptions(field=value)} for each "field=v1,v2" spec, each value
    converted to the field's type."""
    kinds = {f.name: f.type for f in dataclasses.fields(RefineOptions)}
    out = {}
    for spec in specs:
        field, _, values = spec.partition("=")
        if field not in kinds or not values:
            raise ValueError(f"--vary wants FIELD=V1,V2 with FIELD one of {sorted(kinds)}")
        cast = int if kinds[field] in (int, "int") else float
        for v in values.split(","):
            out[f"{field} {v}"] = RefineOptions(**{field: cast(v)})
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", type=Path)
    p.add_argument("--every", type=int, default=3, help="every N-th problem of each class")
    p.add_argument("--finger", type=float, default=0.065)
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="FIELD=V1,V2",
        help="a RefineOptions field and the values to compare it at (motion and cost); "
        "repeatable, each value beside the defaults",
    )
    p.add_argument(
        "--repair", type=int, default=4, help="iterations of the repair in 'refined, repaired'"
    )
    args = p.parse_args(argv)
    try:
        variants = variants_of(args.vary)
    except (ValueError, PlanningInputError) as exc:
        p.error(str(exc))
    problems = find_problems(args.folders)
    chosen = [
        x
        for k in dict.fromkeys(c for c, _, _ in problems)
        for x in [y for y in problems if y[0] == k][:: max(args.every, 1)]
    ]
    rows = []
    for klass, scene, request in progress(chosen, "levers"):
        try:
            problem = load_problem(scene, request, finger=args.finger)
        except PlanningInputError as exc:  # a rejected request (out-of-limit goal)
            print(f"{klass}/{request.name}: skipped ({exc})", file=sys.stderr)
            continue
        m = measure(problem, variants, args.repair)
        if m is not None:
            rows.append((klass, m))
    print(table(rows))
    if variants:
        print()
        print(variant_table(rows, list(variants)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
