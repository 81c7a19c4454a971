"""Wall-clock helpers of the planner: time per phase, and deadlines from time limits."""

from __future__ import annotations

import time

from ..problem import time_limit_seconds


class PhaseClock:
    """Accumulates wall time per named phase (kinematics, distance, validation, ...)."""

    def __init__(self):
        self.total: dict[str, float] = {}
        self._t = time.perf_counter()

    def resume(self) -> None:
        """Start timing afresh (time spent elsewhere is not this clock's)."""
        self._t = time.perf_counter()

    def lap(self, name: str) -> None:
        """Add the time since the last lap (or resume) to phase `name`."""
        now = time.perf_counter()
        self.total[name] = self.total.get(name, 0.0) + now - self._t
        self._t = now


def deadline_after(t0: float, *limits: float | None) -> float | None:
    """The time.perf_counter() value `min(limits)` seconds after t0 (None without limits)."""
    given = [time_limit_seconds(x) for x in limits if x is not None]
    return t0 + min(given) if given else None


def is_past(deadline: float | None) -> bool:
    """Whether the time.perf_counter() value `deadline` has passed (never, for None)."""
    return deadline is not None and time.perf_counter() > deadline


def seconds_left(deadline: float | None) -> float | None:
    """Seconds to `deadline` (None without one; at least a microsecond)."""
    if deadline is None:
        return None
    return max(deadline - time.perf_counter(), 1e-6)
