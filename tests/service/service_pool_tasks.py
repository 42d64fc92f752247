"""Trivial task functions for the pool unit tests (imported by the spawned workers)."""

import time

from uavplan.planner.errors import UserError


def count(n: int, delay_s: float, progress=None) -> int:
    for i in range(n):
        time.sleep(delay_s)
        if progress is not None:
            progress(i + 1, n)
    return n


def refuse(progress=None):
    raise UserError("widget.size: must be positive")
