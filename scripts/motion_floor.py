"""How far the planned motion times are above the straight line's, which ignores obstacles.

    python scripts/motion_floor.py docs/mbm/records.csv [--every 14]

For every `--every`-th successful rkhs record of a sweep: the straight joint-space line from
start to goal timed by the same parameterization (TOPP-RA under velocity and acceleration,
then smoothed within the jerk limits), beside the plan's own motion time. A floor for what
any path refinement can give under this timing; and beside it the floor of every path,
each joint alone going rest to rest at its own velocity and acceleration limits (jerk
aside, which only adds): no motion between the same start and goal is faster.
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


def joint_floor(displacement: np.ndarray, velocity_limit: np.ndarray) -> float:
    """Seconds the slowest joint needs alone, rest to rest over its displacement at its
    velocity and acceleration limits: 2 sqrt(d / a) if it never reaches v, else d/v + v/a."""
    d, v, a = np.abs(displacement), np.asarray(velocity_limit), PANDA_ACCELERATION_LIMIT
    return float(np.max(np.where(d <= v**2 / a, 2.0 * np.sqrt(d / a), d / v + v / a)))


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
    floor, planned, joints = [], [], []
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
        joints.append(joint_floor(problem.goal - problem.start, problem.robot.velocity_limit))
    ratio = np.array(planned) / np.array(floor)
    for klass in sorted({r["problem_class"] for r in rows}):
        mine = [k for k, r in enumerate(rows) if r["problem_class"] == klass]
        print(
            f"{klass}: straight line median {np.median(np.array(floor)[mine]):.3f} s, "
            f"joints alone {np.median(np.array(joints)[mine]):.3f} s, "
            f"planned {np.median(np.array(planned)[mine]):.3f} s"
        )
    print(
        f"{len(rows)} problems: straight line median {np.median(floor):.3f} s, joints alone "
        f"{np.median(joints):.3f} s, planned median {np.median(planned):.3f} s, "
        f"planned / line median {np.median(ratio):.3f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
