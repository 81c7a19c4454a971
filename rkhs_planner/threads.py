"""One BLAS thread while planning: `api.plan`, `multistart.plan_multistart`,
`optimizer.plan`, the IK of a pose goal and `timing.certified_timing` run with it.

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
from collections.abc import Callable
from typing import TypeVar

from threadpoolctl import ThreadpoolController

F = TypeVar("F", bound=Callable)


@functools.cache
def _controller() -> ThreadpoolController:
    """The BLAS libraries loaded by the first plan (numpy's and scipy's), found once: a
    search costs half a millisecond, a limit set and restored 0.05 ms."""
    return ThreadpoolController()


def one_blas_thread(f: F) -> F:
    """f, run with the BLAS libraries limited to one thread; the caller's count is restored
    after it."""

    @functools.wraps(f)
    def limited(*args, **kwargs):
        with _controller().limit(limits=1, user_api="blas"):
            return f(*args, **kwargs)

    return limited  # type: ignore[return-value]
