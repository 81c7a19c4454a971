"""The shared run helper: plan one problem and score it with the common metrics, the
problems and kernels the experiments compare, and a process pool for the sweeps.

The common metrics are the package's: `path_cost` (the arc-length integral of the
workspace cost, margin 0.04 m) for obstacle cost and `waypoint_smoothness` on 100 uniform
samples for smoothness.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from ..cost import WorkspaceCost, path_cost
from ..kernels import Kernel
from ..optimizer import PlannerOptions, make_kernel, plan
from ..planar import (
    ARM_GOAL,
    ARM_START,
    MAZE_GOAL,
    MAZE_START,
    maze_scene,
    planar_arm,
    point_robot,
    random_scene,
)
from ..problem import Problem
from ..progress import Progress
from ..trajectory import KernelTrajectory, waypoint_smoothness

LARGE_STEP = PlannerOptions().step  # lambda of a "large" step: the planner's default
SMALL_STEP = 4.0 * LARGE_STEP  # a step four times smaller
WIDE = 1.0  # the paper's "large width" of the Laplacian: the whole trajectory's time span
N_SAMPLES = 100  # uniform samples of the common smoothness metric
FINE_SAMPLES = 1000  # samples on which a kink's cost shows


@dataclass(frozen=True)
class KernelChoice:
    """One kernel of the comparisons: its label, plot colour and planner settings."""

    label: str
    colour: str
    kernel: str
    width: float | None = None  # None: the planner's default width

    def options(self, **changes) -> PlannerOptions:
        """The planner's options with this kernel and `changes`."""
        width = {} if self.width is None else {"width": self.width}
        return PlannerOptions(kernel=self.kernel, **width, **changes)


KERNELS = {
    "gaussian": KernelChoice("Gaussian RBF", "C1", "gaussian"),
    "laplacian": KernelChoice("Laplacian RBF (width 0.1)", "C2", "laplacian"),
    "laplacian_wide": KernelChoice(f"Laplacian RBF (width {WIDE:g})", "C3", "laplacian", WIDE),
    "bspline": KernelChoice("B-spline", "C4", "bspline"),
    "waypoints": KernelChoice("Waypoints", "C0", "waypoints"),
}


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
class Outcome:
    """One plan: the final trajectory, the dense-check verdict, the common metrics (per
    iteration when recorded, index 0 the straight line; else straight line and end), and
    how far the first step moved the trajectory; the final smoothness also on 1000 samples."""

    trajectory: KernelTrajectory
    ok: bool
    status: str
    nit: int
    obstacle: list[float] = field(default_factory=list)
    smoothness: list[float] = field(default_factory=list)
    snapshots: dict[int, np.ndarray] = field(default_factory=dict)  # iteration -> (100, D)
    no_step: bool = False  # the straight line was clear of the margin: nothing to do
    first_move: float = float("nan")  # max over t of |xi_1(t) - xi_0(t)| (joint space)
    fine_smoothness: float = float("nan")  # of the final trajectory on FINE_SAMPLES samples

    @property
    def final_obstacle(self) -> float:
        """The obstacle cost of the final trajectory."""
        return self.obstacle[-1]

    @property
    def final_smoothness(self) -> float:
        """The smoothness of the final trajectory."""
        return self.smoothness[-1]

    def iterations_text(self) -> str:
        """'N' when the plan passed, else 'not within N (status)'."""
        return f"{self.nit}" if self.ok else f"not within {self.nit} ({self.status})"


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


def measure(
    problem: Problem, options: PlannerOptions, record: bool = True, keep: Iterable[int] = ()
) -> Outcome:
    """Plan and measure with the common metrics.

    With `record`, the trajectory is scored after every update (the curves here all use
    the max cost); without, only the final trajectory is. The trajectories of the
    iterations in `keep` are stored as 100 uniform samples; the first step's reach is
    always measured.
    """
    workspace = workspace_of(problem, options)
    line = KernelTrajectory.straight(problem.start, problem.goal, None)
    Q0 = line.sample(N_SAMPLES)[1]
    obstacle, smooth = [path_cost(workspace, line)], [waypoint_smoothness(Q0)]
    keep = set(keep)
    snapshots = {0: Q0} if 0 in keep else {}
    first = []

    def callback(it: int, traj: KernelTrajectory, info: dict) -> None:
        if not (record or it == 0 or it + 1 in keep):
            return
        Q = traj.sample(N_SAMPLES)[1]
        if it == 0:
            first.append(float(np.linalg.norm(Q - Q0, axis=1).max()))
        if it + 1 in keep:
            snapshots[it + 1] = Q
        if record:
            while len(obstacle) < it + 1:  # iterations that only re-validated changed nothing
                obstacle.append(obstacle[-1])
                smooth.append(smooth[-1])
            obstacle.append(path_cost(workspace, traj))
            smooth.append(waypoint_smoothness(Q))

    result = plan(problem, options, callback)
    traj = result.trajectory
    if not record:
        Q = traj.sample(N_SAMPLES)[1]
        obstacle.append(path_cost(workspace, traj))
        smooth.append(waypoint_smoothness(Q))
    no_step = not np.any(traj.coeffs)  # the straight line was never changed
    first_move = first[0] if first else float("nan")
    return Outcome(
        traj,
        result.success,
        result.status,
        result.nit,
        obstacle,
        smooth,
        snapshots,
        no_step,
        first_move,
        waypoint_smoothness(traj.sample(FINE_SAMPLES)[1]),
    )


class Score(NamedTuple):
    """A plan's final obstacle cost and smoothness, its verdict and its first step's reach."""

    obstacle: float
    smoothness: float
    ok: bool
    first_move: float


def final_scores(problem: Problem, options: dict[str, PlannerOptions]) -> dict:
    """The Score of each options' plan on `problem` (no per-iteration recording), and
    under "no_step" whether the straight line needed no step in any of them."""
    out = {"no_step": False}
    for key, o in options.items():
        r = measure(problem, o, record=False)
        out[key] = Score(r.final_obstacle, r.final_smoothness, r.ok, r.first_move)
        out["no_step"] = out["no_step"] or r.no_step
    return out


def gather(results: list[dict], keys) -> tuple[dict, dict, dict]:
    """From final_scores over scenes: obstacle costs and smoothness (arrays over scenes)
    and collision-free counts, per key."""
    cost = {k: np.array([r[k].obstacle for r in results]) for k in keys}
    smooth = {k: np.array([r[k].smoothness for r in results]) for k in keys}
    ok = {k: int(sum(r[k].ok for r in results)) for k in keys}
    return cost, smooth, ok


def progress_ratio(move: float, reference: float) -> float:
    """How far a kernel's first step moved the trajectory relative to the Gaussian's
    (1 where either did not move: nothing to match)."""
    if not (np.isfinite(move) and np.isfinite(reference)) or move <= 0 or reference <= 0:
        return 1.0
    return move / reference


def equal_progress(options: PlannerOptions, ratio: float) -> PlannerOptions:
    """`options` with lambda and beta both scaled by `ratio` (a kernel's first-step reach
    over the Gaussian's): its first step then moves the trajectory as far as the
    Gaussian's, and every step shrinks f by the same factor 1 - beta / lambda. The same as
    scaling the kernel by 1 / ratio; the planner scales a run's own step the same way."""
    return replace(options, step=options.step * ratio, beta=options.beta * ratio)


_ARM = None


def arm_problem(seed: int) -> Problem:
    """The planar arm in random scene `seed`, fixed start and goal (one robot per process)."""
    global _ARM
    if _ARM is None:
        _ARM = planar_arm()
    return Problem(_ARM, random_scene(seed), ARM_START, ARM_GOAL, name=f"random{seed}")


def maze_problem() -> Problem:
    """The point robot in the maze, start and goal on either side."""
    return Problem(point_robot(), maze_scene(), MAZE_START, MAZE_GOAL, name="maze")


def deepest_penetration(problem: Problem, traj, n: int = 400) -> float:
    """Largest penetration (m, >= 0) of any body sphere into the scene along the trajectory."""
    robot = problem.robot
    C = robot.sphere_centers(traj(np.linspace(0.0, 1.0, n)))
    d, _, _ = problem.scene.sphere_distances(C, robot.spheres.radius)
    return float(max(-d.min(), 0.0))


def scalar_kernel(options: PlannerOptions) -> Kernel:
    """The scalar kernel k of the planner's k(t, t') B for these options."""
    return make_kernel(arm_problem(0), options).scalar


def kernel_peak(options: PlannerOptions) -> float:
    """k(1/2, 1/2): how far a unit push at mid-time moves xi there."""
    return float(scalar_kernel(options)(0.5, 0.5)[0, 0])


def unit_bump_smoothness(options: PlannerOptions, n: int = N_SAMPLES, at: float = 0.5) -> float:
    """waypoint_smoothness of one kernel section k(., at), ends held at zero, scaled to unit
    height, on n samples: what a unit displacement costs in the common smoothness metric
    (a kink costs more the finer the samples, a smooth bump does not)."""
    t = np.linspace(0.0, 1.0, n)
    f = scalar_kernel(options)(t, at)[:, 0]
    f = f - (f[0] + (f[-1] - f[0]) * t)
    return waypoint_smoothness((f / np.abs(f).max())[:, None])
