"""Keep freed memory in the process, so the planner's short-lived arrays cost no page faults.

A check allocates and frees many arrays of a few hundred kilobytes to a few megabytes (states
by collision pairs). glibc serves blocks that large by mapping fresh pages and gives them
back when freed, so every such array pays a page fault per 4 KiB page when first written;
on a virtual machine that is a large part of the work (an element-wise subtraction of two
1500 x 250 arrays: 7.1 ms against 1.2 ms with the memory kept). Raising glibc's thresholds
(`mallopt`) keeps the freed blocks for reuse. Without glibc (macOS, musl) nothing changes.
"""

from __future__ import annotations

import ctypes
import ctypes.util

from .settings import MALLOC_MMAP_THRESHOLD, MALLOC_TRIM_THRESHOLD

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameter numbers


def keep_freed_memory() -> bool:
    """Set glibc's mmap and trim thresholds (`settings.MALLOC_*`); False where the C
    library has no `mallopt` or refuses."""
    name = ctypes.util.find_library("c")
    try:
        mallopt = ctypes.CDLL(name).mallopt
    except (OSError, AttributeError, TypeError):
        return False
    return bool(
        mallopt(_M_MMAP_THRESHOLD, MALLOC_MMAP_THRESHOLD)
        and mallopt(_M_TRIM_THRESHOLD, MALLOC_TRIM_THRESHOLD)
    )
