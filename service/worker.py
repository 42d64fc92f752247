"""What runs inside a worker (a local process or a Dask worker): the task wrapper that reports
"running" and progress back to the server and stops when the server asks it to.

Cancellation is cooperative: a running task stops at its next ``progress`` call.
"""

from __future__ import annotations

import logging
import signal
import time

PROGRESS_INTERVAL_S = 0.2

log = logging.getLogger("uavplan.worker")


class TaskCancelled(Exception):
    """The server withdrew the task."""


class PipeReporter:
    """A local worker's events go up its pipe; a cancellation comes down it, read at the
    task's progress reports (anything else that arrives meanwhile waits its turn)."""

    def __init__(self, conn):
        self.conn = conn
        self.cancelled: set[str] = set()
        self.pending: list = []

    def send(self, task_id: str, kind: str, payload=None) -> None:
        self.conn.send(("event", task_id, kind, payload))

    def is_cancelled(self, task_id: str) -> bool:
        while self.conn.poll(0):
            message = self.conn.recv()
            if message[0] == "cancel":
                self.cancelled.add(message[1])
            else:
                self.pending.append(message)
        return task_id in self.cancelled

    def next_message(self):
        return self.pending.pop(0) if self.pending else self.conn.recv()


class DaskReporter:
    """Events go on a named ``distributed.Queue``; a cancellation sets a named ``Event``."""

    def __init__(self, queue_name: str):
        self.queue_name = queue_name

    def send(self, task_id: str, kind: str, payload=None) -> None:
        from distributed import Queue

        Queue(self.queue_name).put((task_id, kind, payload))

    def is_cancelled(self, task_id: str) -> bool:
        from distributed import Event

        return Event(cancel_event_name(task_id)).is_set()


def cancel_event_name(task_id: str) -> str:
    return f"uavplan-cancel-{task_id}"


def worker_main(conn, warm_up: bool, terrain_cache_bytes: int) -> None:
    """A local worker: warm up, say "ready", then run tasks from the pipe until told to stop
    or the server goes away (the pipe closes)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the group; the server decides
    from uavplan.service import tasks
    from uavplan.service.memory import return_freed_memory

    return_freed_memory()
    tasks.terrain_cache.budget = terrain_cache_bytes
    reporter = PipeReporter(conn)
    if warm_up:
        _warm_up()
    try:
        conn.send(("ready",))
        while (message := reporter.next_message())[0] != "stop":
            if message[0] == "run":
                _answer(conn, _run_one(reporter, *message[1:]))
    except (EOFError, OSError):  # the server is gone
        return


def _run_one(reporter: PipeReporter, task_id: str, fn, args: tuple, kwargs: dict) -> tuple:
    try:
        answer = ("done", task_id, True, run_task(task_id, fn, args, kwargs, reporter))
    except Exception as err:
        answer = ("done", task_id, False, err)
    finally:
        reporter.cancelled.discard(task_id)
    return answer


def _answer(conn, answer: tuple) -> None:
    try:
        conn.send(answer)  # pickled whole before anything is written
    except (EOFError, OSError):
        raise
    except Exception as err:  # an error that does not pickle still comes back, as its text
        conn.send(("done", answer[1], False, RuntimeError(f"{type(err).__name__}: {err}")))


def _warm_up() -> None:
    """Load (or compile) the numba kernels now, so the first request is not the slow one."""
    try:
        from uavplan.planner.planning import make_plan
        from uavplan.planner.scenario import load_scenario

        make_plan(load_scenario(), max_fe=200)
    except Exception as err:  # a worker that cannot warm up still serves; the task will tell
        log.warning("worker warm-up failed: %s: %s", type(err).__name__, err)


def ping() -> bool:
    return True


def run_task(task_id: str, fn, args: tuple, kwargs: dict, reporter):
    """Call ``fn(*args, progress=..., **kwargs)``, reporting start and (throttled) progress."""
    if reporter.is_cancelled(task_id):
        raise TaskCancelled(task_id)
    reporter.send(task_id, "running")
    last = 0.0

    def progress(done, total) -> None:
        nonlocal last
        now = time.monotonic()
        if now - last < PROGRESS_INTERVAL_S:
            return
        last = now
        if reporter.is_cancelled(task_id):
            raise TaskCancelled(task_id)
        reporter.send(task_id, "progress", (int(done), int(total)))

    return fn(*args, progress=progress, **kwargs)
