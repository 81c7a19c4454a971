"""Experiment 3: the max cost formulation against integral costs on the random arm scenes,
every final trajectory scored with the same arc-length integral (`path_cost`)."""

from __future__ import annotations

import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..optimizer import PlannerOptions, chomp_options
from .figures import figure, save
from .measure import LARGE_STEP, arm_problem, final_scores, gather, measure, parallel_map
from .scale import Scale
from .stats import fmt_t, mean_sem, paired_t, ratio_ci, sem, wilcoxon_p
from .tables import NO_STEP_NOTE, Row, describe_seeds, options_text, scene_seeds, write_outputs

LABELS = {
    "max_large": "max, 4 points (Gaussian RBF)",
    "chomp_integral": "CHOMP integral (waypoints)",
    "quadrature": "20-point Gauss-Legendre (Gaussian RBF)",
    "max_20": "max, 20 points (Gaussian RBF)",
}


def max_vs_integral_options(scale: Scale) -> dict[str, PlannerOptions]:
    """The four formulations: (a) max with 4 points against CHOMP, (b) the 20-point
    quadrature against max with 20 points."""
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
    out = final_scores(problem, max_vs_integral_options(scale))
    out["line"] = measure(problem, PlannerOptions(max_iterations=0), record=False).obstacle[0]
    return out


def _ratio_stats(num: np.ndarray, den: np.ndarray, seed: int) -> dict:
    """Ratio of mean costs with its bootstrap interval, the per-scene median ratio and the
    paired tests."""
    ratio, ci = ratio_ci(num, den, seed)
    positive = den > 0
    median = float(np.median(num[positive] / den[positive])) if positive.any() else float("nan")
    return {
        "ratio_of_means": ratio,
        "ci95": ci,
        "median_ratio": median,
        "scenes_with_positive_denominator": int(positive.sum()),
        "t_test": paired_t(num, den),
        "wilcoxon_p": wilcoxon_p(num, den),
    }


def experiment_max_vs_integral(out: Path, scale: Scale, seed: int) -> str:
    """Run experiment 3 and write max_vs_integral.png, .md and .json into `out`."""
    seeds = scene_seeds(seed, scale.n_scenes)
    n = len(seeds)
    print(f"max_vs_integral: scenes {describe_seeds(seeds)}", file=sys.stderr)
    tasks = [(s, scale) for s in seeds]
    results = parallel_map(_max_vs_integral_task, tasks, scale.workers, "max_vs_integral")
    options = max_vs_integral_options(scale)
    cost, smooth, ok = gather(results, options)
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
    for key, (a, b, paper, when) in comparisons.items():
        s = stats_out[key] = _ratio_stats(cost[a], cost[b], seed)
        ratio, ci = s["ratio_of_means"], s["ci95"]
        side = f"Ours is {'above' if ratio > paper else 'below'} the paper's {paper:.2f}. "
        rows.append(
            Row(
                f"({key}) integral cost, {LABELS[a]} / {LABELS[b]}, {when}",
                f"{paper:.2f} (+{round((paper - 1) * 100)}%)",
                f"{ratio:.2f} [95% CI {ci[0]:.2f}, {ci[1]:.2f}]; per-scene median "
                f"{s['median_ratio']:.2f} (n = {s['scenes_with_positive_denominator']}); "
                f"{fmt_t(s['t_test'])}; Wilcoxon p = {s['wilcoxon_p']:.2g}",
                bool(ci[0] <= paper <= ci[1]),
                side + why[key],
            )
        )
    for k, label in LABELS.items():
        rows.append(
            Row(
                f"{label}: integral cost / smoothness / collision-free",
                "figure only",
                f"{mean_sem(cost[k])} / {mean_sem(smooth[k], 2)} / {ok[k]}/{n}",
                None,
            )
        )

    fig, axes = figure(12, 5, 1, 2)
    rng = np.random.default_rng(0)
    for ax, (key, (a, b, paper, when)) in zip(axes[0], comparisons.items(), strict=True):
        names = [LABELS[a], LABELS[b], "straight line"]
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
    save(fig, out / "max_vs_integral.png", 110)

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
