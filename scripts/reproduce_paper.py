"""Reproduce the experiments of "Functional Gradient Motion Planning in Reproducing Kernel
Hilbert Spaces" and set our figures beside the paper's.

    python scripts/reproduce_paper.py [--experiment NAME] [--quick] [--out DIR] [--seed N]

Experiments (all by default):
  kernels          3-DoF planar arm, random scenes of 12 circles, fixed start and goal, 4
                   max-violation points, 10 iterations: obstacle cost and smoothness per
                   iteration for the Gaussian RBF, Laplacian RBF, B-spline and waypoint
                   kernels; paired t-tests Gaussian against waypoints at the last iteration.
  large_steps      the point robot's maze: iterations to a collision-free path for the
                   Gaussian RBF with large steps and waypoints with large and small steps,
                   a sweep over the step size, every kernel's profile after one step, and
                   5 large steps on the random arm scenes.
  max_vs_integral  the arc-length integral cost of trajectories optimized for the max cost
                   against CHOMP's integral (5 large steps), and of the 20-point
                   Gauss-Legendre cost against the max cost (10 iterations).
  countertop       the Panda's counter-top problem: CHOMP against the Gaussian RBF with one
                   max point after 10 and 25 iterations, end-effector traces, collision status.

Every experiment writes NAME.png, NAME.md (our numbers beside the paper's, with a plain
agrees/disagrees column) and NAME.json (the raw numbers) into docs/paper/ (or --out);
README.md there gathers the tables. The common metrics are the package's: `path_cost` (the
arc-length integral of the workspace cost, margin 0.04 m) for obstacle cost and
`waypoint_smoothness` on 100 uniform samples for smoothness. Random scene k of a sweep is
`rkhs_planner.planar.random_scene(seed + k)`; the seeds are printed and recorded. No
parameter was tuned to make our numbers agree with the paper's: every setting is either the
paper's, the planner's default, or stated before the run.
"""

from __future__ import annotations

import os

# The matrices here are small: BLAS threads only contend with the worker processes.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import multiprocessing  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Iterable, Sequence  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from dataclasses import asdict, dataclass, field, replace  # noqa: E402
from pathlib import Path  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import NullFormatter, ScalarFormatter  # noqa: E402
from scipy import stats  # noqa: E402

from rkhs_planner import load_problem  # noqa: E402
from rkhs_planner.cost import WorkspaceCost, path_cost  # noqa: E402
from rkhs_planner.optimizer import PlannerOptions, chomp_options, make_kernel, plan  # noqa: E402
from rkhs_planner.planar import (  # noqa: E402
    ARM_GOAL,
    ARM_START,
    MAZE_GOAL,
    MAZE_START,
    draw,
    maze_scene,
    planar_arm,
    point_robot,
    random_scene,
)
from rkhs_planner.problem import Problem  # noqa: E402
from rkhs_planner.progress import Progress  # noqa: E402
from rkhs_planner.trajectory import KernelTrajectory, waypoint_smoothness  # noqa: E402
from rkhs_planner.validation import CollisionChecker  # noqa: E402

NO_STEP_NOTE = (
    "In {}/{} scenes the straight line is clear of the margin at every sample, so every "
    "method keeps it there."
)
DEFAULT_OUT = Path(__file__).resolve().parent.parent / "docs" / "paper"
EXPERIMENTS = ("kernels", "large_steps", "max_vs_integral", "countertop")
KERNEL_NAMES = ("gaussian", "laplacian", "bspline", "waypoints")
KERNEL_LABELS = {
    "gaussian": "Gaussian RBF",
    "laplacian": "Laplacian RBF",
    "bspline": "B-spline",
    "waypoints": "Waypoints",
}
KERNEL_COLOURS = {"gaussian": "C1", "laplacian": "C2", "bspline": "C4", "waypoints": "C0"}
LARGE_STEP = PlannerOptions().step  # lambda of a "large" step: the planner's default
SMALL_STEP = 4.0 * LARGE_STEP  # a step four times smaller
STEP_SWEEP = (2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0, 48.0, 64.0)
DIAGNOSTIC_BETA = 0.05  # only for explaining a disagreement, never in a table row
COLUMNS = ("Quantity", "Paper", "Ours", "Agrees", "Explanation")


@dataclass(frozen=True)
class Scale:
    """How big each experiment is: the full form, --quick, and the tests' tiny form."""

    n_scenes: int = 100
    kernel_iterations: int = 10
    n_max_points: int = 4
    large_iterations: int = 5  # "after 5 large steps"
    quadrature_iterations: int = 10
    countertop_iterations: tuple[int, ...] = (10, 25)
    maze_max_iterations: int = 200
    step_sweep: tuple[float, ...] = STEP_SWEEP
    workers: int = 2

    @classmethod
    def quick(cls) -> Scale:
        return cls(n_scenes=16, step_sweep=(2.0, 4.0, 8.0, 16.0, 32.0, 64.0))

    @classmethod
    def tiny(cls) -> Scale:
        return cls(
            n_scenes=3,
            kernel_iterations=3,
            large_iterations=2,
            quadrature_iterations=2,
            countertop_iterations=(2, 4),
            maze_max_iterations=30,
            step_sweep=(8.0, 32.0),
            workers=1,
        )


# ----------------------------------------------------------------------------- running


def parallel_map(fn: Callable, items: Sequence, workers: int, label: str) -> list:
    """fn over items, results in order, on `workers` processes, with a progress bar."""
    bar = Progress(len(items), label)
    out = []
    if workers <= 1 or len(items) <= 1:
        for item in items:
            out.append(fn(item))
            bar.step()
        return out
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else None
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context(method)) as pool:
        for result in pool.map(fn, items):
            out.append(result)
            bar.step()
    return out


@dataclass
class Run:
    """One plan: the final trajectory, the dense-check verdict, and the common metrics
    (per iteration when recorded, index 0 the straight line; else straight line and end)."""

    trajectory: KernelTrajectory
    ok: bool
    status: str
    nit: int
    obstacle: list[float] = field(default_factory=list)
    smoothness: list[float] = field(default_factory=list)
    snapshots: dict[int, np.ndarray] = field(default_factory=dict)  # iteration -> (100, D)
    no_step: bool = False  # the straight line was clear of the margin: nothing to do

    @property
    def final_obstacle(self) -> float:
        return self.obstacle[-1]

    @property
    def final_smoothness(self) -> float:
        return self.smoothness[-1]


def workspace_of(problem: Problem, options: PlannerOptions) -> WorkspaceCost:
    """The workspace cost that path_cost scores with (the options' margin)."""
    return WorkspaceCost(
        problem.robot,
        problem.scene,
        problem.start,
        problem.goal,
        options.margin,
        options.endpoint_ramp,
    )


def run(
    problem: Problem, options: PlannerOptions, record: bool = True, keep: Iterable[int] = ()
) -> Run:
    """Plan and measure with the common metrics.

    With `record`, a callback scores the trajectory after every update (the curves here all
    use the max cost); without, only the final trajectory is scored. The trajectories of
    the iterations in `keep` are stored as 100 uniform samples.
    """
    workspace = workspace_of(problem, options)
    line = KernelTrajectory.straight(problem.start, problem.goal, None)
    obstacle, smooth = [path_cost(workspace, line)], [waypoint_smoothness(line.sample(100)[1])]
    keep = set(keep)
    snapshots = {0: line.sample(100)[1]} if 0 in keep else {}

    def callback(it: int, traj: KernelTrajectory, info: dict) -> None:
        while len(obstacle) < it + 1:  # iterations that only re-validated changed nothing
            obstacle.append(obstacle[-1])
            smooth.append(smooth[-1])
        Q = traj.sample(100)[1]
        obstacle.append(path_cost(workspace, traj))
        smooth.append(waypoint_smoothness(Q))
        if it + 1 in keep:
            snapshots[it + 1] = Q

    result = plan(problem, options, callback if record else None)
    traj = result.trajectory
    if not record:
        obstacle.append(path_cost(workspace, traj))
        smooth.append(waypoint_smoothness(traj.sample(100)[1]))
        snapshots.update({it: traj.sample(100)[1] for it in keep if it > 0})
    no_step = not np.any(traj.coeffs)  # the straight line was never changed
    return Run(
        traj, result.success, result.status, result.nit, obstacle, smooth, snapshots, no_step
    )


_ARM = None


def arm_problem(seed: int) -> Problem:
    """The planar arm in random scene `seed`, fixed start and goal (one robot per process)."""
    global _ARM
    if _ARM is None:
        _ARM = planar_arm()
    return Problem(_ARM, random_scene(seed), ARM_START, ARM_GOAL, name=f"random{seed}")


def maze_problem() -> Problem:
    return Problem(point_robot(), maze_scene(), MAZE_START, MAZE_GOAL, name="maze")


def deepest_penetration(problem: Problem, traj, n: int = 400) -> float:
    """Largest penetration (m, >= 0) of any body sphere into the scene along the trajectory."""
    robot = problem.robot
    C = robot.sphere_centers(traj(np.linspace(0.0, 1.0, n)))
    d, _, _ = problem.scene.sphere_distances(C, robot.spheres.radius)
    return float(max(-d.min(), 0.0))


def scalar_kernel_peak(kernel: str) -> float:
    """k(1/2, 1/2) of a kernel with its default settings: how far a unit push moves xi."""
    problem = arm_problem(0)
    k = make_kernel(problem, PlannerOptions(kernel=kernel)).terms[0][0]
    return float(k(0.5, 0.5)[0, 0])


def unit_bump_smoothness(kernel: str, at: float = 0.5) -> float:
    """waypoint_smoothness of one kernel section k(., at), ends held at zero, scaled to unit
    height: what a unit displacement costs in the common smoothness metric."""
    problem = arm_problem(0)
    k = make_kernel(problem, PlannerOptions(kernel=kernel)).terms[0][0]
    t = np.linspace(0.0, 1.0, 100)
    f = k(t, at)[:, 0]
    f = f - (f[0] + (f[-1] - f[0]) * t)
    return waypoint_smoothness((f / np.abs(f).max())[:, None])


# ----------------------------------------------------------------------------- statistics


def paired_t(a, b) -> dict:
    """Paired t-test of a against b over scenes (t < 0: a lower), with both means."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    out = {"df": len(a) - 1, "mean_a": float(a.mean()), "mean_b": float(b.mean())}
    if len(a) < 2 or np.allclose(a, b):
        return {**out, "t": 0.0, "p": 1.0}
    res = stats.ttest_rel(a, b)
    return {**out, "t": float(res.statistic), "p": float(res.pvalue)}


def wilcoxon_p(a, b) -> float:
    """Wilcoxon signed-rank p-value (path costs are skewed: a check on the t-test)."""
    d = np.asarray(a, float) - np.asarray(b, float)
    if np.count_nonzero(d) < 2:
        return 1.0
    return float(stats.wilcoxon(d).pvalue)


def t_agrees(test: dict, sign: int, alpha: float) -> bool:
    """The paper's claim 'a lower (sign -1) / higher (+1) than b, p < alpha' holds."""
    return bool(np.sign(test["t"]) == sign and test["p"] < alpha)


def ratio_ci(num, den, seed: int, n_boot: int = 4000) -> tuple[float, tuple[float, float]]:
    """Ratio of means num/den and a paired bootstrap 95% confidence interval."""
    num, den = np.asarray(num, float), np.asarray(den, float)
    if den.sum() <= 0:
        return float("nan"), (float("nan"), float("nan"))
    idx = np.random.default_rng(seed).integers(0, len(num), (n_boot, len(num)))
    top, bottom = num[idx].sum(1), den[idx].sum(1)
    boot = np.where(bottom > 0, top / np.where(bottom > 0, bottom, 1.0), np.inf)
    low = np.percentile(boot, 2.5, method="lower")  # no interpolation: boot may hold inf
    high = np.percentile(boot, 97.5, method="higher")
    return float(num.sum() / den.sum()), (float(low), float(high))


def sem(x) -> float:
    x = np.asarray(x, float)
    return float(x.std(ddof=1) / np.sqrt(x.size)) if x.size > 1 else 0.0


def mean_sem(x, digits: int = 4) -> str:
    return f"{np.mean(x):.{digits}f} ± {sem(x):.{digits}f}"


def direction_note(test: dict, sign: int) -> str:
    """Why a t-test row disagrees: the direction, or only the strength of the evidence."""
    if np.sign(test["t"]) == sign:
        return f"Same direction as the paper, weaker evidence (p = {test['p']:.2g})."
    return "Opposite direction to the paper."


def fmt_t(test: dict) -> str:
    return f"t({test['df']}) = {test['t']:.2f}, p = {test['p']:.2g}"


# ----------------------------------------------------------------------------- output


@dataclass
class Row:
    """One table row; `ok` None means the paper gives no number to agree with."""

    quantity: str
    paper: str
    ours: str
    ok: bool | None
    why: str = ""  # shown when the row disagrees (or as a note when ok is None)

    def cells(self) -> list[str]:
        word = "—" if self.ok is None else ("agrees" if self.ok else "disagrees")
        why = "" if self.ok else self.why
        return [self.quantity, self.paper, self.ours, word, why]


def table(rows: Sequence[Row]) -> str:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for row in rows:
        cells = [c.replace("|", "/").replace("\n", " ") for c in row.cells()]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def to_jsonable(x):
    if isinstance(x, dict):
        return {str(k): to_jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [to_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return to_jsonable(x.tolist())
    if isinstance(x, np.generic):
        return to_jsonable(x.item())
    if isinstance(x, float):
        return float(f"{x:.6g}") if np.isfinite(x) else None
    return x


def write_outputs(out: Path, name: str, title: str, intro: str, rows, notes: str, data) -> str:
    """Write NAME.md and NAME.json; returns the markdown."""
    parts = [f"## {title}", intro.strip(), table(rows), notes.strip(), f"![{name}]({name}.png)"]
    md = "\n\n".join(p for p in parts if p) + "\n"
    (out / f"{name}.md").write_text(md)
    (out / f"{name}.json").write_text(json.dumps(to_jsonable(data), indent=1) + "\n")
    return md


def scene_seeds(seed: int, n: int) -> list[int]:
    return list(range(seed, seed + n))


def describe_seeds(seeds: Sequence[int]) -> str:
    return f"random_scene({seeds[0]}) … random_scene({seeds[-1]})" if seeds else "none"


def options_text(options: PlannerOptions, name: str = "PlannerOptions") -> str:
    """The options that differ from the defaults, as a call."""
    default = PlannerOptions()
    changed = {k: v for k, v in asdict(options).items() if getattr(default, k) != v}
    body = ", ".join(
        f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v!r}" for k, v in changed.items()
    )
    return f"{name}({body})"


def iterations_text(r: Run) -> str:
    return f"{r.nit}" if r.ok else f"not within {r.nit} ({r.status})"


# ----------------------------------------------------------------------------- 1. kernels


def kernel_options(kernel: str, scale: Scale) -> PlannerOptions:
    """Experiment 1: the planner's defaults but the kernel, 4 max points, fixed iterations."""
    return PlannerOptions(
        kernel=kernel,
        n_sections=scale.n_max_points,
        max_iterations=scale.kernel_iterations,
        stop_when_clear=False,
    )


def _kernels_task(args) -> dict:
    seed, scale, keep = args
    problem = arm_problem(seed)
    line = KernelTrajectory.straight(problem.start, problem.goal, None)
    out = {"line_collides": not CollisionChecker(problem.robot, problem.scene).check(line).ok}
    for kernel in KERNEL_NAMES:
        r = run(problem, kernel_options(kernel, scale), keep=keep)
        final = r.snapshots.get(scale.kernel_iterations)
        out[kernel] = {"obstacle": r.obstacle, "smoothness": r.smoothness, "ok": r.ok}
        out[kernel]["final"] = final
        out["no_step"] = out.get("no_step", False) or r.no_step
    return out


def experiment_kernels(out: Path, scale: Scale, seed: int) -> str:
    seeds = scene_seeds(seed, scale.n_scenes)
    n, n_it = len(seeds), scale.kernel_iterations
    print(f"kernels: scenes {describe_seeds(seeds)}", file=sys.stderr)
    tasks = [(s, scale, (n_it,) if k == 0 else ()) for k, s in enumerate(seeds)]
    results = parallel_map(_kernels_task, tasks, scale.workers, "kernels")
    obstacle = {k: np.array([r[k]["obstacle"] for r in results]) for k in KERNEL_NAMES}
    smooth = {k: np.array([r[k]["smoothness"] for r in results]) for k in KERNEL_NAMES}
    ok = {k: int(sum(r[k]["ok"] for r in results)) for k in KERNEL_NAMES}
    last_obs = {k: v[:, -1] for k, v in obstacle.items()}
    last_smo = {k: v[:, -1] for k, v in smooth.items()}
    t_obs = paired_t(last_obs["gaussian"], last_obs["waypoints"])
    t_smo = paired_t(last_smo["gaussian"], last_smo["waypoints"])
    t_lap = paired_t(last_obs["laplacian"], last_obs["waypoints"])
    t_bsp = paired_t(last_smo["bspline"], last_smo["waypoints"])
    w_obs = wilcoxon_p(last_obs["gaussian"], last_obs["waypoints"])
    w_smo = wilcoxon_p(last_smo["gaussian"], last_smo["waypoints"])
    peak = {k: scalar_kernel_peak(k) for k in KERNEL_NAMES}
    bump = {k: unit_bump_smoothness(k) for k in KERNEL_NAMES}

    fig = Figure(figsize=(16, 4.8))
    axes = fig.subplots(1, 3)
    it = np.arange(n_it + 1)
    for k in KERNEL_NAMES:
        for ax, data in ((axes[0], obstacle[k]), (axes[1], smooth[k])):
            m = data.mean(0)
            e = np.array([sem(c) for c in data.T])
            ax.plot(it, m, "-o", ms=3, color=KERNEL_COLOURS[k], label=KERNEL_LABELS[k])
            ax.fill_between(it, m - e, m + e, color=KERNEL_COLOURS[k], alpha=0.2)
    axes[0].set(xlabel="iteration", ylabel="obstacle cost (path_cost)", title="Obstacle cost")
    axes[1].set(xlabel="iteration", ylabel="smoothness (waypoint norm)", title="Smoothness")
    axes[1].set_yscale("symlog", linthresh=1.0)
    axes[0].legend()
    example = arm_problem(seeds[0])
    traces = [("straight line", "0.3", np.linspace(ARM_START, ARM_GOAL, 100))]
    traces += [(KERNEL_LABELS[k], KERNEL_COLOURS[k], results[0][k]["final"]) for k in KERNEL_NAMES]
    draw(axes[2], example.scene, example.robot, traces, poses=4, limits=(-0.5, 1.1, -0.8, 0.95))
    axes[2].set_title(f"random_scene({seeds[0]}) after {n_it} iterations (tip paths, poses)")
    fig.suptitle(f"3-DoF arm, {n} random scenes, {scale.n_max_points} max points (mean ± s.e.)")
    fig.tight_layout()
    fig.savefig(out / "kernels.png", dpi=110)

    last = f"iteration {n_it}"
    peaks = ", ".join(f"{KERNEL_LABELS[k]} {peak[k]:.2f}" for k in KERNEL_NAMES)
    bumps = ", ".join(f"{KERNEL_LABELS[k]} {bump[k]:.0f}" for k in KERNEL_NAMES)
    step_note = (
        f"At the same lambda the waypoint kernel A^-1 (close to min(s,t)(1 − max(s,t)), "
        f"k(1/2, 1/2) = {peak['waypoints']:.2f}) moves the path about "
        f"{1 / peak['waypoints']:.0f} times less per step than the unit-peak Gaussian, and the "
        "smoothness metric grows with the square of the displacement; per unit of height a "
        f"waypoint tent costs {bump['waypoints']:.0f} and a Gaussian bump of width 0.1 "
        f"{bump['gaussian']:.0f}, the same order. The waypoint paths bend less because they "
        "move less (their obstacle cost stays higher). The paper does not say how it matched "
        "step sizes across kernels; we kept lambda equal."
    )
    rows = [
        Row(
            f"Obstacle cost, Gaussian RBF − waypoints, {last}",
            "t(99) = −2.63, p < .01 (Gaussian lower)",
            f"{fmt_t(t_obs)}; means {t_obs['mean_a']:.4f} vs {t_obs['mean_b']:.4f}; "
            f"Wilcoxon p = {w_obs:.2g}",
            t_agrees(t_obs, -1, 0.01),
            direction_note(t_obs, -1),
        ),
        Row(
            f"Smoothness, Gaussian RBF − waypoints, {last}",
            "t(99) = −3.53, p < .001 (Gaussian lower)",
            f"{fmt_t(t_smo)}; means {t_smo['mean_a']:.2f} vs {t_smo['mean_b']:.2f}; "
            f"Wilcoxon p = {w_smo:.2g}",
            t_agrees(t_smo, -1, 0.001),
            step_note,
        ),
        Row(
            f"Obstacle cost, Laplacian RBF − waypoints, {last}",
            "similar (for large Laplacian widths; no test given)",
            f"{fmt_t(t_lap)}; means {t_lap['mean_a']:.4f} vs {t_lap['mean_b']:.4f}",
            bool(t_lap["p"] >= 0.05),
            "Our Laplacian has the Gaussian's width 0.1 (the planner default), not a large "
            "one, and unit peak: its steps move the path as far as the Gaussian's, four "
            "times the waypoint kernel's.",
        ),
        Row(
            f"Smoothness, B-spline − waypoints, {last}",
            "B-splines smooth like the Gaussian (no test given)",
            f"{fmt_t(t_bsp)}; means {t_bsp['mean_a']:.2f} vs {t_bsp['mean_b']:.2f}",
            bool(t_bsp["t"] < 0 and t_bsp["p"] < 0.05),
            f"B-spline steps have peak {peak['bspline']:.2f} and cost {bump['bspline']:.0f} per "
            f"unit height: mean smoothness {last_smo['bspline'].mean():.2f}, between the "
            f"Gaussian's {last_smo['gaussian'].mean():.2f} and the waypoints' "
            f"{last_smo['waypoints'].mean():.2f}, whose steps are smallest (see the row above).",
        ),
    ]
    for k in KERNEL_NAMES:
        rows.append(
            Row(
                f"{KERNEL_LABELS[k]}: obstacle cost / smoothness / collision-free, {last}",
                "figure only",
                f"{mean_sem(last_obs[k])} / {mean_sem(last_smo[k], 2)} / {ok[k]}/{n}",
                None,
            )
        )
    gauss = options_text(kernel_options("gaussian", scale))
    intro = f"""
3-DoF planar arm (`planar_arm()`: links 0.4, 0.35, 0.25 m, capsules of radius 0.03 m), {n}
random scenes of 12 circles ({describe_seeds(seeds)}), start {ARM_START.tolist()}, goal
{ARM_GOAL.tolist()}. Every kernel runs `{gauss}` with only `kernel` changed: the planner's
step lambda = {LARGE_STEP:g}, beta = 0.5, inertia coupling; Gaussian and Laplacian width
0.1, B-spline 12 basis functions, waypoints 100 (CHOMP's A^-1). k(1/2, 1/2): {peaks}.
Smoothness of a unit-height kernel section k(., 1/2): {bumps}.
Obstacle cost = `path_cost`, smoothness = `waypoint_smoothness` (100 samples); iteration 0 is
the straight line. Paired tests over scenes (scipy.stats.ttest_rel, Gaussian − waypoints:
t < 0 means Gaussian lower). A test row agrees when the sign matches and p is below the
paper's bound.
"""
    line_collides = sum(r["line_collides"] for r in results)
    no_step = sum(r["no_step"] for r in results)
    notes = f"""
The straight line collides (dense check) in {line_collides}/{n} scenes; its mean obstacle
cost is {obstacle["gaussian"][:, 0].mean():.4f}. {NO_STEP_NOTE.format(no_step, n)}
"""
    data = {
        "seeds": seeds,
        "options": {k: asdict(kernel_options(k, scale)) for k in KERNEL_NAMES},
        "kernel_peak": peak,
        "unit_bump_smoothness": bump,
        "obstacle": obstacle,
        "smoothness": smooth,
        "collision_free": ok,
        "straight_line_collides": line_collides,
        "tests": {
            "obstacle_gaussian_vs_waypoints": t_obs,
            "smoothness_gaussian_vs_waypoints": t_smo,
            "obstacle_laplacian_vs_waypoints": t_lap,
            "smoothness_bspline_vs_waypoints": t_bsp,
            "wilcoxon_obstacle_p": w_obs,
            "wilcoxon_smoothness_p": w_smo,
        },
    }
    title = "1. RKHS kernels vs waypoints (3-DoF arm, random scenes)"
    return write_outputs(out, "kernels", title, intro, rows, notes, data)


# ----------------------------------------------------------------------------- 2. large steps


def maze_options(kernel: str, step: float, scale: Scale, **changes) -> PlannerOptions:
    """The maze runs: 5 max points (the paper's 5 kernel evaluation points)."""
    settings = dict(
        kernel=kernel, step=step, n_sections=5, max_iterations=scale.maze_max_iterations
    )
    settings.update(changes)
    return PlannerOptions(**settings)


def arm_large_options(kernel: str, scale: Scale) -> PlannerOptions:
    return PlannerOptions(
        kernel=kernel,
        step=LARGE_STEP,
        n_sections=scale.n_max_points,
        max_iterations=scale.large_iterations,
        stop_when_clear=False,
    )


def _sweep_task(args) -> tuple[str, float, int, bool]:
    kernel, step, scale = args
    r = run(maze_problem(), maze_options(kernel, step, scale), record=False)
    return kernel, step, r.nit, r.ok


def _arm_large_task(args) -> dict:
    seed, scale = args
    problem = arm_problem(seed)
    out = {}
    for kernel in ("gaussian", "waypoints"):
        r = run(problem, arm_large_options(kernel, scale), record=False)
        out[kernel] = (r.final_obstacle, r.final_smoothness, r.ok)
        out["no_step"] = out.get("no_step", False) or r.no_step
    return out


def experiment_large_steps(out: Path, scale: Scale, seed: int) -> str:
    problem = maze_problem()
    configs = {
        "gaussian_large": ("Gaussian RBF, large steps", "C1", "gaussian", LARGE_STEP),
        "waypoints_large": ("Waypoints, large steps", "C0", "waypoints", LARGE_STEP),
        "waypoints_small": ("Waypoints, small steps", "C2", "waypoints", SMALL_STEP),
    }
    every = range(scale.maze_max_iterations + 1)
    runs = {
        key: run(problem, maze_options(kernel, step, scale), keep=every)
        for key, (_, _, kernel, step) in configs.items()
    }
    # diagnostics for the explanations only: the same runs with a weaker norm penalty
    weak = {
        key: run(problem, maze_options(kernel, step, scale, beta=DIAGNOSTIC_BETA), record=False)
        for key, (_, _, kernel, step) in configs.items()
    }
    stuck = {key: deepest_penetration(problem, r.trajectory) for key, r in runs.items()}
    one_step = dict(max_iterations=1, stop_when_clear=False)
    one = {
        k: run(problem, maze_options(k, LARGE_STEP, scale, **one_step), keep=(1,))
        for k in KERNEL_NAMES
    }
    sweep_tasks = [(k, s, scale) for k in ("gaussian", "waypoints") for s in scale.step_sweep]
    sweep = parallel_map(_sweep_task, sweep_tasks, scale.workers, "large_steps: step sweep")
    seeds = scene_seeds(seed, scale.n_scenes)
    print(f"large_steps: arm scenes {describe_seeds(seeds)}", file=sys.stderr)
    arm_tasks = [(s, scale) for s in seeds]
    arm = parallel_map(_arm_large_task, arm_tasks, scale.workers, "large_steps: arm")
    pair = ("gaussian", "waypoints")
    arm_obs = {k: np.array([r[k][0] for r in arm]) for k in pair}
    arm_smo = {k: np.array([r[k][1] for r in arm]) for k in pair}
    arm_ok = {k: int(sum(r[k][2] for r in arm)) for k in pair}
    arm_no_step = sum(r["no_step"] for r in arm)
    t_obs = paired_t(arm_obs["gaussian"], arm_obs["waypoints"])
    t_smo = paired_t(arm_smo["gaussian"], arm_smo["waypoints"])
    five = scale.large_iterations

    fig = Figure(figsize=(17, 9.5))
    axes = fig.subplots(2, 3)
    line = np.linspace(MAZE_START, MAZE_GOAL, 100)
    for ax, (key, (label, colour, _, step)) in zip(axes[0], configs.items(), strict=True):
        r = runs[key]
        traces = [("straight line", "0.3", line)]
        if five in r.snapshots and five < r.nit:
            traces.append((f"after {five} it.", "0.55", r.snapshots[five]))
        final = r.snapshots.get(r.nit, r.trajectory.sample(100)[1])
        verdict = "collision-free" if r.ok else r.status
        traces.append((f"after {r.nit} it. ({verdict})", colour, final))
        draw(ax, problem.scene, problem.robot, traces, poses=8)
        ax.set_title(f"{label} (lambda = {step:g})")
    ax = axes[1, 0]
    for k, marker, offset in (("gaussian", "o", 1.0), ("waypoints", "s", 1.08)):
        steps = np.array([s for kk, s, _, _ in sweep if kk == k])
        nits = np.array([nit for kk, _, nit, _ in sweep if kk == k], dtype=float)
        solved = np.array([ok for kk, _, _, ok in sweep if kk == k], dtype=bool)
        colour = KERNEL_COLOURS[k]
        ax.plot(
            steps,
            np.where(solved, nits, np.nan),
            "-" + marker,
            color=colour,
            label=KERNEL_LABELS[k],
        )
        failed = np.full((~solved).sum(), scale.maze_max_iterations * offset)
        ax.plot(steps[~solved], failed, "x", color=colour, ms=8)
    ax.set(xscale="log", yscale="log", xlabel="lambda (larger = smaller step)")
    ax.set(ylabel="iterations to collision-free", title="Maze: step size (x = not solved)")
    ax.set_xticks(scale.step_sweep)
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.legend()
    ax = axes[1, 1]
    t = np.linspace(0, 1, 100)
    ax.plot(t, line[:, 1], color="0.3", label="straight line")
    for k in KERNEL_NAMES:
        ax.plot(t, one[k].snapshots[1][:, 1], color=KERNEL_COLOURS[k], label=KERNEL_LABELS[k])
    ax.set(xlabel="normalized time", ylabel="y (m)")
    ax.set_title(f"Maze: y(t) after 1 large step (lambda = {LARGE_STEP:g})")
    ax.legend(fontsize="small")
    ax = axes[1, 2]
    for key, (label, colour, _, _) in configs.items():
        ax.plot(runs[key].smoothness, color=colour, label=label)
    ax.set(xlabel="iteration", ylabel="smoothness (waypoint norm)", title="Maze: smoothness")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(out / "large_steps.png", dpi=100)

    g, wl, ws = runs["gaussian_large"], runs["waypoints_large"], runs["waypoints_small"]

    def within2(r: Run, paper: int) -> bool:
        return r.ok and paper / 2 <= r.nit <= 2 * paper

    def beta_note(key: str) -> str:
        w = weak[key]
        return (
            f"With beta = 0.5 the update's fixed point f = K g / beta (independent of lambda) "
            f"still penetrates by {100 * stuck[key]:.1f} cm; the same run with beta = "
            f"{DIAGNOSTIC_BETA:g} (diagnostic only) ends after {iterations_text(w)} iterations."
        )

    g5 = g.smoothness[min(five, len(g.smoothness) - 1)]
    wl5 = wl.smoothness[min(five, len(wl.smoothness) - 1)]
    faster = g.ok and (not ws.ok or g.nit < ws.nit)
    rows = [
        Row(
            "Maze, Gaussian RBF large steps: iterations to collision-free",
            "5",
            iterations_text(g),
            within2(g, 5),
            beta_note("gaussian_large"),
        ),
        Row(
            "Maze, waypoints small steps: iterations to collision-free",
            "28",
            iterations_text(ws),
            within2(ws, 28),
            beta_note("waypoints_small"),
        ),
        Row(
            "Maze, waypoints large steps: iterations to collision-free",
            "not given (oscillates, breaks smoothness)",
            iterations_text(wl),
            None,
            beta_note("waypoints_large") if not wl.ok else "",
        ),
        Row(
            "Maze, Gaussian large steps faster than waypoints small steps",
            "yes (5 vs 28)",
            f"{'yes' if faster else 'no'} ({iterations_text(g)} vs {iterations_text(ws)})",
            faster,
        ),
        Row(
            f"Maze, smoothness after {five} large steps, waypoints vs Gaussian",
            "waypoints break smoothness",
            f"{wl5:.2f} vs {g5:.2f}",
            bool(wl5 > g5),
            f"At lambda = {LARGE_STEP:g} a waypoint step moves the path about four times less "
            "than a Gaussian one (k(1/2, 1/2) = 0.25 against 1; see the one-step profiles), so "
            "it bends less; its kinks at the max points (the waypoint path is only C^0) are "
            "what the paper calls broken smoothness, and the acceleration norm on 100 samples "
            "weighs them less than the Gaussian's larger bumps.",
        ),
        Row(
            f"Arm scenes, {five} large steps: obstacle cost Gaussian − waypoints",
            "t(99) = 5.32, p < .0001 (Gaussian lower)",
            f"{fmt_t(t_obs)}; means {t_obs['mean_a']:.4f} vs {t_obs['mean_b']:.4f}",
            t_agrees(t_obs, -1, 1e-4),
            direction_note(t_obs, -1),
        ),
        Row(
            f"Arm scenes, {five} large steps: smoothness Gaussian − waypoints",
            "t(99) = 8.86, p < .0001 (Gaussian higher)",
            f"{fmt_t(t_smo)}; means {t_smo['mean_a']:.2f} vs {t_smo['mean_b']:.2f}",
            t_agrees(t_smo, +1, 1e-4),
            direction_note(t_smo, +1),
        ),
    ]
    intro = f"""
Point robot (`point_robot()`: a disc of radius 0.03 m on x and y prismatic joints) in
`maze_scene()`, start {MAZE_START.tolist()}, goal {MAZE_GOAL.tolist()}: two blocks from
opposite walls force an S. 5 max points per iteration (the paper's 5 kernel evaluation
points), beta = 0.5, stop at the first trajectory that passes the dense check, at most
{scale.maze_max_iterations} iterations. Large step: lambda = {LARGE_STEP:g} (the planner's
default); small step: lambda = {SMALL_STEP:g} (four times smaller), fixed before the runs.
Count rows agree when ours is within a factor of 2 of the paper's. The paper's t values in
this section are both positive although one cost is lower and one higher, so we test the
directions its text states, t = Gaussian − waypoints, on the random arm scenes
({describe_seeds(seeds)}; {scale.n_max_points} max points, {five} iterations, lambda =
{LARGE_STEP:g} for both, the paper does not say which problems its t(99) come from).
"""
    sweep_text = "; ".join(
        f"{KERNEL_LABELS[k]} lambda {s:g}: {nit if ok else 'x'}" for k, s, nit, ok in sweep
    )
    weak_text = ", ".join(f"{configs[key][0]} {iterations_text(r)}" for key, r in weak.items())
    notes = f"""
Step sweep (iterations to collision-free; x = not within {scale.maze_max_iterations}):
{sweep_text}.

Diagnostic only (beta = {DIAGNOSTIC_BETA:g}, not used in the table): {weak_text}.

Arm scenes collision-free after {five} large steps: Gaussian {arm_ok["gaussian"]}/{len(seeds)},
waypoints {arm_ok["waypoints"]}/{len(seeds)}. {NO_STEP_NOTE.format(arm_no_step, len(seeds))}
"""
    data = {
        "maze": {
            key: {
                "options": asdict(maze_options(kernel, step, scale)),
                "iterations": runs[key].nit,
                "collision_free": runs[key].ok,
                "deepest_penetration_m": stuck[key],
                "obstacle": runs[key].obstacle,
                "smoothness": runs[key].smoothness,
                "final_q": runs[key].trajectory.sample(100)[1],
                "diagnostic_beta": {"iterations": weak[key].nit, "collision_free": weak[key].ok},
            }
            for key, (_, _, kernel, step) in configs.items()
        },
        "sweep": [
            {"kernel": k, "step": s, "iterations": nit, "collision_free": ok}
            for k, s, nit, ok in sweep
        ],
        "arm": {
            "seeds": seeds,
            "options": {k: asdict(arm_large_options(k, scale)) for k in pair},
            "obstacle": arm_obs,
            "smoothness": arm_smo,
            "collision_free": arm_ok,
            "tests": {"obstacle": t_obs, "smoothness": t_smo},
        },
    }
    title = "2. RKHS allows larger steps than waypoints (maze)"
    return write_outputs(out, "large_steps", title, intro, rows, notes, data)


# ----------------------------------------------------------------------------- 3. max vs integral

MVI_LABELS = {
    "max_large": "max, 4 points (Gaussian RBF)",
    "chomp_integral": "CHOMP integral (waypoints)",
    "quadrature": "20-point Gauss-Legendre (Gaussian RBF)",
    "max_20": "max, 20 points (Gaussian RBF)",
}


def max_vs_integral_options(scale: Scale) -> dict[str, PlannerOptions]:
    large, quad = scale.large_iterations, scale.quadrature_iterations
    fixed = dict(stop_when_clear=False)
    return {
        "max_large": PlannerOptions(
            n_sections=scale.n_max_points, step=LARGE_STEP, max_iterations=large, **fixed
        ),
        "chomp_integral": chomp_options(max_iterations=large, **fixed),
        "quadrature": PlannerOptions(
            cost="quadrature", n_quadrature=20, max_iterations=quad, **fixed
        ),
        "max_20": PlannerOptions(n_sections=20, max_iterations=quad, **fixed),
    }


def _max_vs_integral_task(args) -> dict:
    seed, scale = args
    problem = arm_problem(seed)
    out = {}
    for key, options in max_vs_integral_options(scale).items():
        r = run(problem, options, record=False)
        out[key] = (r.final_obstacle, r.final_smoothness, r.ok)
        out["no_step"] = out.get("no_step", False) or r.no_step
    out["line"] = run(problem, PlannerOptions(max_iterations=0), record=False).obstacle[0]
    return out


def experiment_max_vs_integral(out: Path, scale: Scale, seed: int) -> str:
    seeds = scene_seeds(seed, scale.n_scenes)
    n = len(seeds)
    print(f"max_vs_integral: scenes {describe_seeds(seeds)}", file=sys.stderr)
    tasks = [(s, scale) for s in seeds]
    results = parallel_map(_max_vs_integral_task, tasks, scale.workers, "max_vs_integral")
    options = max_vs_integral_options(scale)
    cost = {k: np.array([r[k][0] for r in results]) for k in options}
    smooth = {k: np.array([r[k][1] for r in results]) for k in options}
    ok = {k: int(sum(r[k][2] for r in results)) for k in options}
    line = np.array([r["line"] for r in results])
    comparisons = {
        "a": ("max_large", "chomp_integral", 1.05, f"after {scale.large_iterations} large steps"),
        "b": ("quadrature", "max_20", 1.08, f"after {scale.quadrature_iterations} iterations"),
    }
    why = {
        "a": f"CHOMP's update pushes every penetrating sphere at all 100 waypoints each "
        f"iteration (eta = 1000, the package default), the max update only 4 points: after "
        f"{scale.large_iterations} iterations CHOMP has cleared {ok['chomp_integral']}/{n} "
        f"scenes against {ok['max_large']}/{n}. The ratio measures how far each got in "
        "5 steps as much as the cost functional.",
        "b": "The 20 Gauss-Legendre abscissas are fixed, so an obstacle met between two of "
        "them gives no gradient, while the max picks the worst of the 48+ samples in each of "
        f"20 sections. Collision-free: quadrature {ok['quadrature']}/{n}, max "
        f"{ok['max_20']}/{n}.",
    }
    stats_out, rows = {}, []

    def side(ratio: float, paper: float) -> str:
        return f"Ours is {'above' if ratio > paper else 'below'} the paper's {paper:.2f}. "

    for key, (a, b, paper, when) in comparisons.items():
        ratio, ci = ratio_ci(cost[a], cost[b], seed)
        positive = cost[b] > 0
        per_scene = cost[a][positive] / cost[b][positive]
        test, w = paired_t(cost[a], cost[b]), wilcoxon_p(cost[a], cost[b])
        median = float(np.median(per_scene)) if positive.any() else float("nan")
        stats_out[key] = {
            "ratio_of_means": ratio,
            "ci95": ci,
            "median_ratio": median,
            "scenes_with_positive_denominator": int(positive.sum()),
            "t_test": test,
            "wilcoxon_p": w,
        }
        rows.append(
            Row(
                f"({key}) integral cost, {MVI_LABELS[a]} / {MVI_LABELS[b]}, {when}",
                f"{paper:.2f} (+{round((paper - 1) * 100)}%)",
                f"{ratio:.2f} [95% CI {ci[0]:.2f}, {ci[1]:.2f}]; per-scene median {median:.2f} "
                f"(n = {positive.sum()}); {fmt_t(test)}; Wilcoxon p = {w:.2g}",
                bool(ci[0] <= paper <= ci[1]),
                side(ratio, paper) + why[key],
            )
        )
    for k, label in MVI_LABELS.items():
        rows.append(
            Row(
                f"{label}: integral cost / smoothness / collision-free",
                "figure only",
                f"{mean_sem(cost[k])} / {mean_sem(smooth[k], 2)} / {ok[k]}/{n}",
                None,
            )
        )

    fig = Figure(figsize=(12, 5))
    axes = fig.subplots(1, 2)
    rng = np.random.default_rng(0)
    for ax, (key, (a, b, paper, when)) in zip(axes, comparisons.items(), strict=True):
        names = [MVI_LABELS[a], MVI_LABELS[b], "straight line"]
        values = [cost[a], cost[b], line]
        x = np.arange(3)
        heights, errors = [v.mean() for v in values], [sem(v) for v in values]
        ax.bar(x, heights, yerr=errors, color=["C1", "C0", "0.75"], capsize=4)
        for i, v in enumerate(values):
            ax.plot(i + rng.uniform(-0.25, 0.25, len(v)), v, ".", color="k", ms=2, alpha=0.4)
        ax.set_xticks(x, [s.replace(" (", "\n(") for s in names], fontsize="small")
        ax.set_yscale("symlog", linthresh=1e-3)
        ax.set_ylim(0.0, 1.5 * max(v.max() for v in values) + 1e-3)
        ax.set_ylabel("integral cost (path_cost)")
        ratio = stats_out[key]["ratio_of_means"]
        ax.set_title(f"({key}) {when}: ratio {ratio:.2f} (paper {paper:.2f})")
    fig.suptitle(
        f"Max vs integral cost formulations, {n} random scenes (mean ± s.e., dots: scenes)"
    )
    fig.tight_layout()
    fig.savefig(out / "max_vs_integral.png", dpi=110)

    chomp = f"chomp_options(max_iterations={scale.large_iterations}, stop_when_clear=False)"
    intro = f"""
The random arm scenes of experiment 1 ({describe_seeds(seeds)}); every final trajectory is
scored with `path_cost` (the arc-length integral over all body spheres, margin 0.04 m).
(a) `{options_text(options["max_large"])}` against CHOMP as an RKHS, `{chomp}` (waypoint
kernel A^-1, CHOMP's integral over 100 waypoints, eta = 1000: the package's CHOMP).
(b) `{options_text(options["quadrature"])}` (20 Gauss-Legendre points) against
`{options_text(options["max_20"])}`: 20 points represent the trajectory in both, as in the
paper. Ratio = ratio of mean costs over scenes, with a paired bootstrap 95% interval; a
row agrees when the paper's ratio lies inside that interval.
"""
    no_step = sum(r["no_step"] for r in results)
    notes = f"Mean integral cost of the straight line: {line.mean():.4f}. "
    notes += NO_STEP_NOTE.format(no_step, n)
    data = {
        "seeds": seeds,
        "options": {k: asdict(v) for k, v in options.items()},
        "cost": cost,
        "smoothness": smooth,
        "collision_free": ok,
        "straight_line": line,
        "comparisons": stats_out,
    }
    title = "3. Max vs integral cost formulations"
    return write_outputs(out, "max_vs_integral", title, intro, rows, notes, data)


# ----------------------------------------------------------------------------- 4. countertop


def tcp_positions(robot, Q: np.ndarray, frame: str = "panda_hand_tcp") -> np.ndarray:
    """World positions (T, 3) of the hand's TCP frame along arm configurations Q."""
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(frame)
    out = np.empty((len(Q), 3))
    for k, q in enumerate(robot.full_configuration(np.atleast_2d(Q))):
        pin.framesForwardKinematics(model, data, q)
        out[k] = data.oMf[fid].translation
    return out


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
    fixed = dict(max_iterations=iterations, stop_when_clear=False)
    rkhs = PlannerOptions(n_sections=1, step=20.0, beta=0.5, **fixed)
    return {
        "chomp": ("CHOMP, waypoints (eta = 200)", "C0", chomp_options(eta=200.0, **fixed)),
        "rkhs": ("Gaussian RBF, 1 max point (lambda = 20, beta = 0.5)", "C1", rkhs),
    }


def experiment_countertop(out: Path, scale: Scale, seed: int) -> str:
    problem = load_problem()
    robot, scene = problem.robot, problem.scene
    checker = CollisionChecker(robot, scene)
    iterations = scale.countertop_iterations
    bar = Progress(2 * len(iterations) + 3, "countertop")
    res = {}
    for n in iterations:
        for key, (_, _, options) in countertop_configs(n).items():
            r = run(problem, options, record=False)
            report = checker.check(r.trajectory)
            res[key, n] = {
                "ok": report.ok,
                "reason": report.reason,
                "obstacle": r.final_obstacle,
                "smoothness": r.final_smoothness,
                "tcp": tcp_positions(robot, r.trajectory.sample(200)[1]),
            }
            bar.step()
    # diagnostics for the explanations: each method run until collision-free (<= 200 its)
    until = {
        key: run(problem, replace(options, max_iterations=200, stop_when_clear=True), False)
        for key, (_, _, options) in countertop_configs(iterations[0]).items()
    }
    bar.step()
    bar.step()
    literal_options = chomp_options(step=200.0, max_iterations=iterations[0], stop_when_clear=False)
    literal = run(problem, literal_options, record=False)
    literal_ok = checker.check(literal.trajectory).ok
    bar.step()
    line_tcp = tcp_positions(robot, np.linspace(problem.start, problem.goal, 200))
    line = KernelTrajectory.straight(problem.start, problem.goal, None)
    depth = deepest_penetration(problem, line)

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
    fig.suptitle("Panda counter-top problem: end-effector (panda_hand_tcp) traces")
    fig.tight_layout()
    fig.savefig(out / "countertop.png", dpi=100)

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
        f"takes {iterations_text(until['rkhs'])} iterations (run with stop_when_clear).",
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
{literal.final_smoothness:.2g}. Iterations until collision-free (stop_when_clear, at most 200):
CHOMP eta = 200: {iterations_text(until["chomp"])}; RKHS: {iterations_text(until["rkhs"])}.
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


# ----------------------------------------------------------------------------- main

RUNNERS: dict[str, Callable[[Path, Scale, int], str]] = {
    "kernels": experiment_kernels,
    "large_steps": experiment_large_steps,
    "max_vs_integral": experiment_max_vs_integral,
    "countertop": experiment_countertop,
}


def write_index(out: Path, command: str) -> None:
    """README.md: the command and every experiment's table found in the directory."""
    parts = [(out / f"{n}.md").read_text() for n in EXPERIMENTS if (out / f"{n}.md").exists()]
    head = (
        "# The paper's experiments, reproduced\n\n"
        f"Last written by `{command}`. Each section sets our numbers beside the paper's; no "
        "parameter was tuned to make them agree.\n"
    )
    (out / "README.md").write_text(head + "\n" + "\n".join(parts))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--experiment", choices=EXPERIMENTS, action="append", help="only this one (repeatable)"
    )
    parser.add_argument("--quick", action="store_true", help="a reduced form (a minute or two)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output directory")
    parser.add_argument("--seed", type=int, default=0, help="first random scene seed")
    parser.add_argument("--scenes", type=int, help="number of random scenes")
    parser.add_argument("--workers", type=int, help="processes for the sweeps (default 2)")
    args = parser.parse_args(argv)
    scale = Scale.quick() if args.quick else Scale()
    if args.scenes is not None:
        scale = replace(scale, n_scenes=args.scenes)
    if args.workers is not None:
        scale = replace(scale, workers=args.workers)
    args.out.mkdir(parents=True, exist_ok=True)
    names = args.experiment or list(EXPERIMENTS)
    command = "python scripts/reproduce_paper.py"
    command += "".join(f" --experiment {n}" for n in args.experiment or ())
    command += " --quick" * args.quick + f" --seed {args.seed}"
    command += f" --scenes {args.scenes}" if args.scenes is not None else ""
    seeds = scene_seeds(args.seed, scale.n_scenes)
    print(f"seed {args.seed}: scenes {describe_seeds(seeds)}; {', '.join(names)}", file=sys.stderr)
    for name in names:
        t0 = time.perf_counter()
        print(RUNNERS[name](args.out, scale, args.seed))
        print(f"{name}: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    write_index(args.out, command)
    return 0


if __name__ == "__main__":
    sys.exit(main())
