"""Models built once and shared: a value derived from immutable inputs, known by their
identities, is kept for the next caller that asks with the same ones."""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

from .settings import SHARED_MODELS

T = TypeVar("T")


class Recent(Generic[T]):
    """The values of the `size` most recently asked-for keys, each built once. A kept value
    should hold the objects whose identities make its key, so that those stay theirs."""

    def __init__(self, size: int = SHARED_MODELS):
        self.size = size
        self._kept: OrderedDict[Hashable, T] = OrderedDict()
        self._lock = threading.RLock()  # a background sampler builds models too

    def get(self, key: Hashable, build: Callable[[], T]) -> T:
        """The value kept for `key`, else `build()`, kept (dropping the least recent)."""
        with self._lock:
            value = self._kept.get(key)
            if value is None:
                value = self._kept[key] = build()
                while len(self._kept) > self.size:
                    self._kept.popitem(last=False)
            self._kept.move_to_end(key)
            return value
