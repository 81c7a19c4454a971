"""The outcome of a plan, in the spirit of scipy.optimize.OptimizeResult."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .settings import OUTPUT_SAMPLES
from .trajectory import KernelTrajectory, waypoint_smoothness
from .validation import ValidationReport

if TYPE_CHECKING:
    from .refine import Refinement


@dataclass
class PlanResult:
    """Trajectory, per-iteration history, timings and the verdict of the dense check.

    `success` is true only when the dense exact check passed; otherwise `message` says why.
    `status` is "success", "collision" (the check found one), "invalid_trajectory" (it
    failed without a collision: outside the joint limits, off the start or goal) or, from
    the optimizer and the multi-start only, "time_limit"; a straight hand motion
    (`cartesian.plan_straight`) gives "success" or "collision", and RRT-Connect
    (`SamplingResult.to_plan_result`) "stopped" where its search found no path.
    """

    success: bool
    status: str
    message: str
    trajectory: KernelTrajectory
    joint_names: tuple[str, ...]
    nit: int = 0
    obstacle_cost: list[float] = field(default_factory=list)
    # per evaluation; an optimizer run's is computed when first read (`SmoothnessHistory`)
    smoothness: Sequence[float] = field(default_factory=list)
    support_size: list[int] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    planning_time: float = 0.0
    validation: ValidationReport | None = None
    support_points: list[tuple[float, int]] = field(default_factory=list)
    seeds_tried: int = 1
    seed_kind: str = "straight"
    total_iterations: int | None = None  # of every run (multi-start); None: `nit`
    refinement: Refinement | None = None  # what `refine.shorten` did; None: it did not run
    # wall seconds of the multi-start's phases that ran, in order (`plan_multistart`)
    phases: dict[str, float] = field(default_factory=dict)

    @property
    def min_clearance(self) -> float:
        """Smallest robot-scene distance over the checked states (m); NaN if unchecked."""
        return self.validation.min_clearance if self.validation else float("nan")

    def sample(self, n: int = OUTPUT_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
        """n uniform normalized times and the trajectory's configurations there."""
        return self.trajectory.sample(n)

    def final_smoothness(self) -> float:
        """The common smoothness metric (`waypoint_smoothness`) of 100 uniform samples."""
        return waypoint_smoothness(self.sample(OUTPUT_SAMPLES)[1])

    def summary(self) -> str:
        """A few lines for a person: status, iterations, times, clearances, smoothness."""
        return (
            f"status: {self.status}"
            + (f" ({self.message})" if self.message else "")
            + f"\niterations: {self.nit}"
            + ("" if self.total_iterations is None else f" ({self.total_iterations} in all runs)")
            + f"\nplanning time: {self.planning_time * 1e3:.1f} ms"
            + f"\nminimum clearance: {self.min_clearance * 1e3:.1f} mm"
            + f" (certified over the motion: {self.certified_clearance * 1e3:.2f} mm)"
            + f"\nsmoothness: {self.final_smoothness():.3f}"
            + f"\nsupport size: {self.trajectory.support_size}"
            + f"\nseed: {self.seed_kind} ({self.seeds_tried} tried)"
        )

    @property
    def certified_clearance(self) -> float:
        """Certified lower bound on the robot-scene distance over the continuous motion of
        the written polyline (m); NaN unless the plan succeeded."""
        return self.validation.certified_clearance if self.validation else float("nan")

    def path(self, n: int = OUTPUT_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
        """The motion a user executes: for a success, the certified polyline's vertices
        (normalized times, states; linear in between); otherwise n uniform samples."""
        v = self.validation
        if self.success and v is not None and v.path_states is not None:
            return v.path_times, v.path_states
        return self.sample(n)

    def to_dict(self, n: int = OUTPUT_SAMPLES) -> dict:
        """The JSON record of the plan: the motion (`path`), its verdict and history."""
        t, q = self.path(n)
        traj = self.trajectory
        return {
            "joint_names": list(self.joint_names),
            "time_unit": "normalized",
            "t": t.tolist(),
            "q": q.tolist(),
            "status": self.status,
            "message": self.message,
            "planning_time_s": self.planning_time,
            "iterations": self.nit,
            "min_clearance_m": _number(self.min_clearance),
            "certified_clearance_m": _number(self.certified_clearance),
            "interpolation": "linear",
            "smoothness": self.final_smoothness(),
            "obstacle_cost": self.obstacle_cost,
            "smoothness_history": list(self.smoothness),
            "support_size_history": self.support_size,
            "timings_s": self.timings,
            "phases_s": self.phases,
            "seeds_tried": self.seeds_tried,
            "seed_kind": self.seed_kind,
            "refinement": self.refinement.to_dict() if self.refinement else None,
            "kernel": {
                "support_times": traj.times.tolist(),
                "coefficients": traj.coeffs.tolist(),
            },
        }

    def save_json(self, path: str | Path, n: int = OUTPUT_SAMPLES) -> None:
        """Write `to_dict` as a JSON file."""
        Path(path).write_text(json.dumps(self.to_dict(n), indent=1))


def _number(x: float) -> float | None:
    return None if np.isnan(x) else float(x)
