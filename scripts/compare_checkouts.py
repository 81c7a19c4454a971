#!/usr/bin/env python3
"""Two checkouts of the planner side by side on the same problems, one warm process each.

    git worktree add BEFORE <commit>
    python scripts/compare_checkouts.py BEFORE . scenes/mbm_panda --every 3

Each checkout plans in its own long-lived worker process (warmed up once, as a sweep's
worker is), and the two take turns problem by problem, alternating which goes first, so
the machine's drift reaches both alike. Each plan is the benchmark's rkhs record
(`benchmark.run_task`: the multi-start with its last resorts, the refinement, the certified
timing). Prints, for the tuning classes, the checking classes and all: successes, median
and 95th-percentile planning time, the sum, the median motion time, the median of the
per-problem time ratios (second / first), how many plans kept their motion time to
1e-9 s, and the median time ratio of those alone (problems whose request is rejected are
left out); then every problem whose motion time changed. The last is a control where a
change leaves most plans as they were: two warm processes can differ by a few percent for
the whole run (each settles on a core of its own, and the cores of this shared machine
are not equally fast: 0.956 to 1.006 on unchanged plans, in five runs of one day).
`--every N` takes every Nth problem of each class; `--records CSV --min-seeds K` only those
a sweep's records show needed K seeds or more (the problems a change to the last resorts
can reach).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from rkhs_planner.benchmark import CLASS_GROUPS, find_problems
from rkhs_planner.errors import PlanningInputError
from rkhs_planner.progress import progress

WORKER = """
import json, sys, warnings
warnings.simplefilter("ignore")
from rkhs_planner.benchmark import run_task, warm_up
warm_up(FINGER)
print("ready", flush=True)
for line in sys.stdin:
    klass, scene, request = json.loads(line)
    r = run_task((klass, scene, request, "rkhs", FINGER, {}))
    print(json.dumps(dict(status=r.status, time=r.planning_time_s, motion=r.motion_time_s,
                          seed=r.seed)), flush=True)
"""


class Worker:
    """One checkout's planner in a warm process of its own, fed one problem at a time."""

    def __init__(self, root: Path, finger: float):
        env = dict(os.environ, PYTHONPATH=str(root.resolve()))
        code = WORKER.replace("FINGER", repr(finger))
        self.process = subprocess.Popen(
            [sys.executable, "-c", code], cwd=root, env=env, text=True,
            stdin=subprocess.PIPE, stdout=subprocess.PIPE,
        )  # fmt: skip
        if self.process.stdout.readline().strip() != "ready":
            raise RuntimeError(f"the worker of {root} did not start")

    def plan(self, task: tuple[str, Path, Path]) -> dict:
        """The record of one (class, scene, request)."""
        klass, scene, request = task
        self.process.stdin.write(json.dumps([klass, str(scene), str(request)]) + "\n")
        self.process.stdin.flush()
        return json.loads(self.process.stdout.readline())

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait()


def chosen(folder: Path, every: int, records: Path | None, min_seeds: int) -> list:
    """Every `every`-th problem of each class, restricted by a sweep's records if given."""
    problems = find_problems([folder])
    if records is not None:
        rows = csv.DictReader(records.open())
        keep = {
            (r["problem_class"], r["problem"])
            for r in rows
            if r["planner"] == "rkhs" and r["status"] == "success" and int(r["seeds"]) >= min_seeds
        }
        problems = [p for p in problems if (p[0], p[2].stem) in keep]
    out, seen = [], {}
    for p in problems:
        seen[p[0]] = seen.get(p[0], -1) + 1
        if seen[p[0]] % every == 0:
            out.append(p)
    return out


def summary(pairs: list, names: tuple[str, str]) -> str:
    """The table of both checkouts by group of classes."""
    lines = [
        "| classes | checkout | success | median (ms) | p95 (ms) | sum (s) | median motion (s) "
        "| time ratio, median | same motion | its time ratio |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for group, member in CLASS_GROUPS.items():
        mine = [
            (a, b)
            for klass, a, b in pairs
            if member(klass) and "rejected" not in (a["status"], b["status"])
        ]
        if not mine:
            continue
        ratio = np.median([b["time"] / a["time"] for a, b in mine])
        kept = [b["time"] / a["time"] for a, b in mine if abs(a["motion"] - b["motion"]) <= 1e-9]
        same = len(kept)
        control = f"{np.median(kept):.3f}" if kept else "-"
        for k, name in enumerate(names):
            recs = [pair[k] for pair in mine]
            t = np.array([r["time"] for r in recs]) * 1e3
            ok = [r for r in recs if r["status"] == "success"]
            motion = np.median([r["motion"] for r in ok]) if ok else float("nan")
            extra = f"{ratio:.3f} | {same}/{len(mine)} | {control}" if k else " | | "
            lines.append(
                f"| {group} | {name} | {len(ok)}/{len(recs)} | {np.median(t):.1f} "
                f"| {np.percentile(t, 95):.0f} | {t.sum() / 1e3:.1f} | {motion:.3f} | {extra} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("first", type=Path, help="checkout compared against (its root folder)")
    p.add_argument("second", type=Path, help="checkout compared (its root folder)")
    p.add_argument("folder", type=Path, help="folder of problem classes")
    p.add_argument("--every", type=int, default=1, help="every Nth problem of each class")
    p.add_argument("--records", type=Path, help="a sweep's records.csv to choose from")
    p.add_argument("--min-seeds", type=int, default=1, help="with --records: seeds tried")
    p.add_argument("--finger", type=float, default=0.065, help="finger opening (MBM: 0.065)")
    p.add_argument("--out", type=Path, help="write every pair of records here (JSON)")
    args = p.parse_args(argv)
    if args.every < 1:
        p.error("--every must be at least 1")
    try:
        tasks = chosen(args.folder, args.every, args.records, args.min_seeds)
    except (PlanningInputError, OSError, KeyError, ValueError) as exc:
        print(f"compare_checkouts: {exc}", file=sys.stderr)
        return 2
    if not tasks:
        print("compare_checkouts: no problem chosen", file=sys.stderr)
        return 2
    workers = (Worker(args.first, args.finger), Worker(args.second, args.finger))
    pairs = []
    for n, task in enumerate(progress(tasks, "pairs")):
        order = (0, 1) if n % 2 == 0 else (1, 0)
        got = {k: workers[k].plan(task) for k in order}
        pairs.append((task[0], got[0], got[1], task[2].stem))
    for w in workers:
        w.close()
    names = (str(args.first), str(args.second))
    print(summary([(k, a, b) for k, a, b, _ in pairs], names))
    changed = [x for x in pairs if not abs(x[1]["motion"] - x[2]["motion"]) <= 1e-9]
    changed = [x for x in changed if "rejected" not in (x[1]["status"], x[2]["status"])]
    if changed:
        print("\nmotion time changed (s): class/problem, first -> second (seeds that won)")
        for klass, a, b, name in changed:
            before, after = f"{a['motion']:.4f} ({a['seed']})", f"{b['motion']:.4f} ({b['seed']})"
            print(f"- {klass}/{name}: {before} -> {after}")
    if args.out:
        args.out.write_text(json.dumps([{"class": k, "problem": s, "first": a, "second": b}
                                        for k, a, b, s in pairs]))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
