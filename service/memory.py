"""Freed memory goes back to the operating system (glibc's malloc only; elsewhere a no-op).

glibc raises its mmap threshold each time a large mmapped block is freed, up to 32 MiB, so
after one big request the next terrains (tens of MB each) come from the heap and its
per-thread arenas, and RSS stays at its peak long after the burst (measured: the server at
433 MiB 10 s after sixteen 4-million-cell scenarios, 205 MiB idle). A fixed threshold keeps
every block over 1 MiB in its own mapping, returned when freed; two arenas bound the rest."""

from __future__ import annotations

import ctypes
import ctypes.util

M_MMAP_THRESHOLD = -3
M_ARENA_MAX = -8


def return_freed_memory() -> bool:
    """Set glibc's mmap threshold to 1 MiB (fixed) and its arenas to 2; False if not glibc."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        return bool(libc.mallopt(M_MMAP_THRESHOLD, 1 << 20) and libc.mallopt(M_ARENA_MAX, 2))
    except (OSError, AttributeError):
        return False
