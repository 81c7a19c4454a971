"""Replanning with a warm start after an object near the path moves 5 cm.

    python scripts/bench_replan.py [--runs 5] [--move 0.05]

For each problem (the counter-top requests and the first MotionBenchMaker problem of each
class): plan,
find the scene object that comes closest to the planned motion, move it `--move` m towards
the motion's closest point, then plan the changed problem from scratch and from the
previous result (`plan(..., warm_start=previous)`), side by side in this process (warm:
every plan runs once before it is timed). Prints the median times, their ratio and whether
both replans are certified; the median ratio is over the problems where both are (and,
beside it, over all).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace

import numpy as np

from rkhs_planner import PlanningInputError, load_problem, plan
from rkhs_planner.problem import MBM_DIR, SCENES_DIR
from rkhs_planner.validation import CollisionChecker

CLASSES = "bookshelf_small bookshelf_tall bookshelf_thin box cage table_pick table_under_pick"
MBM = [(cls, 1) for cls in CLASSES.split()]  # each class's first problem


def problems():
    for k in (1, 2, 3):
        folder = SCENES_DIR / "countertop"
        yield (
            f"countertop/{k:02d}",
            load_problem(folder / "scene.yaml", folder / f"request{k:02d}.yaml"),
        )
    for cls, k in MBM:
        folder = MBM_DIR / cls
        yield (
            f"{cls}/{k:04d}",
            load_problem(folder / f"scene{k:04d}.yaml", folder / f"request{k:04d}.yaml"),
        )


def moved_towards_path(problem, result, distance: float):
    """The problem with the object closest to the middle of the planned motion (normalized
    times 0.25 to 0.75, away from the start and goal it must not block) moved `distance` m
    towards the sphere centre of the robot closest to it."""
    checker = CollisionChecker(problem.robot, problem.scene)
    t, Q = result.path()
    Q = Q[(t >= 0.25) & (t <= 0.75)]
    bound = checker.lower_bounds(Q, near=1.0)[:, checker.scene_pairs]
    state, pair = np.unravel_index(np.argmin(bound), bound.shape)
    obj = problem.scene.objects[int(checker.pair_b[pair]) - checker.n_robot]
    centres = problem.robot.sphere_centers(Q[state : state + 1])[0]
    nearest = centres[np.argmin(np.linalg.norm(centres - obj.translation, axis=1))]
    direction = nearest - obj.translation
    direction /= max(np.linalg.norm(direction), 1e-12)
    pose = (obj.translation + distance * direction, _quaternion(obj.rotation))
    return replace(problem, scene=problem.scene.move(obj.name, pose)), obj.name


def _quaternion(R):
    import pinocchio as pin

    return tuple(pin.Quaternion(R).coeffs())


def median_time(fn, runs: int):
    fn()
    times, result = [], None
    for _ in range(runs):
        t = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), result


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--move", type=float, default=0.05, help="m the object moves")
    args = p.parse_args(argv)
    print("| problem | moved | scratch (ms) | warm start (ms) | ratio | both certified |")
    print("|---|---|---|---|---|---|")
    ratios, certified = [], []
    for name, problem in problems():
        first = plan(problem)
        if not first.success:
            print(f"| {name} | - | - | - | - | first plan failed |")
            continue
        changed, moved = moved_towards_path(problem, first, args.move)
        try:
            scratch_t, scratch = median_time(lambda c=changed: plan(c), args.runs)
        except PlanningInputError as exc:  # the moved object blocks the start or goal
            print(f"| {name} | {moved} | - | - | - | {exc} |")
            continue
        warm_t, warm = median_time(lambda c=changed, f=first: plan(c, warm_start=f), args.runs)
        both = scratch.success and warm.success
        ratios.append(warm_t / scratch_t)
        certified += [warm_t / scratch_t] if both else []
        print(
            f"| {name} | {moved} | {scratch_t * 1e3:.1f} | {warm_t * 1e3:.1f} | "
            f"{warm_t / scratch_t:.2f} | {'yes' if both else 'no'} |"
        )
    print(
        f"\nmedian ratio warm / scratch, both certified: {np.median(certified):.2f} "
        f"({len(certified)} problems; all {len(ratios)}: {np.median(ratios):.2f}; warm process)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
