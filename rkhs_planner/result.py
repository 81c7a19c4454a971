"""The outcome of a plan, in the spirit of scipy.optimize.OptimizeResult."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .trajectory import KernelTrajectory, waypoint_smoothness
from .validation import ValidationReport

OUTPUT_SAMPLES = 100


@dataclass
class PlanResult:
    """Trajectory, per-iteration history, timings and the verdict of the dense check.

    `success` is true only when the dense exact check passed; otherwise `message` says why.
    """

    success: bool
    status: str  # "success", "collision", "invalid_trajectory" or "stopped"
    message: str
    trajectory: KernelTrajectory
    joint_names: tuple[str, ...]
    nit: int = 0
    obstacle_cost: list[float] = field(default_factory=list)
    smoothness: list[float] = field(default_factory=list)
    support_size: list[int] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    planning_time: float = 0.0
    validation: ValidationReport | None = None
    support_points: list[tuple[float, int]] = field(default_factory=list)
    seeds_tried: int = 1
    seed_kind: str = "straight"

    @property
    def min_clearance(self) -> float:
        return self.validation.min_clearance if self.validation else float("nan")

    def sample(self, n: int = OUTPUT_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
        return self.trajectory.sample(n)

    def final_smoothness(self) -> float:
        return waypoint_smoothness(self.sample(OUTPUT_SAMPLES)[1])

    def summary(self) -> str:
        return (
            f"status: {self.status}"
            + (f" ({self.message})" if self.message else "")
            + f"\niterations: {self.nit}\nplanning time: {self.planning_time * 1e3:.1f} ms"
            + f"\nminimum clearance: {self.min_clearance * 1e3:.1f} mm"
            + f"\nsmoothness: {self.final_smoothness():.3f}"
            + f"\nsupport size: {self.trajectory.support_size}"
            + f"\nseed: {self.seed_kind} ({self.seeds_tried} tried)"
        )

    def to_dict(self, n: int = OUTPUT_SAMPLES) -> dict:
        t, q = self.sample(n)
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
            "min_clearance_m": None if np.isnan(self.min_clearance) else self.min_clearance,
            "smoothness": self.final_smoothness(),
            "obstacle_cost": self.obstacle_cost,
            "smoothness_history": self.smoothness,
            "support_size_history": self.support_size,
            "timings_s": self.timings,
            "seeds_tried": self.seeds_tried,
            "seed_kind": self.seed_kind,
            "kernel": {
                "support_times": traj.times.tolist(),
                "coefficients": traj.coeffs.tolist(),
            },
        }

    def save_json(self, path: str | Path, n: int = OUTPUT_SAMPLES) -> None:
        Path(path).write_text(json.dumps(self.to_dict(n), indent=1))
