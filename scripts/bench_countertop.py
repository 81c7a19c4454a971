"""Benchmark the RKHS planner on the counter-top problems and print the tables.

    python scripts/bench_countertop.py [--runs 5]

Per problem: median planning time over the runs (all runs side by side in this one
process), iterations, minimum clearance, smoothness (the waypoint-space acceleration norm),
and how many states of the straight line collide. Then one plan's time broken down by
phase, and the time per iteration against what pinocchio's and coal's calls alone take
for the same samples (forward kinematics of every sample, coal distances for the same
candidate sphere-object pairs, joint Jacobians at the max points), each run measured
beside those calls; medians over the runs.
"""

from __future__ import annotations

import argparse
import statistics
import time

import coal
import numpy as np
import pinocchio as pin

from rkhs_planner import PlannerOptions, load_problem, plan
from rkhs_planner.problem import SCENES_DIR
from rkhs_planner.progress import progress
from rkhs_planner.trajectory import KernelTrajectory
from rkhs_planner.validation import CollisionChecker


def straight_line_collisions(problem) -> tuple[int, int]:
    checker = CollisionChecker(problem.robot, problem.scene)
    line = KernelTrajectory.straight(problem.start, problem.goal, None)
    _, Q = checker.dense_grid(line)
    return sum(not checker.state_is_free(q)[0] for q in Q), len(Q)


def raw_calls(problem, trajectories, options: PlannerOptions):
    """What pinocchio's and coal's calls alone are timed on, prepared once per problem.

    For each trajectory the optimizer evaluated: pinocchio forward kinematics at every
    sample, a coal distance query for every sphere-object pair within the margin of the
    object's bounding box (a superset of what the planner queries), and pinocchio joint
    Jacobians at N_x samples.
    """
    robot, scene = problem.robot, problem.scene
    travel = np.abs(problem.goal - problem.start).max()
    n = max(options.min_samples, int(np.ceil(travel / options.sample_step)))
    t = (np.arange(n) + 0.5) / n
    r = robot.spheres.radius
    work = []
    for traj in trajectories:
        Q = robot.full_configuration(traj(t))
        C = robot.sphere_centers(Q[:, : robot.dof])
        bound = scene.box_distances(C) - r[:, None]
        work.append((Q, C, list(zip(*np.nonzero(bound < options.margin), strict=True))))
    return work


def raw_call_time(problem, work, options: PlannerOptions) -> float:
    """Seconds that pinocchio's and coal's calls alone take for `raw_calls`' work."""
    robot, scene = problem.robot, problem.scene
    data = robot.create_data()
    spheres = [coal.Sphere(float(x)) for x in robot.spheres.radius]
    tfs = [obj.transform for obj in scene.objects]
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    probe = coal.Transform3s()
    start = time.perf_counter()
    for Q, C, pairs in work:
        for q in Q:
            pin.forwardKinematics(robot.model, data.data, q)
        for s, m, o in pairs:
            probe.setTranslation(C[s, m])
            res.clear()
            coal.distance(spheres[m], probe, scene.objects[o].geometry, tfs[o], req, res)
        for q in Q[: options.n_sections]:
            pin.computeJointJacobians(robot.model, data.data, q)
    return time.perf_counter() - start


def recorded_plan(problem, options):
    """Plan once, keeping every trajectory the optimizer evaluated."""
    seen = [KernelTrajectory.straight(problem.start, problem.goal, None)]
    result = plan(
        problem, options, method="single", callback=lambda it, traj, info: seen.append(traj)
    )
    return result, seen[: result.nit]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    options = PlannerOptions()
    paths = sorted((SCENES_DIR / "countertop").glob("request*.yaml"))
    problems = [load_problem(request=p) for p in paths]
    work = {p.name: raw_calls(p, recorded_plan(p, options)[1], options) for p in problems}
    loop = ("kinematics", "distance", "jacobian", "update")
    runs = {p.name: [] for p in problems}
    ratios = {p.name: [] for p in problems}  # each run beside the raw calls for its problem
    for _, problem in progress([(r, p) for r in range(args.runs) for p in problems], "planning"):
        r = plan(problem, options, method="single")
        runs[problem.name].append(r)
        per_it = sum(r.timings.get(k, 0.0) for k in loop) / max(r.nit, 1)
        raw = raw_call_time(problem, work[problem.name], options) / len(work[problem.name])
        ratios[problem.name].append((per_it, raw))

    print(f"\n## Counter-top problems (median of {args.runs} runs)\n")
    print(
        "| problem | status | iterations | planning time (ms) | min clearance (mm) "
        "| smoothness | support | straight line: colliding states |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for problem in problems:
        rs = runs[problem.name]
        hit, total = straight_line_collisions(problem)
        r = rs[0]
        ok = sum(x.success for x in rs)
        print(
            f"| {problem.name} | {ok}/{len(rs)} success | {r.nit} "
            f"| {1e3 * statistics.median(x.planning_time for x in rs):.1f} "
            f"| {1e3 * r.min_clearance:.1f} | {r.final_smoothness():.2f} "
            f"| {r.trajectory.support_size} | {hit} of {total} |"
        )

    print("\n## Where one plan's time goes (median run, ms)\n")
    phases = ["setup", "kinematics", "distance", "jacobian", "update", "validation"]
    print("| problem | " + " | ".join(phases) + " | total |")
    print("|---" * (len(phases) + 2) + "|")
    for problem in problems:
        rs = sorted(runs[problem.name], key=lambda x: x.planning_time)
        r = rs[len(rs) // 2]
        cells = " | ".join(f"{1e3 * r.timings.get(k, 0.0):.1f}" for k in phases)
        print(f"| {problem.name} | {cells} | {1e3 * r.planning_time:.1f} |")

    print("\n## Time per iteration against pinocchio and coal alone (ms, medians of the runs)\n")
    print("| problem | iterations | per iteration | pinocchio + coal calls alone | ratio |")
    print("|---|---|---|---|---|")
    for problem in problems:
        pairs = ratios[problem.name]
        per_it = statistics.median(a for a, _ in pairs)
        raw = statistics.median(b for _, b in pairs)
        ratio = statistics.median(a / b for a, b in pairs)
        print(
            f"| {problem.name} | {runs[problem.name][0].nit} | {1e3 * per_it:.2f} "
            f"| {1e3 * raw:.2f} | {ratio:.2f} |"
        )


if __name__ == "__main__":
    main()
