"""One BLAS thread while planning: `api.plan`, `multistart.plan_multistart`,
`optimizer.plan`, the IK of a pose goal, `refine.shorten`, `cartesian.plan_straight`,
`tasks.pick_and_place` and `timing.certified_timing` run with it.

The planner's matrices are small (hundreds of states by a few hundred pairs). BLAS's
second thread gains nothing on them, and on a core that another process holds it only
waits: a (337 x 7) by (7 x 401) product of the certificate took 11.7 ms with two threads and 0.13 ms
with one while the other core was busy. Side by side with the code before
(`scripts/compare_checkouts.py`, every 4th sample problem), a busy loop on the other core:
0.821 (tuning classes) and 0.610 (checking) of the time per problem at the median, 18.7
to 12.1 s in all; idle, 1.008 and 0.992. A plan also no longer depends on how many cores
the machine has (BLAS splits a product by its thread count, and rounds accordingly)."""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable
from typing import TypeVar

from threadpoolctl import ThreadpoolController

F = TypeVar("F", bound=Callable)


@functools.cache
def _controller() -> ThreadpoolController:
    """The BLAS libraries loaded by the first plan (numpy's and scipy's), found once: a
    search costs half a millisecond, a limit set and restored 0.05 ms."""
    return ThreadpoolController()


class _Limit:
    """The one-thread limit, held while any limited call runs: set by the first to enter,
    restored by the last to leave. The limit is the process's, so calls nested in one
    another (a plan's IK, `api.plan` around `plan_multistart`) or running in other
    threads share it instead of setting it again, and none restores the caller's count
    while another still runs."""

    def __init__(self):
        self.lock = threading.Lock()
        self.holders = 0
        self.limiter = None

    def __enter__(self) -> None:
        with self.lock:
            if not self.holders:
                self.limiter = _controller().limit(limits=1, user_api="blas")
            self.holders += 1

    def __exit__(self, *exc) -> None:
        with self.lock:
            self.holders -= 1
            if not self.holders:
                self.limiter.restore_original_limits()
                self.limiter = None


_LIMIT = _Limit()


def one_blas_thread(f: F) -> F:
    """f, run with the BLAS libraries limited to one thread; the caller's count is restored
    when the last limited call returns."""

    @functools.wraps(f)
    def limited(*args, **kwargs):
        with _LIMIT:
            return f(*args, **kwargs)

    return limited  # type: ignore[return-value]
