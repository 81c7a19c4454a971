"""The records of the planner loop: a run in progress, and what one evaluation found."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..cost import CostSamples, MaxPoints
from ..trajectory import KernelTrajectory, waypoint_smoothness
from ..validation import ValidationReport
from .clock import PhaseClock
from .witnesses import Witness


@dataclass(eq=False)
class Run:
    """One optimization in progress: its trajectory and what the iterations have found.
    Made by Planner.start, stepped by Planner.advance, judged by Planner.finish."""

    traj: KernelTrajectory
    prior: KernelTrajectory | None = None  # what the norm term pulls towards (None: the line)
    step: float | None = None  # lambda of this run (None: the options'); beta scales with it
    # Before the first step the meshes judge the seed (a previous certified plan) when its
    # spheres' least signed distance is at least this (m): inf never, -inf always.
    judge_seed_above: float = np.inf
    # Whether that judgment's failure counts (its collisions become correction terms, an
    # invalid seed ends the run); False: a path found by another planner is only tried as
    # it is, and if it fails, its steps go on as if it had not been judged.
    seed_failure_counts: bool = True
    # m: how deep the seed's spheres may penetrate by design (`Planner.start`); the meshes
    # also judge the run once its spheres penetrate less than `Planner.slack` of it
    grazes: float = 0.0
    damping: float = 1.0  # divides an anchored run's obstacle step (ANCHORED_DAMPING_MAX)
    nit: int = 0  # updates made
    status: str = "running"  # then success, collision or invalid
    message: str = ""
    report: ValidationReport | None = None
    elapsed: float = 0.0
    # (time, pair) of the colliding runs the mesh check found
    witnesses: list[tuple[float, int]] = field(default_factory=list)
    history: dict = field(
        default_factory=lambda: {"obstacle": [], "smooth": SmoothnessHistory(), "support": []}
    )
    support_points: list[tuple[float, int]] = field(default_factory=list)  # (time, sphere)
    clock: PhaseClock = field(default_factory=PhaseClock)

    @property
    def obstacle(self) -> float:
        """The obstacle cost at the last evaluation (inf before the first)."""
        return self.history["obstacle"][-1] if self.history["obstacle"] else np.inf


class SmoothnessHistory(Sequence[float]):
    """The smoothness metric (`waypoint_smoothness`, 100 uniform samples) of each
    trajectory a run evaluated, computed when first read: the history is for the user, and
    its samples cost a twentieth of an iteration that never reads them. The trajectories
    are immutable values, so a value read later is the one it would have been then."""

    TIMES = np.linspace(0.0, 1.0, 100)  # the metric's samples (its convention)

    def __init__(self) -> None:
        self._pending: list[KernelTrajectory] = []
        self._values: list[float] = []

    def append(self, traj: KernelTrajectory) -> None:
        """Record the trajectory of one evaluation."""
        self._pending.append(traj)

    def __len__(self) -> int:
        return len(self._values) + len(self._pending)

    def __getitem__(self, k):
        if self._pending:
            self._values += [waypoint_smoothness(t(self.TIMES)) for t in self._pending]
            self._pending.clear()
        return self._values[k]

    def __eq__(self, other) -> bool:
        return isinstance(other, Sequence) and list(self) == list(other)

    def __repr__(self) -> str:
        return f"SmoothnessHistory({list(self)!r})"


@dataclass(frozen=True)
class Evaluation:
    """The costs of a run's trajectory at one iteration (Planner._evaluate), which the
    step that follows descends (Planner._update)."""

    costs: CostSamples  # the workspace cost at the sample times costs.t
    Q: np.ndarray  # (S, D): the configurations at costs.t
    witnesses: list[Witness]  # the run's witnessed pairs, their distances now
    value: float  # the reduced obstacle cost (the history's entry)
    points: MaxPoints | None = None  # cost "max": the max-violation points
    rows: np.ndarray | None = None  # other costs: the rows of costs.t at the cost times
    speed: np.ndarray | None = None  # other costs: |xi'| at the cost times
