"""Experiment 1: RKHS kernels against waypoints on the 3-DoF planar arm in random scenes.

Every kernel runs the same problems twice: at the planner's lambda (equal lambda), and
with lambda and beta scaled per scene so that its first step moves the trajectory as far
as the Gaussian's (equal progress per iteration, `measure.equal_progress`).
"""

from __future__ import annotations

import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..planar import ARM_GOAL, ARM_START, draw
from ..trajectory import KernelTrajectory
from ..validation import CollisionChecker
from .figures import figure, mean_curve, save
from .measure import (
    FINE_SAMPLES,
    KERNELS,
    LARGE_STEP,
    WIDE,
    Outcome,
    arm_problem,
    equal_progress,
    kernel_peak,
    measure,
    parallel_map,
    progress_ratio,
    unit_bump_smoothness,
)
from .scale import Scale
from .stats import mean_sem, paired_t, wilcoxon_p
from .tables import (
    NO_STEP_NOTE,
    Claim,
    Row,
    claims_summary,
    describe_seeds,
    options_text,
    scene_seeds,
    write_outputs,
)

COMPARED = ("gaussian", "laplacian", "laplacian_wide", "bspline", "waypoints")
COMPARISONS = {"equal_lambda": "equal lambda", "equal_progress": "equal progress"}
SIMILAR_WIDE = "similar (for large Laplacian widths; no test given)"
SIMILAR_ANY = "similar ('less affected by the choice of the width')"
SMOOTH_BSPLINE = "B-splines smooth like the Gaussian (no test given)"
# test name: (metric, kernel a, kernel b, iteration (-1: the last)), t = a - b
TESTS = {
    "obstacle_gaussian_vs_waypoints": ("obstacle", "gaussian", "waypoints", -1),
    "smoothness_gaussian_vs_waypoints": ("smoothness", "gaussian", "waypoints", -1),
    "fine_smoothness_gaussian_vs_waypoints": ("fine_smoothness", "gaussian", "waypoints", -1),
    "first_smoothness_gaussian_vs_waypoints": ("smoothness", "gaussian", "waypoints", 1),
    "obstacle_laplacian_vs_waypoints": ("obstacle", "laplacian", "waypoints", -1),
    "obstacle_laplacian_wide_vs_waypoints": ("obstacle", "laplacian_wide", "waypoints", -1),
    "smoothness_laplacian_wide_vs_waypoints": ("smoothness", "laplacian_wide", "waypoints", -1),
    "fine_smoothness_laplacian_wide_vs_waypoints": (
        "fine_smoothness", "laplacian_wide", "waypoints", -1
    ),
    "smoothness_bspline_vs_waypoints": ("smoothness", "bspline", "waypoints", -1),
    "fine_smoothness_bspline_vs_waypoints": ("fine_smoothness", "bspline", "waypoints", -1),
}  # fmt: skip
CLAIMS = {
    "obstacle_gaussian_vs_waypoints": Claim(
        "Obstacle cost, Gaussian RBF − waypoints",
        "t(99) = −2.63, p < .01 (Gaussian lower)",
        -1, 0.01, 4,
    ),
    "smoothness_gaussian_vs_waypoints": Claim(
        "Smoothness, Gaussian RBF − waypoints",
        "t(99) = −3.53, p < .001 (Gaussian lower)",
        -1, 0.001, 2, "Gaussian smoother than waypoints",
    ),
    "fine_smoothness_gaussian_vs_waypoints": Claim(
        f"Smoothness on {FINE_SAMPLES} samples, Gaussian RBF − waypoints",
        "t(99) = −3.53, p < .001 (Gaussian lower; on 100 samples)",
        -1, 0.001, 2, f"Gaussian smoother than waypoints on {FINE_SAMPLES} samples",
    ),
    "first_smoothness_gaussian_vs_waypoints": Claim(
        "Smoothness after 1 iteration, Gaussian RBF − waypoints",
        "Gaussian smoother even after one iteration (figure only)",
        -1, 0.05, 2, "Gaussian smoother after one iteration",
    ),
    "obstacle_laplacian_vs_waypoints": Claim(
        f"Obstacle cost, {KERNELS['laplacian'].label} − waypoints", SIMILAR_ANY, 0, digits=4
    ),
    "obstacle_laplacian_wide_vs_waypoints": Claim(
        f"Obstacle cost, {KERNELS['laplacian_wide'].label} − waypoints", SIMILAR_WIDE, 0, digits=4
    ),
    "smoothness_laplacian_wide_vs_waypoints": Claim(
        f"Smoothness, {KERNELS['laplacian_wide'].label} − waypoints",
        SIMILAR_WIDE, 0, smoothness="wide Laplacian smooths like waypoints",
    ),
    "fine_smoothness_laplacian_wide_vs_waypoints": Claim(
        f"Smoothness on {FINE_SAMPLES} samples, {KERNELS['laplacian_wide'].label} − waypoints",
        SIMILAR_WIDE, 0,
        smoothness=f"wide Laplacian smooths like waypoints on {FINE_SAMPLES} samples",
    ),
    "smoothness_bspline_vs_waypoints": Claim(
        "Smoothness, B-spline − waypoints", SMOOTH_BSPLINE,
        -1, 0.05, 2, "B-splines smoother than waypoints",
    ),
    "fine_smoothness_bspline_vs_waypoints": Claim(
        f"Smoothness on {FINE_SAMPLES} samples, B-spline − waypoints", SMOOTH_BSPLINE,
        -1, 0.05, 2, f"B-splines smoother than waypoints on {FINE_SAMPLES} samples",
    ),
}  # fmt: skip


def kernel_options(kernel: str, scale: Scale):
    """The planner's defaults but the kernel, 4 max points, a fixed number of iterations."""
    return KERNELS[kernel].options(
        n_sections=scale.n_max_points,
        max_iterations=scale.kernel_iterations,
        stop_when_clear=False,
    )


def _metrics(r: Outcome, final: int) -> dict:
    return {
        "obstacle": r.obstacle,
        "smoothness": r.smoothness,
        "ok": r.ok,
        "first_move": r.first_move,
        "fine_smoothness": [r.fine_smoothness],
        "final": r.snapshots.get(final),
    }


def _kernels_task(args) -> dict:
    seed, scale, keep = args
    problem = arm_problem(seed)
    line = KernelTrajectory.straight(problem.start, problem.goal, None)
    checker = CollisionChecker(problem.robot, problem.scene)
    out = {"line_collides": not checker.check(line).ok, "no_step": False, "ratio": {}}
    out.update({which: {} for which in COMPARISONS})
    runs = {k: measure(problem, kernel_options(k, scale), keep=keep) for k in COMPARED}
    reference = runs["gaussian"].first_move
    for k, r in runs.items():
        ratio = progress_ratio(r.first_move, reference)
        scaled = r
        if ratio != 1.0:
            scaled = measure(problem, equal_progress(kernel_options(k, scale), ratio), keep=keep)
        out["ratio"][k] = ratio
        out["equal_lambda"][k] = _metrics(r, scale.kernel_iterations)
        out["equal_progress"][k] = _metrics(scaled, scale.kernel_iterations)
        out["no_step"] = out["no_step"] or r.no_step
    return out


def _summarize(results: list[dict], which: str) -> dict:
    """Per-iteration arrays (scenes x iterations), collision-free counts, first-step
    reaches and the paired tests of one comparison."""
    per = [r[which] for r in results]
    data = {
        "obstacle": {k: np.array([p[k]["obstacle"] for p in per]) for k in COMPARED},
        "smoothness": {k: np.array([p[k]["smoothness"] for p in per]) for k in COMPARED},
        "collision_free": {k: int(sum(p[k]["ok"] for p in per)) for k in COMPARED},
        "first_move": {k: np.array([p[k]["first_move"] for p in per]) for k in COMPARED},
        "fine_smoothness": {k: np.array([p[k]["fine_smoothness"] for p in per]) for k in COMPARED},
    }
    tests = {}
    for name, (metric, a, b, at) in TESTS.items():
        tests[name] = paired_t(data[metric][a][:, at], data[metric][b][:, at])
    for metric in ("obstacle", "smoothness"):
        a, b = data[metric]["gaussian"][:, -1], data[metric]["waypoints"][:, -1]
        tests[f"wilcoxon_{metric}_p"] = wilcoxon_p(a, b)
    data["tests"] = tests
    return data


def _explanations(summary: dict, r: dict, bump: dict, fine: dict, n: int) -> dict:
    """Why rows disagree, per comparison and test (rows without one get a generic note)."""
    lam, prog = summary["equal_lambda"], summary["equal_progress"]
    smooth = {k: lam["smoothness"][k][:, -1].mean() for k in COMPARED}
    first_g = lam["smoothness"]["gaussian"][:, 1].mean()
    first_w = lam["smoothness"]["waypoints"][:, 1].mean()
    ok = prog["collision_free"]
    wide, w = r["laplacian_wide"], r["waypoints"]
    kink = (
        f"per unit height on 100 samples a Gaussian bump of width 0.1 costs {bump['gaussian']:.0f} "
        f"and a waypoint tent {bump['waypoints']:.0f}. The tent's kink at each push (the waypoint "
        "path is only C^0) is the paper's broken smoothness, but 100 samples barely see it: on "
        f"{FINE_SAMPLES} samples the tent costs {fine['waypoints']:.0f} and the bump still "
        f"{fine['gaussian']:.0f}."
    )
    why = {
        "equal_lambda": {
            "smoothness_gaussian_vs_waypoints": f"At the same lambda a waypoint step moves the "
            f"path {1 / w:.1f} times less than the Gaussian's (median r = {w:.2f} over the "
            "scenes), and the smoothness metric grows with the square of the displacement; "
            f"{kink} The waypoint paths bend less because they move less (their obstacle cost "
            "stays higher); the equal-progress rows compare the same reach.",
            "fine_smoothness_gaussian_vs_waypoints": f"The waypoint steps are {1 / w:.1f} times "
            "shorter at the same lambda (see the row above).",
            "first_smoothness_gaussian_vs_waypoints": "The same difference in step after one "
            f"step: r^2 times the Gaussian's, {w:.2f}^2 x {first_g:.2f} = "
            f"{w * w * first_g:.2f}, against the waypoints' {first_w:.2f}.",
            "obstacle_laplacian_vs_waypoints": "The width-0.1 Laplacian's step reaches "
            f"{r['laplacian']:.2f} of the Gaussian's (median r), {r['laplacian'] / w:.1f} times "
            "the waypoint kernel's, so its obstacle cost falls with the Gaussian's.",
            "obstacle_laplacian_wide_vs_waypoints": f"At the same lambda the width-{WIDE:g} "
            f"Laplacian's step reaches {wide / w:.1f} times as far as the waypoints' (median r "
            f"{wide:.2f} against {w:.2f}), so it clears more.",
            "smoothness_laplacian_wide_vs_waypoints": f"Its steps reach {wide / w:.1f} times as "
            "far as the waypoints', and the smoothness metric grows with the square of the "
            "displacement.",
            "smoothness_bspline_vs_waypoints": f"B-spline steps reach {r['bspline']:.2f} of the "
            f"Gaussian's and cost {bump['bspline']:.0f} per unit height: mean smoothness "
            f"{smooth['bspline']:.2f}, between the Gaussian's {smooth['gaussian']:.2f} and the "
            f"waypoints' {smooth['waypoints']:.2f}, whose steps are smallest.",
        },
        "equal_progress": {
            "obstacle_gaussian_vs_waypoints": "At equal reach the waypoint paths clear "
            f"obstacles as well as the Gaussian's (collision-free {ok['waypoints']} vs "
            f"{ok['gaussian']}/{n}): the Gaussian's lower cost at equal lambda came from its "
            "larger steps.",
            "smoothness_gaussian_vs_waypoints": "At equal reach the waypoint paths are about "
            f"as smooth as the Gaussian's by the common metric: {kink}",
            "first_smoothness_gaussian_vs_waypoints": "At equal reach one waypoint step is "
            f"about as smooth as a Gaussian one by the common metric: {kink}",
            "obstacle_laplacian_vs_waypoints": "At equal reach the width-0.1 Laplacian's step "
            f"is a narrow spike (a unit section costs {bump['laplacian']:.0f}), which moves "
            "less of the path off an obstacle than the waypoints' tent, spanning the whole path.",
            "smoothness_laplacian_wide_vs_waypoints": f"Held at both ends the width-{WIDE:g} "
            "Laplacian is, like the waypoint kernel, a bridge with a kink at each push (the "
            "waypoint shape min(s,t)(1 − max(s,t)) is its limit for large widths, scaled by "
            "2/width), so the two clear obstacles alike; at width "
            f"{WIDE:g} its kink is sharper for the same reach: a unit-height section costs "
            f"{bump['laplacian_wide']:.0f} against the tent's {bump['waypoints']:.0f} on 100 "
            f"samples ({fine['laplacian_wide']:.0f} against {fine['waypoints']:.0f} on "
            f"{FINE_SAMPLES}).",
            "smoothness_bspline_vs_waypoints": "At equal reach a B-spline section (12 cubic "
            f"basis functions) costs {bump['bspline']:.0f} per unit height against the tent's "
            f"{bump['waypoints']:.0f} on 100 samples, but {fine['bspline']:.0f} against "
            f"{fine['waypoints']:.0f} on {FINE_SAMPLES}: smooth (C^2) but wide, per unit "
            "height it costs more than the kinked tent only on the coarse metric.",
        },
    }
    for notes in why.values():
        wide_note = notes["smoothness_laplacian_wide_vs_waypoints"]
        notes["fine_smoothness_laplacian_wide_vs_waypoints"] = wide_note
    return why


def experiment_kernels(out: Path, scale: Scale, seed: int) -> str:
    """Run experiment 1 and write kernels.png, kernels.md and kernels.json into `out`."""
    seeds = scene_seeds(seed, scale.n_scenes)
    n, n_it = len(seeds), scale.kernel_iterations
    print(f"kernels: scenes {describe_seeds(seeds)}", file=sys.stderr)
    tasks = [(s, scale, (n_it,) if k == 0 else ()) for k, s in enumerate(seeds)]
    results = parallel_map(_kernels_task, tasks, scale.workers, "kernels")
    summary = {which: _summarize(results, which) for which in COMPARISONS}
    lam, prog = summary["equal_lambda"], summary["equal_progress"]
    ratio = {k: np.array([r["ratio"][k] for r in results]) for k in COMPARED}
    moved = lam["first_move"]["gaussian"] > 0
    median_ratio = {k: float(np.median(ratio[k][moved])) if moved.any() else 1.0 for k in COMPARED}
    reach = [prog["first_move"][k][moved] / prog["first_move"]["gaussian"][moved] for k in COMPARED]
    reach_error = max((float(np.abs(v - 1).max()) for v in reach if v.size), default=0.0)
    options = {k: kernel_options(k, scale) for k in COMPARED}
    peak = {k: kernel_peak(o) for k, o in options.items()}
    bump = {k: unit_bump_smoothness(o) for k, o in options.items()}
    fine = {k: unit_bump_smoothness(o, FINE_SAMPLES) for k, o in options.items()}
    _plot(out / "kernels.png", results, summary, seeds, scale)

    last = f"iteration {n_it}"
    why = _explanations(summary, median_ratio, bump, fine, n)
    tested = []
    for which, name in COMPARISONS.items():
        for key, claim in CLAIMS.items():
            tag = name if key.startswith("first") else f"{last}, {name}"
            test = summary[which]["tests"][key]
            tested.append((claim, claim.row(test, tag, why[which].get(key, ""))))
    rows = [row for _, row in tested]
    for k in COMPARED:
        figures = "; ".join(
            f"{COMPARISONS[w]}: {mean_sem(s['obstacle'][k][:, -1])} / "
            f"{mean_sem(s['smoothness'][k][:, -1], 2)} / {s['collision_free'][k]}/{n}"
            for w, s in summary.items()
        )
        quantity = f"{KERNELS[k].label}: obstacle cost / smoothness / collision-free, {last}"
        rows.append(Row(quantity, "figure only", figures, None))
    peaks = ", ".join(f"{KERNELS[k].label} {peak[k]:.2f}" for k in COMPARED)
    bumps = ", ".join(f"{KERNELS[k].label} {bump[k]:.0f} ({fine[k]:.0f})" for k in COMPARED)
    ratios = ", ".join(f"{KERNELS[k].label} {median_ratio[k]:.3f}" for k in COMPARED[1:])
    intro = f"""
3-DoF planar arm (`planar_arm()`: links 0.4, 0.35, 0.25 m, capsules of radius 0.03 m), {n}
random scenes of 12 circles ({describe_seeds(seeds)}), start {ARM_START.tolist()}, goal
{ARM_GOAL.tolist()}. Every kernel runs `{options_text(options["gaussian"])}` with only
`kernel` changed (and `width` for the wide Laplacian): the planner's step lambda =
{LARGE_STEP:g}, beta = 0.5, inertia coupling; Gaussian width 0.1, Laplacian widths 0.1 (the
planner default) and {WIDE:g} (the paper's "large width": the whole trajectory's time span,
fixed before the runs), B-spline 12 basis functions, waypoints 100 (CHOMP's A^-1).
k(1/2, 1/2): {peaks}. Smoothness of a unit-height kernel section k(., 1/2) on 100 samples
(on {FINE_SAMPLES}): {bumps}.

Two comparisons. *Equal lambda*: every kernel at lambda = {LARGE_STEP:g}, beta = 0.5.
*Equal progress*: per scene, each kernel's lambda and beta are both multiplied by r, its
first step's reach over the Gaussian's (reach = max over t of |xi_1(t) − xi_0(t)| in joint
space on 100 samples, at equal lambda), so that its first step moves the trajectory as far
as the Gaussian's and every step shrinks f by the same factor 1 − beta/lambda (the same as
scaling the kernel by 1/r). Median r over the scenes where the line moves: {ratios}.
Obstacle cost = `path_cost`, smoothness = `waypoint_smoothness` (100 samples); iteration 0
is the straight line. Paired tests over scenes (scipy.stats.ttest_rel, a − b: t < 0 means a
lower). A test row agrees when the sign matches and p is below the paper's bound, a
"similar" row when p ≥ 0.05.
"""
    line_collides = sum(r["line_collides"] for r in results)
    no_step = sum(r["no_step"] for r in results)
    at_progress = [(c.smoothness, r) for c, r in tested if r.quantity.endswith("equal progress")]
    notes = f"""
The straight line collides (dense check) in {line_collides}/{n} scenes; its mean obstacle
cost is {lam["obstacle"]["gaussian"][:, 0].mean():.4f}. {NO_STEP_NOTE.format(no_step, n)}
At equal progress the scaled first steps reach as far as the Gaussian's to within
{reach_error:.1e} (relative): the first step is linear in 1/lambda.

The paper's smoothness claims at equal progress: {claims_summary(at_progress)}
"""
    data = {
        "seeds": seeds,
        "options": {k: asdict(o) for k, o in options.items()},
        "kernel_peak": peak,
        "unit_bump_smoothness": bump,
        f"unit_bump_smoothness_{FINE_SAMPLES}": fine,
        **{key: lam[key] for key in ("obstacle", "smoothness", "collision_free", "tests")},
        f"smoothness_{FINE_SAMPLES}": lam["fine_smoothness"],
        "straight_line_collides": line_collides,
        "equal_progress": {
            "step_ratio": ratio,
            "first_move_gaussian": prog["first_move"]["gaussian"],
            "max_reach_error": reach_error,
            f"smoothness_{FINE_SAMPLES}": prog["fine_smoothness"],
            **{key: prog[key] for key in ("obstacle", "smoothness", "collision_free", "tests")},
        },
    }
    title = "1. RKHS kernels vs waypoints (3-DoF arm, random scenes)"
    return write_outputs(out, "kernels", title, intro, rows, notes, data)


def _plot(path: Path, results: list[dict], summary: dict, seeds: list[int], scale: Scale):
    fig, axes = figure(16, 9.6, 2, 3)
    example = arm_problem(seeds[0])
    for row, (which, data) in zip(axes, summary.items(), strict=True):
        name = COMPARISONS[which]
        for k in COMPARED:
            choice = KERNELS[k]
            mean_curve(row[0], data["obstacle"][k], choice.colour, choice.label)
            mean_curve(row[1], data["smoothness"][k], choice.colour, choice.label)
        row[0].set(xlabel="iteration", ylabel="obstacle cost (path_cost)")
        row[0].set_title(f"Obstacle cost, {name}")
        row[1].set(xlabel="iteration", ylabel="smoothness (waypoint norm)")
        row[1].set_title(f"Smoothness, {name}")
        row[1].set_yscale("symlog", linthresh=1.0)
        row[0].legend(fontsize="small")
        traces = [("straight line", "0.3", np.linspace(ARM_START, ARM_GOAL, 100))]
        for k in COMPARED:
            traces.append((KERNELS[k].label, KERNELS[k].colour, results[0][which][k]["final"]))
        draw(row[2], example.scene, example.robot, traces, poses=4, limits=(-0.5, 1.1, -0.8, 0.95))
        row[2].set_title(f"random_scene({seeds[0]}), {scale.kernel_iterations} iterations, {name}")
    fig.suptitle(
        f"3-DoF arm, {len(seeds)} random scenes, {scale.n_max_points} max points (mean ± s.e.)"
    )
    save(fig, path, 110)
