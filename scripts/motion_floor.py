"""How far the planned motion times are above the straight line's, which ignores obstacles.

    python scripts/motion_floor.py docs/mbm/records.csv [--every 14]

For every `--every`-th successful rkhs record of a sweep: the straight joint-space line from
start to goal timed by the same parameterization (TOPP-RA under velocity and acceleration,
then smoothed within the jerk limits), beside the plan's own motion time. A floor for what
any path refinement can give under this timing.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from rkhs_planner import PlannerOptions, load_problem
from rkhs_planner.optimizer import make_kernel
from rkhs_planner.problem import MBM_DIR
from rkhs_planner.timing import PANDA_ACCELERATION_LIMIT, PANDA_JERK_LIMIT, time_parameterize
from rkhs_planner.trajectory import KernelTrajectory


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("records", type=Path)
    p.add_argument("--every", type=int, default=14)
    args = p.parse_args(argv)
    rows = [
        r
        for r in csv.DictReader(args.records.open())
        if r["planner"] == "rkhs" and r["status"] == "success"
    ][:: max(args.every, 1)]
    floor, planned = [], []
    for r in rows:
        folder, n = MBM_DIR / r["problem_class"], r["problem"].removeprefix("request")
        problem = load_problem(folder / f"scene{n}.yaml", folder / f"request{n}.yaml")
        line = KernelTrajectory.straight(
            problem.start, problem.goal, make_kernel(problem, PlannerOptions())
        )
        timed = time_parameterize(
            line, problem.robot.velocity_limit, PANDA_ACCELERATION_LIMIT, PANDA_JERK_LIMIT
        )
        floor.append(timed.duration)
        planned.append(float(r["motion_time_s"]))
    ratio = np.array(planned) / np.array(floor)
    for klass in sorted({r["problem_class"] for r in rows}):
        mine = [k for k, r in enumerate(rows) if r["problem_class"] == klass]
        print(
            f"{klass}: straight line median {np.median(np.array(floor)[mine]):.3f} s, "
            f"planned {np.median(np.array(planned)[mine]):.3f} s"
        )
    print(
        f"{len(rows)} problems: straight line median {np.median(floor):.3f} s, planned "
        f"median {np.median(planned):.3f} s, planned / line median {np.median(ratio):.3f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
