"""Caches bounded in bytes, not entries: one scenario can be a thousand times another's size
(a 4-million-cell terrain is 32 MB; the shipped scenarios a few KB)."""

from __future__ import annotations

import sys
import threading
from collections import OrderedDict

import numpy as np


def deep_sizeof(obj) -> int:
    """Bytes held by ``obj`` and everything it references (each object counted once):
    containers, pydantic models and dataclasses by their ``__dict__``, numpy arrays by their
    buffer."""
    seen: set[int] = set()
    total = 0
    stack = [obj]
    while stack:
        item = stack.pop()
        if id(item) in seen:
            continue
        seen.add(id(item))
        total += sys.getsizeof(item)  # an array's includes its buffer, if it owns one
        if isinstance(item, np.ndarray):
            continue
        if isinstance(item, dict):
            stack.extend(item.keys())
            stack.extend(item.values())
        elif isinstance(item, list | tuple | set | frozenset):
            stack.extend(item)
        elif hasattr(item, "__dict__") and not isinstance(item, type):
            stack.append(item.__dict__)
    return total


class ByteBudgetCache:
    """Least recently used entries go first once the entries' sizes pass ``budget`` bytes.
    An entry larger than the whole budget is not kept. Thread-safe."""

    def __init__(self, budget: int, sizeof=deep_sizeof):
        self.budget = budget
        self.sizeof = sizeof
        self.bytes = 0
        self._items: OrderedDict = OrderedDict()
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._items)

    def get(self, key):
        with self._lock:
            if key not in self._items:
                return None
            self._items.move_to_end(key)
            return self._items[key][0]

    def put(self, key, value) -> None:
        size = self.sizeof(value)
        with self._lock:
            if key in self._items:
                self.bytes -= self._items.pop(key)[1]
            if size > self.budget:
                return
            self._items[key] = (value, size)
            self.bytes += size
            while self.bytes > self.budget:
                self.bytes -= self._items.popitem(last=False)[1][1]
