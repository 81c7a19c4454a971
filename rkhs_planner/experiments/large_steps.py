"""Experiment 2: RKHS steps against waypoint steps: the point robot's maze (iterations to a
collision-free path, a step sweep, one-step profiles) and 5 large steps on the random arm
scenes, at equal lambda and at equal progress per iteration."""

from __future__ import annotations

import sys
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
from matplotlib.ticker import NullFormatter, ScalarFormatter

from ..optimizer import PlannerOptions
from ..planar import MAZE_GOAL, MAZE_START, draw
from .figures import figure, save
from .kernels import COMPARED, COMPARISONS
from .measure import (
    KERNELS,
    LARGE_STEP,
    SMALL_STEP,
    Outcome,
    arm_problem,
    deepest_penetration,
    equal_progress,
    final_scores,
    gather,
    maze_problem,
    measure,
    parallel_map,
    progress_ratio,
)
from .scale import Scale
from .stats import direction_note, paired_t
from .tables import (
    NO_STEP_NOTE,
    Claim,
    Row,
    claims_summary,
    describe_seeds,
    scene_seeds,
    write_outputs,
)

DIAGNOSTIC_BETA = 0.05  # only for explaining a disagreement, never in a table row
ARM_KEYS = ("gaussian", "waypoints", "waypoints_equal")
KINKS = (
    "On 100 samples the waypoint path's kinks cost less than Gaussian bumps of the same reach "
    "(see the unit-height sections of experiment 1)."
)


def arm_claims(five: int) -> dict[str, Claim]:
    """The paper's two t-tests of this section, in the directions its text states."""
    return {
        "obstacle": Claim(
            f"Arm scenes, {five} steps: obstacle cost Gaussian − waypoints",
            "t(99) = 5.32, p < .0001 (Gaussian lower)",
            -1, 1e-4, 4,
        ),
        "smoothness": Claim(
            f"Arm scenes, {five} steps: smoothness Gaussian − waypoints",
            "t(99) = 8.86, p < .0001 (Gaussian higher)",
            +1, 1e-4, 2, "Gaussian smoothness cost higher (arm, 5 steps)",
        ),
    }  # fmt: skip


def maze_options(kernel: str, step: float, scale: Scale, **changes) -> PlannerOptions:
    """The maze runs: 5 max points (the paper's 5 kernel evaluation points)."""
    settings = dict(step=step, n_sections=5, max_iterations=scale.maze_max_iterations)
    settings.update(changes)
    return KERNELS[kernel].options(**settings)


def arm_large_options(kernel: str, scale: Scale) -> PlannerOptions:
    """5 large steps of a kernel on a random arm scene, 4 max points."""
    return KERNELS[kernel].options(
        step=LARGE_STEP,
        n_sections=scale.n_max_points,
        max_iterations=scale.large_iterations,
        stop_when_clear=False,
    )


def diagnostic(options: PlannerOptions) -> PlannerOptions:
    """The same run with a ten times weaker norm penalty (explanations only)."""
    return replace(options, beta=options.beta * DIAGNOSTIC_BETA / PlannerOptions().beta)


def _sweep_task(args) -> tuple[str, float, int, bool]:
    kernel, step, scale = args
    r = measure(maze_problem(), maze_options(kernel, step, scale), record=False)
    return kernel, step, r.nit, r.ok


def _arm_large_task(args) -> dict:
    seed, scale = args
    problem = arm_problem(seed)
    out = final_scores(problem, {k: arm_large_options(k, scale) for k in ARM_KEYS[:2]})
    ratio = progress_ratio(out["waypoints"].first_move, out["gaussian"].first_move)
    scaled = equal_progress(arm_large_options("waypoints", scale), ratio)
    out["waypoints_equal"] = final_scores(problem, {"waypoints_equal": scaled})["waypoints_equal"]
    out["ratio"] = ratio
    return out


def experiment_large_steps(out: Path, scale: Scale, seed: int) -> str:
    """Run experiment 2 and write large_steps.png, .md and .json into `out`."""
    problem = maze_problem()
    one_step = dict(max_iterations=1, stop_when_clear=False)
    first = {k: maze_options(k, LARGE_STEP, scale, **one_step) for k in COMPARED}
    one = {k: measure(problem, o, keep=(1,)) for k, o in first.items()}
    ratio = {k: progress_ratio(one[k].first_move, one["gaussian"].first_move) for k in COMPARED}
    one_equal = {
        k: measure(problem, equal_progress(o, ratio[k]), keep=(1,)) for k, o in first.items()
    }
    equal = equal_progress(maze_options("waypoints", LARGE_STEP, scale), ratio["waypoints"])
    configs = {
        key: (label, colour, maze_options(kernel, step, scale))
        for key, label, colour, kernel, step in (
            ("gaussian_large", "Gaussian RBF, large steps", "C1", "gaussian", LARGE_STEP),
            ("waypoints_large", "Waypoints, large steps", "C0", "waypoints", LARGE_STEP),
            ("waypoints_small", "Waypoints, small steps", "C2", "waypoints", SMALL_STEP),
        )
    }
    configs["waypoints_equal"] = ("Waypoints, equal progress", "C3", equal)
    every = range(scale.maze_max_iterations + 1)
    runs = {key: measure(problem, o, keep=every) for key, (_, _, o) in configs.items()}
    weak = {
        key: measure(problem, diagnostic(o), record=False) for key, (_, _, o) in configs.items()
    }
    stuck = {key: deepest_penetration(problem, r.trajectory) for key, r in runs.items()}
    sweep_tasks = [(k, s, scale) for k in ("gaussian", "waypoints") for s in scale.step_sweep]
    sweep = parallel_map(_sweep_task, sweep_tasks, scale.workers, "large_steps: step sweep")
    seeds = scene_seeds(seed, scale.n_scenes)
    print(f"large_steps: arm scenes {describe_seeds(seeds)}", file=sys.stderr)
    arm_tasks = [(s, scale) for s in seeds]
    arm = parallel_map(_arm_large_task, arm_tasks, scale.workers, "large_steps: arm")
    arm_obs, arm_smo, arm_ok = gather(arm, ARM_KEYS)
    arm_ratio = np.array([r["ratio"] for r in arm])
    arm_no_step = sum(r["no_step"] for r in arm)
    arm_tests = {
        which: {
            "obstacle": paired_t(arm_obs["gaussian"], arm_obs[w]),
            "smoothness": paired_t(arm_smo["gaussian"], arm_smo[w]),
        }
        for which, w in (("equal_lambda", "waypoints"), ("equal_progress", "waypoints_equal"))
    }
    five = scale.large_iterations
    _plot(out / "large_steps.png", problem, configs, runs, sweep, one, one_equal, ratio, scale)

    g, wl, ws, we = (runs[k] for k in configs)

    def within2(r: Outcome, paper: int) -> bool:
        return r.ok and paper / 2 <= r.nit <= 2 * paper

    def beta_note(key: str) -> str:
        w, beta = weak[key], configs[key][2].beta
        return (
            f"With beta = {beta:.3g} the update's fixed point f = K g / beta (independent of "
            f"lambda) still penetrates by {100 * stuck[key]:.1f} cm; the same run with beta = "
            f"{diagnostic(configs[key][2]).beta:.3g} (diagnostic only) ends after "
            f"{w.iterations_text()} iterations."
        )

    def after(r: Outcome, it: int) -> float:
        return r.smoothness[min(it, len(r.smoothness) - 1)]

    g5, wl5, we5 = after(g, five), after(wl, five), after(we, five)
    g1, we1 = one_equal["gaussian"].final_smoothness, one_equal["waypoints"].final_smoothness
    faster = g.ok and (not ws.ok or g.nit < ws.nit)
    r_w = ratio["waypoints"]
    rows = [
        Row(
            "Maze, Gaussian RBF large steps: iterations to collision-free",
            "5",
            g.iterations_text(),
            within2(g, 5),
            beta_note("gaussian_large"),
        ),
        Row(
            "Maze, waypoints small steps: iterations to collision-free",
            "28",
            ws.iterations_text(),
            within2(ws, 28),
            beta_note("waypoints_small"),
        ),
        Row(
            "Maze, waypoints large steps: iterations to collision-free",
            "not given (oscillates, breaks smoothness)",
            wl.iterations_text(),
            None,
            beta_note("waypoints_large") if not wl.ok else "",
        ),
        Row(
            f"Maze, waypoints at equal progress (lambda = {equal.step:.3g}, beta = "
            f"{equal.beta:.3g}): iterations to collision-free",
            "not given",
            we.iterations_text(),
            None,
            beta_note("waypoints_equal") if not we.ok else "",
        ),
        Row(
            "Maze, Gaussian large steps faster than waypoints small steps",
            "yes (5 vs 28)",
            f"{'yes' if faster else 'no'} ({g.iterations_text()} vs {ws.iterations_text()})",
            faster,
        ),
        Row(
            f"Maze, smoothness after {five} large steps, waypoints vs Gaussian",
            "waypoints break smoothness",
            f"{wl5:.2f} vs {g5:.2f}",
            bool(wl5 > g5),
            f"At lambda = {LARGE_STEP:g} a waypoint step moves the path {1 / r_w:.1f} times "
            "less than a Gaussian one (see the one-step profiles), so it bends less; its kinks "
            "at the max points (the waypoint path is only C^0) are what the paper calls broken "
            "smoothness, and the acceleration norm on 100 samples weighs them less than the "
            "Gaussian's larger bumps.",
        ),
        Row(
            f"Maze, smoothness after {five} steps at equal progress, waypoints vs Gaussian",
            "waypoints break smoothness",
            f"{we5:.2f} vs {g5:.2f}",
            bool(we5 > g5),
            KINKS,
        ),
        Row(
            "Maze, smoothness after 1 step of equal reach, waypoints vs Gaussian",
            "Gaussian smoother even after one iteration",
            f"{we1:.2f} vs {g1:.2f}",
            bool(we1 > g1),
            KINKS,
        ),
    ]
    at_progress = [
        ("waypoints break smoothness (maze, 5 steps)", rows[-2]),
        ("Gaussian smoother after one step (maze)", rows[-1]),
    ]
    g_smo, w_smo = arm_tests["equal_lambda"]["smoothness"], arm_tests["equal_progress"]
    arm_why = {
        "obstacle": f"At equal reach the waypoints clear as many scenes "
        f"({arm_ok['waypoints_equal']} vs {arm_ok['gaussian']}/{len(seeds)}): the Gaussian's "
        "lower cost at equal lambda came from its larger steps.",
        "smoothness": direction_note(w_smo["smoothness"], +1) + " The gap at equal lambda "
        f"({g_smo['mean_a']:.2f} vs {g_smo['mean_b']:.2f}) was the step size.",
    }
    for which, tag in COMPARISONS.items():
        for key, claim in arm_claims(five).items():
            why = arm_why[key] if which == "equal_progress" else ""
            rows.append(claim.row(arm_tests[which][key], tag, why))
            if which == "equal_progress":
                at_progress.append((claim.smoothness, rows[-1]))
    intro = f"""
Point robot (`point_robot()`: a disc of radius 0.03 m on x and y prismatic joints) in
`maze_scene()`, start {MAZE_START.tolist()}, goal {MAZE_GOAL.tolist()}: two blocks from
opposite walls force an S. 5 max points per iteration (the paper's 5 kernel evaluation
points), beta = 0.5, stop at the first trajectory that passes the dense check, at most
{scale.maze_max_iterations} iterations. Large step: lambda = {LARGE_STEP:g} (the planner's
default); small step: lambda = {SMALL_STEP:g} (four times smaller), fixed before the runs.
Equal progress (as in experiment 1): lambda and beta multiplied by the kernel's first-step
reach over the Gaussian's at lambda = {LARGE_STEP:g} in the maze (waypoints: r =
{r_w:.3f}). Count rows agree when ours is within a factor of 2 of the paper's. The paper's
t values in this section are both positive although one cost is lower and one higher, so
we test the directions its text states, t = Gaussian − waypoints, on the random arm scenes
({describe_seeds(seeds)}; {scale.n_max_points} max points, {five} iterations, lambda =
{LARGE_STEP:g} for both, or the waypoints at equal progress with r per scene; the paper
does not say which problems its t(99) come from).
"""
    sweep_text = "; ".join(
        f"{KERNELS[k].label} lambda {s:g}: {nit if ok else 'x'}" for k, s, nit, ok in sweep
    )
    weak_text = ", ".join(f"{configs[key][0]} {r.iterations_text()}" for key, r in weak.items())
    notes = f"""
Step sweep (iterations to collision-free; x = not within {scale.maze_max_iterations}):
{sweep_text}.

Diagnostic only (beta ten times smaller, not used in the table): {weak_text}.

Arm scenes collision-free after {five} steps: Gaussian {arm_ok["gaussian"]}/{len(seeds)},
waypoints {arm_ok["waypoints"]}/{len(seeds)}, waypoints at equal progress
{arm_ok["waypoints_equal"]}/{len(seeds)}. {NO_STEP_NOTE.format(arm_no_step, len(seeds))}

The paper's smoothness claims at equal progress: {claims_summary(at_progress)}
"""
    data = {
        "maze": {
            key: {
                "options": asdict(options),
                "iterations": runs[key].nit,
                "collision_free": runs[key].ok,
                "deepest_penetration_m": stuck[key],
                "obstacle": runs[key].obstacle,
                "smoothness": runs[key].smoothness,
                "final_q": runs[key].trajectory.sample(100)[1],
                "diagnostic_beta": {"iterations": weak[key].nit, "collision_free": weak[key].ok},
            }
            for key, (_, _, options) in configs.items()
        },
        "one_step": {
            k: {
                "step_ratio": ratio[k],
                "equal_lambda": {"first_move": one[k].first_move, "q": one[k].snapshots[1]},
                "equal_progress": {
                    "first_move": one_equal[k].first_move,
                    "smoothness": one_equal[k].final_smoothness,
                    "q": one_equal[k].snapshots[1],
                },
            }
            for k in COMPARED
        },
        "sweep": [
            {"kernel": k, "step": s, "iterations": nit, "collision_free": ok}
            for k, s, nit, ok in sweep
        ],
        "arm": {
            "seeds": seeds,
            "options": {k: asdict(arm_large_options(k, scale)) for k in ARM_KEYS[:2]},
            "step_ratio": arm_ratio,
            "obstacle": arm_obs,
            "smoothness": arm_smo,
            "collision_free": arm_ok,
            "tests": arm_tests["equal_lambda"],
            "tests_equal_progress": arm_tests["equal_progress"],
        },
    }
    title = "2. RKHS allows larger steps than waypoints (maze)"
    return write_outputs(out, "large_steps", title, intro, rows, notes, data)


def _plot(path: Path, problem, configs, runs, sweep, one, one_equal, ratio, scale: Scale):
    fig, axes = figure(22, 9.5, 2, 4)
    line = np.linspace(MAZE_START, MAZE_GOAL, 100)
    five = scale.large_iterations
    for ax, (key, (label, colour, options)) in zip(axes[0], configs.items(), strict=True):
        r = runs[key]
        traces = [("straight line", "0.3", line)]
        if five in r.snapshots and five < r.nit:
            traces.append((f"after {five} it.", "0.55", r.snapshots[five]))
        final = r.snapshots.get(r.nit, r.trajectory.sample(100)[1])
        verdict = "collision-free" if r.ok else r.status
        traces.append((f"after {r.nit} it. ({verdict})", colour, final))
        draw(ax, problem.scene, problem.robot, traces, poses=8)
        ax.set_title(f"{label} (lambda = {options.step:.3g})")
    ax = axes[1, 0]
    for k, marker, offset in (("gaussian", "o", 1.0), ("waypoints", "s", 1.08)):
        steps = np.array([s for kk, s, _, _ in sweep if kk == k])
        nits = np.array([nit for kk, _, nit, _ in sweep if kk == k], dtype=float)
        solved = np.array([ok for kk, _, _, ok in sweep if kk == k], dtype=bool)
        colour = KERNELS[k].colour
        label = KERNELS[k].label
        ax.plot(steps, np.where(solved, nits, np.nan), "-" + marker, color=colour, label=label)
        failed = np.full((~solved).sum(), scale.maze_max_iterations * offset)
        ax.plot(steps[~solved], failed, "x", color=colour, ms=8)
    ax.set(xscale="log", yscale="log", xlabel="lambda (larger = smaller step)")
    ax.set(ylabel="iterations to collision-free", title="Maze: step size (x = not solved)")
    ax.set_xticks(scale.step_sweep)
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.legend()
    t = np.linspace(0, 1, 100)
    for ax, runs_1, name in (
        (axes[1, 1], one, f"1 large step (lambda = {LARGE_STEP:g})"),
        (axes[1, 2], one_equal, "1 step of equal reach (lambda, beta times r)"),
    ):
        ax.plot(t, line[:, 1], color="0.3", label="straight line")
        for k in COMPARED:
            choice = KERNELS[k]
            label = choice.label if runs_1 is one else f"{choice.label}, r = {ratio[k]:.2f}"
            ax.plot(t, runs_1[k].snapshots[1][:, 1], color=choice.colour, label=label)
        ax.set(xlabel="normalized time", ylabel="y (m)", title=f"Maze: y(t) after {name}")
        ax.legend(fontsize="small")
    ax = axes[1, 3]
    for key, (label, colour, _) in configs.items():
        ax.plot(runs[key].smoothness, color=colour, label=label)
    ax.set(xlabel="iteration", ylabel="smoothness (waypoint norm)", title="Maze: smoothness")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.legend(fontsize="small")
    save(fig, path, 100)
