"""Per-plan plots (matplotlib, the `plot` extra): the optimizer's history and the motion.

`plot_result(result, "plan.png")` writes one PNG with four panels: the obstacle cost and
the smoothness per iteration, and the joint positions and velocities over normalized time
(velocities are d q / d t on t in [0, 1]), with the kernel support times marked.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .result import PlanResult

SAMPLES = 200


def _figure(**kwargs):
    """A matplotlib Figure that is not registered with pyplot (no backend state touched)."""
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ImportError("plots need matplotlib: pip install 'rkhs-planner[plot]'") from exc
    return Figure(**kwargs)


def plot_result(
    result: PlanResult,
    path: str | Path,
    title: str = "",
    samples: int = SAMPLES,
    dpi: int = 110,
) -> Path:
    """Write the four-panel PNG for one plan; returns the path."""
    path = Path(path)
    traj = result.trajectory
    t = np.linspace(0.0, 1.0, samples)
    Q, V = traj(t), traj(t, 1)
    names = list(result.joint_names) or [f"joint {j + 1}" for j in range(Q.shape[1])]
    iterations = np.arange(len(result.obstacle_cost))

    fig = _figure(figsize=(11, 7), layout="constrained")
    axes = fig.subplots(2, 2)
    ax = axes[0, 0]
    cost = np.asarray(result.obstacle_cost, dtype=float)
    if cost.size:
        positive = cost > 0
        ax.plot(iterations, cost, color="tab:orange", marker=".", ms=3, lw=1)
        if positive.any() and cost[positive].max() / cost[positive].min() > 50:
            ax.set_yscale("symlog", linthresh=float(cost[positive].min()))
    ax.set(title="obstacle cost (max over samples)", xlabel="iteration", ylabel="cost")
    ax.grid(alpha=0.3)

    ax = axes[0, 1]
    smooth = np.asarray(result.smoothness, dtype=float)
    if smooth.size:
        ax.plot(np.arange(smooth.size), smooth, color="tab:orange", marker=".", ms=3, lw=1)
    ax.set(title="smoothness (1/2 sum |q''|^2 dt)", xlabel="iteration", ylabel="smoothness")
    ax.grid(alpha=0.3)

    from matplotlib import colormaps

    colors = colormaps["tab10"].colors
    panels = (
        (axes[1, 0], Q, "joint positions (rad)"),
        (axes[1, 1], V, "joint velocities (rad per unit t)"),
    )
    for ax, Y, what in panels:
        for j in range(Y.shape[1]):
            ax.plot(t, Y[:, j], color=colors[j % len(colors)], lw=1.2, label=names[j])
        for ts in np.unique(np.round(traj.times, 9)):
            ax.axvline(ts, color="0.6", lw=0.6, ls=":", zorder=0)
        ax.set(title=what, xlabel="normalized time t", xlim=(0, 1))
        ax.grid(alpha=0.3)
    axes[1, 0].legend(fontsize=7, ncol=2, loc="best")

    status = "success" if result.success else f"failed: {result.status}"
    return _save(
        fig,
        path,
        title,
        f"{status}, {result.nit} iterations, {result.planning_time * 1e3:.0f} ms, "
        f"support size {traj.support_size} (dotted: support times)",
        dpi,
    )


def _save(fig, path: Path, title: str, caption: str, dpi: int) -> Path:
    """Title the figure (the plan's name first, if any) and write it as a PNG."""
    fig.suptitle(f"{title}: {caption}" if title else caption)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def plot_timed(
    timed,
    path: str | Path,
    joint_names=(),
    lower=None,
    upper=None,
    title: str = "",
    dpi: int = 110,
) -> Path:
    """Position, velocity, acceleration and jerk of every joint over seconds, each divided
    by its limit (position mapped onto [-1, 1] between the joint limits `lower`, `upper`,
    else about its own range), with the limits at +-1 drawn."""
    path = Path(path)
    t = timed.times
    q = timed.positions
    if lower is None or upper is None:
        lower, upper = q.min(axis=0) - 1e-9, q.max(axis=0) + 1e-9
    centre, half = 0.5 * (upper + lower), 0.5 * (upper - lower)
    rows = (
        ((q - centre) / half, "position (of the joint range)"),
        (timed.velocities / timed.velocity_limit, "velocity / limit"),
        (timed.accelerations / timed.acceleration_limit, "acceleration / limit"),
        (timed.jerks / timed.jerk_limit, "jerk / limit"),
    )
    from matplotlib import colormaps

    colors = colormaps["tab10"].colors
    names = list(joint_names) or [f"joint {j + 1}" for j in range(q.shape[1])]
    fig = _figure(figsize=(10, 9), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    for ax, (Y, what) in zip(axes, rows, strict=True):
        for j in range(Y.shape[1]):
            ax.plot(t, Y[:, j], color=colors[j % len(colors)], lw=1.1, label=names[j])
        for bound in (-1.0, 1.0):
            ax.axhline(bound, color="k", lw=1.0, ls="--")
        ax.set(ylabel=what, ylim=(-1.15, 1.15))
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=7, loc="upper center")
    axes[-1].set_xlabel("time (s)")
    v, a, j = timed.peak_ratios()
    caption = (
        f"motion {timed.duration:.3f} s; peaks of the limits: velocity {v:.3f}, "
        f"acceleration {a:.3f}, jerk {j:.3f} (dashed: the limits)"
    )
    return _save(fig, path, title, caption, dpi)
