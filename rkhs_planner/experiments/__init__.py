"""The experiments of "Functional Gradient Motion Planning in Reproducing Kernel Hilbert
Spaces", reproduced, with our figures set beside the paper's.

Experiments:
  kernels          3-DoF planar arm, random scenes of 12 circles, fixed start and goal, 4
                   max-violation points, 10 iterations: obstacle cost and smoothness per
                   iteration for the Gaussian RBF, Laplacian RBF (widths 0.1 and 1),
                   B-spline and waypoint kernels, at equal lambda and at equal progress per
                   iteration; paired t-tests against waypoints at the last iteration.
  large_steps      the point robot's maze: iterations to a collision-free path for the
                   Gaussian RBF with large steps and waypoints with large, small and
                   equal-progress steps, a sweep over the step size, every kernel's profile
                   after one step, and 5 large steps on the random arm scenes.
  max_vs_integral  the arc-length integral cost of trajectories optimized for the max cost
                   against CHOMP's integral (5 large steps), and of the 20-point
                   Gauss-Legendre cost against the max cost (10 iterations).
  countertop       the Panda's counter-top problem: CHOMP against the Gaussian RBF with one
                   max point after 10 and 25 iterations, end-effector traces, collision status.

Every experiment writes NAME.png, NAME.md (our numbers beside the paper's, with a plain
agrees/disagrees column) and NAME.json (the raw numbers); README.md gathers the tables.
Random scene k of a sweep is `rkhs_planner.planar.random_scene(seed + k)`. No parameter
was tuned to make our numbers agree with the paper's: every setting is either the paper's,
the planner's default, or stated before the run. The numbers are deterministic and do not
depend on the number of worker processes.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from .countertop import experiment_countertop
from .kernels import experiment_kernels
from .large_steps import experiment_large_steps
from .max_vs_integral import experiment_max_vs_integral
from .scale import Scale
from .tables import describe_seeds, scene_seeds, write_index

EXPERIMENTS = ("kernels", "large_steps", "max_vs_integral", "countertop")
RUNNERS: dict[str, Callable[[Path, Scale, int], str]] = {
    "kernels": experiment_kernels,
    "large_steps": experiment_large_steps,
    "max_vs_integral": experiment_max_vs_integral,
    "countertop": experiment_countertop,
}


def reproduce(names: Sequence[str], out: Path, scale: Scale, seed: int, command: str) -> None:
    """Run the experiments `names` into `out` (tables on stdout, progress and timings on
    stderr) and write the index README, which names `command`."""
    out.mkdir(parents=True, exist_ok=True)
    seeds = scene_seeds(seed, scale.n_scenes)
    print(f"seed {seed}: scenes {describe_seeds(seeds)}; {', '.join(names)}", file=sys.stderr)
    for name in names:
        t0 = time.perf_counter()
        print(RUNNERS[name](out, scale, seed))
        print(f"{name}: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    write_index(out, EXPERIMENTS, command)


__all__ = ["EXPERIMENTS", "RUNNERS", "Scale", "reproduce"]
