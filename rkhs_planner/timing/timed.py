"""The timed trajectory: samples in seconds with exact derivatives, and its JSON records."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from ..result import PlanResult

MAX_ORDER = 3  # jerk: the highest derivative a timed trajectory holds


class PeakRatios(NamedTuple):
    """Largest |v|/v_max, |a|/a_max and |j|/j_max over all joints and grid times."""

    velocity: float
    acceleration: float
    jerk: float


def peak_ratio(x: np.ndarray, limit: np.ndarray) -> float:
    """The largest |x| / limit over all samples and joints (0 for no samples)."""
    return float(np.max(np.abs(x) / limit)) if x.size else 0.0


@dataclass(frozen=True)
class TimedTrajectory:
    """A trajectory in seconds on a dense uniform grid, with exact derivatives there.

    `path_parameter` is s(t), the position along the input path (for a KernelTrajectory its
    normalized time; for waypoints the spline parameter). `path_deviation` (rad) is the
    largest joint-space distance between the timed path and the input path: from the
    polyline for waypoints, from path(s) at the same s for a callable. `optimal_duration`
    is TOPP-RA's time-optimal duration under velocity and acceleration alone,
    `smoothing_window` the averaging width w and `time_scale` the uniform stretch k, so
    duration = k (optimal_duration + w). `evaluator` maps times to (s, q, v, a, j) exactly.

    A `Trajectory` (`trajectory(t, order)`, `start`, `goal`, `sample`) whose time runs in
    seconds over [0, duration] instead of normalized over [0, 1].
    """

    times: np.ndarray  # (n,) s
    positions: np.ndarray  # (n, D) rad
    velocities: np.ndarray  # (n, D) rad/s
    accelerations: np.ndarray  # (n, D) rad/s^2
    jerks: np.ndarray  # (n, D) rad/s^3
    path_parameter: np.ndarray  # (n,)
    velocity_limit: np.ndarray
    acceleration_limit: np.ndarray
    jerk_limit: np.ndarray
    path_deviation: float = 0.0
    optimal_duration: float = 0.0
    smoothing_window: float = 0.0
    time_scale: float = 1.0
    evaluator: Callable[[np.ndarray], tuple[np.ndarray, ...]] | None = field(
        default=None, repr=False, compare=False
    )

    @property
    def duration(self) -> float:
        """Motion time in seconds."""
        return float(self.times[-1])

    @property
    def start(self) -> np.ndarray:
        """The configuration at time 0."""
        return self.positions[0]

    @property
    def goal(self) -> np.ndarray:
        """The configuration at the end of the motion."""
        return self.positions[-1]

    def peak_ratios(self) -> PeakRatios:
        """The largest |v|/v_max, |a|/a_max, |j|/j_max on the grid (each at most 1)."""
        return PeakRatios(
            peak_ratio(self.velocities, self.velocity_limit),
            peak_ratio(self.accelerations, self.acceleration_limit),
            peak_ratio(self.jerks, self.jerk_limit),
        )

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(s, q, v, a, j) at times t in seconds; before 0 and after the end it is at rest."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self.evaluator is not None:
            return self.evaluator(t)
        # no exact evaluator (a single state at rest, or rebuilt by hand): interpolate
        cols = (self.positions, self.velocities, self.accelerations, self.jerks)
        s = np.interp(t, self.times, self.path_parameter)
        return (s, *(_interp_rows(t, self.times, c) for c in cols))

    def __call__(self, t, order: int = 0) -> np.ndarray:
        """Positions (order 0), velocities (1), accelerations (2) or jerks (3) at times t in
        seconds, (len(t), D)."""
        if order not in range(MAX_ORDER + 1):
            raise ValueError(f"a timed trajectory has derivatives of order 0 to 3, not {order}")
        return self.evaluate(t)[1 + order]

    def sample(self, n: int = 100) -> tuple[np.ndarray, np.ndarray]:
        """n uniform times on [0, duration] and the configurations there."""
        t = np.linspace(0.0, self.duration, n)
        return t, self(t)

    def to_dict(self, n: int | None = None) -> dict:
        """JSON-ready record in seconds: the returned grid, or n uniform samples."""
        if n is None:
            t, s = self.times, self.path_parameter
            q, v, a = self.positions, self.velocities, self.accelerations
        else:
            t = np.linspace(0.0, self.duration, n)
            s, q, v, a, _ = self.evaluate(t)
        return {
            "time_unit": "s",
            "t": t.tolist(),
            "q": q.tolist(),
            "dq": v.tolist(),
            "ddq": a.tolist(),
            "s": s.tolist(),
            "motion_time_s": self.duration,
            "peak_ratios": self.peak_ratios()._asdict(),
            "limits": {
                "velocity": self.velocity_limit.tolist(),
                "acceleration": self.acceleration_limit.tolist(),
                "jerk": self.jerk_limit.tolist(),
            },
            "path_deviation_rad": self.path_deviation,
            "timing": {
                "method": "toppra (TOPP-RA), moving-average re-timing, uniform time scaling",
                "optimal_duration_s": self.optimal_duration,
                "smoothing_window_s": self.smoothing_window,
                "time_scale": self.time_scale,
            },
        }


def _interp_rows(t: np.ndarray, times: np.ndarray, values: np.ndarray) -> np.ndarray:
    if len(times) == 1:
        return np.repeat(values[:1], len(t), axis=0)
    return np.stack([np.interp(t, times, values[:, d]) for d in range(values.shape[1])], axis=1)


def timed_result_dict(
    result: PlanResult, timed: TimedTrajectory, n: int | None = None, certificate=None
) -> dict:
    """The plan's JSON record with the samples in seconds (time_unit "s"): the kernel's
    support times stay normalized, and "s" maps each sample back to normalized time. With
    the timed samples' `certificate` (`certified_timing`), its certified clearance."""
    out = result.to_dict()
    out.update(timed.to_dict(n))
    if certificate is not None:
        out["certified_clearance_m"] = float(certificate.certified_clearance)
        out["min_clearance_m"] = float(certificate.min_clearance)
        out["certified"] = "the timed samples as written, linear in between"
    return out


def save_timed_json(
    path: str | Path,
    result: PlanResult,
    timed: TimedTrajectory,
    n: int | None = None,
    certificate=None,
) -> None:
    """Write the timed trajectory file: the plan's record with "t" in seconds, q, dq, ddq,
    "motion_time_s", the peak ratios and the limits used."""
    record = timed_result_dict(result, timed, n, certificate)
    Path(path).write_text(json.dumps(record, indent=1))
