"""Two cores for the cost kernel: half of each population is scored on a helper thread.

Placing a population's samples and scoring it (:func:`planner.problem._placed_terms`) is about
half of a plan's time, and each individual is scored on its own, so :func:`share` runs the
kernel, which releases the GIL (numba ``nogil``), on the first half of the population here and
on the second half on one helper thread.  The results are the same to the bit, whoever scores
which individual.  If the helper has not started by the time the first half is done (it has
no core to run on), the caller takes the second half back.

Why a Python thread and not numba's ``parallel=True``: a ``prange`` build is a second
compilation of the kernel (14 s more on the first, cold run) and needs a thread-safe layer
(OpenMP or TBB; ``workqueue`` aborts the process when two Python threads launch at once, and
here it was slower than one thread).  GNU OpenMP terminates the child of a ``fork`` that
launches after its parent did, and left to spin, two plans side by side on two cores took 1.4
to 25 s each instead of 0.5 s.  A helper thread blocks while it waits, and a forked child
starts its own.

What it buys (``benchmarks/plan_time.py``, the shipped scenario, 20 000 FEs): a plan alone on
two cores, 0.39 s median against 0.44 s in one thread.  Two plans side by side on two cores
take 0.51-0.54 s each against 0.44-0.47 s in one thread: the hand-overs cost more than they
save when the other core is busy.  So the kernel runs in one thread for a population under
``MIN_SHARED``, on a machine with one core, with ``UAVPLAN_KERNEL_THREADS=1`` in the
environment, and after :func:`one_thread`, which a pool whose worker processes are the
parallelism (the experiment's runs, the benchmarks) calls in each worker, as it keeps BLAS to
one thread.  The service's workers keep the helper (a single request is the common case); an
operator whose workers are all busy most of the time can set the variable.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor

MIN_SHARED = 8  # individuals: below this the hand-over costs more than it saves

_lock = threading.Lock()
_helper: tuple[int, ThreadPoolExecutor] | None = None  # (pid, one-thread pool) of this process
# UAVPLAN_KERNEL_THREADS=1 keeps the kernel in the calling thread, for a user's own pool
_enabled = len(os.sched_getaffinity(0)) > 1 and os.environ.get("UAVPLAN_KERNEL_THREADS") != "1"


def share(work, count: int) -> None:
    """``work(first, stop)`` over ``range(count)``: the first half here and the second on the
    helper thread, at once, or all here (see the module's docstring)."""
    if count < MIN_SHARED or not _enabled:
        work(0, count)
        return
    half = count // 2
    job = _executor().submit(work, half, count)
    try:
        work(0, half)
    finally:
        taken_back = job.cancel()  # the helper has not started: it has no core to run on
    if taken_back:
        work(half, count)
    else:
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
    """This process's helper (a forked child inherits its parent's pool without the thread)."""
    global _helper
    with _lock:
        if _helper is None or _helper[0] != os.getpid():
            _helper = (os.getpid(), ThreadPoolExecutor(1, thread_name_prefix="uavplan-kernel"))
        return _helper[1]
