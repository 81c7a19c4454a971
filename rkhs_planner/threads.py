"""One BLAS thread while planning: `api.plan`, the IK of a pose goal and
`timing.certified_timing` run with it.

The planner's matrices are small (hundreds of states by a few hundred pairs). BLAS's
second thread gains nothing on them, and on a core that another process holds it only
waits. On 66 sample problems, one warm process with a busy loop on the other core, one
BLAS thread took 74 and 94 ms a plan on average against 102 and 108 ms with two, 90th
percentile 173 and 215 ms against 273 and 277 ms; on an idle machine the two were within
the noise (`OPENBLAS_NUM_THREADS`=1 against 2, alternating)."""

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
