"""Experiment 4: CHOMP against the Gaussian RBF with one max point on the Panda's
counter-top problem, after 10 and 25 iterations."""

from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from ..api import load_problem
from ..optimizer import PlannerOptions, chomp_options
from ..progress import Progress
from ..trajectory import KernelTrajectory
from ..validation import CollisionChecker
from ..visualize import frame_positions
from .figures import save
from .measure import deepest_penetration, measure
from .scale import Scale
from .tables import Row, write_outputs

UNTIL_CLEAR = 200  # iterations at most of the diagnostic runs until collision-free
TCP = "panda_hand_tcp"


def box_edges(obj) -> list[np.ndarray]:
    """The 12 edges of an object's bounding box in the world, as (2, 3) segments."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    corners = (signs * obj.half_extents) @ obj.rotation.T + obj.translation
    return [
        corners[[i, j]]
        for i in range(8)
        for j in range(i + 1, 8)
        if np.count_nonzero(signs[i] != signs[j]) == 1
    ]


def countertop_configs(iterations: int) -> dict[str, tuple[str, str, PlannerOptions]]:
    """(label, colour, options) of CHOMP with the paper's lambda = 200 in CHOMP's units and
    of the Gaussian RBF with one max point, lambda = 20, beta = 0.5."""
    fixed = dict(max_iterations=iterations, stop_when_clear=False)
    rkhs = PlannerOptions(n_sections=1, step=20.0, beta=0.5, **fixed)
    return {
        "chomp": ("CHOMP, waypoints (eta = 200)", "C0", chomp_options(eta=200.0, **fixed)),
        "rkhs": ("Gaussian RBF, 1 max point (lambda = 20, beta = 0.5)", "C1", rkhs),
    }


def _plot(path: Path, scene, iterations, res: dict, line_tcp: np.ndarray) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7 * len(iterations), 6.5))
    for i, n in enumerate(iterations):
        ax = fig.add_subplot(1, len(iterations), i + 1, projection="3d")
        for obj in scene.objects:
            for edge in box_edges(obj):
                ax.plot(*edge.T, color="0.65", lw=0.7)
        ax.plot(*line_tcp.T, "--", color="0.3", lw=1, label="straight line")
        for key, (label, colour, _) in countertop_configs(n).items():
            r = res[key, n]
            verdict = "collision-free" if r["ok"] else "collides"
            ax.plot(*r["tcp"].T, color=colour, lw=2, label=f"{label}: {verdict}")
        ax.scatter(*line_tcp[[0, -1]].T, color="k", s=15)
        pts = np.concatenate([line_tcp] + [res[k, n]["tcp"] for k in ("chomp", "rkhs")])
        centre, half = pts.mean(0), 0.6 * np.ptp(pts, axis=0).max()
        ax.set(xlim=(centre[0] - half, centre[0] + half), ylim=(centre[1] - half, centre[1] + half))
        ax.set(zlim=(centre[2] - half, centre[2] + half), xlabel="x (m)", ylabel="y (m)")
        ax.set(zlabel="z (m)", title=f"after {n} iterations")
        ax.legend(fontsize="small", loc="upper left")
    fig.suptitle(f"Panda counter-top problem: end-effector ({TCP}) traces")
    save(fig, path, 100)


def experiment_countertop(out: Path, scale: Scale, seed: int) -> str:
    """Run experiment 4 and write countertop.png, .md and .json into `out` (`seed` is
    unused: the problem is fixed)."""
    problem = load_problem()
    robot, scene = problem.robot, problem.scene
    checker = CollisionChecker(robot, scene)
    iterations = scale.countertop_iterations
    bar = Progress(2 * len(iterations) + 3, "countertop")
    res = {}
    for n in iterations:
        for key, (_, _, options) in countertop_configs(n).items():
            r = measure(problem, options, record=False)
            report = checker.check(r.trajectory)
            res[key, n] = {
                "ok": report.ok,
                "reason": report.reason,
                "obstacle": r.final_obstacle,
                "smoothness": r.final_smoothness,
                "tcp": frame_positions(robot, r.trajectory.sample(200)[1], TCP),
            }
            bar.step()
    # diagnostics for the explanations: each method run until collision-free
    until = {}
    for key, (_, _, options) in countertop_configs(iterations[0]).items():
        options = replace(options, max_iterations=UNTIL_CLEAR, stop_when_clear=True)
        until[key] = measure(problem, options, record=False)
        bar.step()
    literal_options = chomp_options(step=200.0, max_iterations=iterations[0], stop_when_clear=False)
    literal = measure(problem, literal_options, record=False)
    literal_ok = checker.check(literal.trajectory).ok
    bar.step()
    line_tcp = frame_positions(robot, np.linspace(problem.start, problem.goal, 200), TCP)
    line = KernelTrajectory.straight(problem.start, problem.goal, None)
    depth = deepest_penetration(problem, line)
    _plot(out / "countertop.png", scene, iterations, res, line_tcp)

    first, last = iterations[0], iterations[-1]
    paper = {("chomp", first): False, ("rkhs", first): True}
    paper.update({("chomp", last): True, ("rkhs", last): True})
    why = {
        "chomp": "Our counter-top scene and request are not the paper's (it publishes "
        f"neither); on ours CHOMP with eta = 200 clears the scene after {until['chomp'].nit} "
        "iterations, with a far less smooth path (see the last row).",
        "rkhs": "One max point per iteration moves one support point by (J^T grad c) / 20; "
        f"on our problem the straight line's spheres reach {100 * depth:.0f} cm into the "
        "scene, the single max point wanders along the path, and clearing every collision "
        f"takes {until['rkhs'].iterations_text()} iterations (run with stop_when_clear).",
    }
    rows = []
    for n in iterations:
        for key, (label, _, _) in countertop_configs(n).items():
            r, expected = res[key, n], paper.get((key, n))
            ours = "yes" if r["ok"] else f"no: {r['reason']}"
            rows.append(
                Row(
                    f"{label}, {n} iterations: collision-free",
                    "—" if expected is None else ("yes" if expected else "no (hits the counter)"),
                    f"{ours}; smoothness {r['smoothness']:.2f}, integral cost {r['obstacle']:.4f}",
                    None if expected is None else expected == r["ok"],
                    why[key],
                )
            )
    smoother = res["rkhs", last]["smoothness"] < res["chomp", last]["smoothness"]
    rows.append(
        Row(
            f"RKHS path smoother than CHOMP's after {last} iterations",
            "yes (CHOMP's 'still not very smooth')",
            f"{'yes' if smoother else 'no'} ({res['rkhs', last]['smoothness']:.2f} vs "
            f"{res['chomp', last]['smoothness']:.2f})",
            bool(smoother),
        )
    )
    intro = """
The default counter-top problem (`rkhs_planner.load_problem()`: scenes/countertop,
request01), Panda with fingers at 0.04 m. Both run exactly N iterations
(`stop_when_clear=False`), then `CollisionChecker(robot, scene).check` decides. CHOMP:
`chomp_options(eta=200)`, the paper's lambda = 200 in CHOMP's own units (chomp_options maps
it to the RKHS step eta dt^2); RKHS: `PlannerOptions(n_sections=1, step=20, beta=0.5)` as
in the paper. Smoothness = `waypoint_smoothness`, integral cost = `path_cost`.
"""
    notes = f"""
`chomp_options(step=200)` read literally (lambda = 200 in the RKHS normalization, eta =
200 (n + 1)^2 = 2.0e6 in CHOMP units) barely moves the straight line: after {first}
iterations it is {"collision-free" if literal_ok else "still in collision"}, smoothness
{literal.final_smoothness:.2g}. Iterations until collision-free (stop_when_clear, at most
{UNTIL_CLEAR}): CHOMP eta = 200: {until["chomp"].iterations_text()}; RKHS:
{until["rkhs"].iterations_text()}.
"""
    data = {
        "results": {f"{k}_{n}": v for (k, n), v in res.items()},
        "options": {
            f"{k}_{n}": asdict(c[2]) for n in iterations for k, c in countertop_configs(n).items()
        },
        "until_collision_free": {k: {"iterations": r.nit, "ok": r.ok} for k, r in until.items()},
        "straight_line_tcp": line_tcp,
    }
    title = "4. 7-DOF Panda on the counter-top problem"
    return write_outputs(out, "countertop", title, intro, rows, notes, data)
