"""Two cores for the cost kernel: each population is shared with a helper thread.

Placing a population's samples and scoring it (:func:`planner.problem._placed_terms`) is about
half of a plan's time, and each individual is scored on its own, so :func:`share` cuts the
population into ``CHUNKS`` chunks, which the calling thread and one helper thread take one by
one while the kernel runs without the GIL (numba ``nogil``).  The results are the same to the
bit, whoever scores which individual.  A thread whose core is taken (a busy machine, or a
virtual CPU the host is running something else on) holds up one chunk at most, not half the
population, and if the helper has not started by the time the chunks are gone, the caller
does not wait for it.

Why a Python thread and not numba's ``parallel=True``: a ``prange`` build is a second
compilation of the kernel (14 s more on the first, cold run) and needs a thread-safe layer
(OpenMP or TBB; ``workqueue`` aborts the process when two Python threads launch at once, and
here it was slower than one thread).  GNU OpenMP terminates the child of a ``fork`` that
launches after its parent did, and left to spin, two plans side by side on two cores took 1.4
to 25 s each instead of 0.5 s.  A helper thread blocks while it waits, and a forked child
starts its own.

What it buys (``benchmarks/plan_time.py``, the shipped scenario, 20 000 FEs, on this 2-vCPU
machine, whose speed moved by 20 % from one hour to the next, medians of 10-20 plans, the ways
alternating): a plan shared in halves took 0.380 s against 0.434 s in one thread, and 0.490 s
against 0.453 s in a round where the helper's vCPU was slow; shared in chunks, in a slower
hour, 0.437-0.506 s against 0.464-0.515 s in one thread, lower in 5 rounds of 6.  Two plans
side by side on the two cores took 0.51-0.54 s each against 0.44-0.47 s in one thread (halves
then, not chunks): the hand-overs cost more than they save when the other core is busy.  So the
kernel runs in one thread for a population under ``MIN_SHARED``, on a machine with one core,
with ``UAVPLAN_KERNEL_THREADS=1`` in the environment, and after :func:`one_thread`, which a
pool whose worker processes are the parallelism (the experiment's runs, the benchmarks) calls
in each worker, as it keeps BLAS to one thread.  The service's workers keep the helper (a
single request is the common case); an operator whose workers are all busy most of the time can
set the variable.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

MIN_SHARED = 8  # individuals: below this the hand-over costs more than it saves
CHUNKS = 8  # per population: a thread that is slow to run (its core busy) holds up one at most

_lock = threading.Lock()
_helper: ThreadPoolExecutor | None = None  # a pool of one thread, made on first use
_cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
# UAVPLAN_KERNEL_THREADS=1 keeps the kernel in the calling thread, for a user's own pool
_enabled = (_cores or 1) > 1 and os.environ.get("UAVPLAN_KERNEL_THREADS") != "1"


def share(work, count: int) -> None:
    """``work(first, stop)`` over ``range(count)`` in chunks, which this thread and the helper
    thread take one by one until none is left, or all here (see the module's docstring)."""
    if count < MIN_SHARED or not _enabled:
        work(0, count)
        return
    size = -(-count // CHUNKS)
    firsts = iter(range(0, count, size))  # each next() is one call under the GIL: no chunk twice

    def take_chunks():
        for first in firsts:
            work(first, min(first + size, count))

    job = _executor().submit(take_chunks)
    try:
        take_chunks()
    finally:
        taken_back = job.cancel()  # the helper never started: it had no core to run on
    if not taken_back:
        job.result()


def one_thread() -> None:
    """Run :func:`share`'s work in the calling thread from now on, in this process."""
    global _enabled
    _enabled = False


def pool_initializer(workers: int):
    """The initializer of a pool of ``workers`` processes that are the parallelism themselves:
    :func:`one_thread` where there are two or more, else None."""
    return one_thread if workers > 1 else None


def _executor() -> ThreadPoolExecutor:
    global _helper
    with _lock:
        if _helper is None:
            _helper = ThreadPoolExecutor(1, thread_name_prefix="uavplan-kernel")
        return _helper


def _forget_helper() -> None:
    """In a forked child: the parent's pool came along without its thread (and maybe with the
    lock held), so the child makes its own."""
    global _helper, _lock
    _helper, _lock = None, threading.Lock()


os.register_at_fork(after_in_child=_forget_helper)
