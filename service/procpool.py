"""Worker processes that the server watches and replaces: the local backend's pool.

Each worker is a spawned process joined to the server by its own pipe, which carries the task
to the worker and its events, result or error back. One monitor thread owns every pipe: it
hands queued tasks to idle workers, forwards events, and notices a dead worker (its process
sentinel fires, or its pipe closes) and replaces it at once; the other workers and the queue
are untouched. The task the dead worker held is retried once, first in the queue; if its
second worker dies too it fails with ``WorkerLost`` (a task that kills workers, by running out
of memory say, should not take the whole pool down one worker after another). Cancelling a running
task is a message down its worker's pipe, read at the task's next progress report. There is
no shared state besides the pipes: no Manager process, no shared semaphores. The spawn
context's resource tracker is checked every second and relaunched if it died.

Why not ``ProcessPoolExecutor``: when one of its workers dies it breaks as a whole, failing
every task in flight, and cannot say which task the dead worker held.
"""

from __future__ import annotations

import logging
import multiprocessing
import socket
import threading
import time
from collections import deque
from concurrent.futures import Future
from dataclasses import dataclass, field
from multiprocessing import resource_tracker
from multiprocessing.connection import wait

from uavplan.service.worker import TaskCancelled, worker_main

log = logging.getLogger("uavplan.service")

RESPAWN_BACKOFF_S = 1.0  # after a worker dies before it was ready (a start-up that keeps failing)
TRACKER_CHECK_S = 1.0


class WorkerLost(Exception):
    """A worker process died (crash, out of memory, killed) while holding the task."""


@dataclass
class _Task:
    task_id: str
    fn: object
    args: tuple
    kwargs: dict
    future: Future = field(default_factory=Future)
    tries: int = 0
    cancelled: bool = False


@dataclass
class _Worker:
    process: multiprocessing.process.BaseProcess
    conn: object
    ready: bool = False
    task: _Task | None = None
    started: float = field(default_factory=time.monotonic)


def _withdraw(task: _Task) -> None:
    if not task.future.cancel() and not task.future.done():  # a retry's future is running
        task.future.set_exception(TaskCancelled(task.task_id))


class ProcessPool:
    def __init__(self, size: int, on_event, initargs: tuple = ()):
        self.size = size
        self._ctx = multiprocessing.get_context("spawn")  # no fork of a threaded server
        self._on_event = on_event
        self._initargs = initargs
        self._lock = threading.Lock()
        self._queue: deque[_Task] = deque()
        self._cancels: deque[str] = deque()
        self._workers: list[_Worker] = []
        self._closing = False
        self._respawn_at = 0.0
        self._tracker_checked = 0.0
        self.replaced = 0  # workers that died and were replaced, for /health
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._thread = threading.Thread(target=self._run, name="uavplan-pool", daemon=True)
        self._thread.start()

    # -- called from any thread ------------------------------------------------------------

    def submit(self, task_id: str, fn, args: tuple, kwargs: dict) -> Future:
        task = _Task(task_id, fn, args, kwargs)
        with self._lock:
            if self._closing:
                raise RuntimeError("the pool is closed")
            self._queue.append(task)
        self._wake()
        return task.future

    def cancel(self, task_id: str, future: Future) -> None:
        with self._lock:
            for task in self._queue:
                if task.task_id == task_id:
                    self._queue.remove(task)
                    _withdraw(task)
                    return
            self._cancels.append(task_id)
        self._wake()

    def state(self) -> dict:
        with self._lock:
            alive = [w for w in self._workers if w.process.is_alive()]
            serving = self._thread.is_alive() and not self._closing  # else nobody dispatches
            return {
                "workers_alive": len(alive),
                "workers_ready": sum(w.ready for w in alive) if serving else 0,
                "running": sum(w.task is not None for w in alive),
                "queued": len(self._queue),
                "replaced": self.replaced,
            }

    def close(self, grace_s: float = 2.0) -> None:
        """Cancel what is queued or running, ask the workers to stop, and make sure they do."""
        with self._lock:
            self._closing = True
            queued, self._queue = list(self._queue), deque()
        for task in queued:
            _withdraw(task)
        self._wake()
        self._thread.join(timeout=grace_s + 5)
        deadline = time.monotonic() + grace_s
        for w in self._workers:
            w.process.join(timeout=max(0.0, deadline - time.monotonic()))
        for w in self._workers:
            if w.process.is_alive():
                w.process.kill()
                w.process.join(timeout=1)
            self._fail(w, TaskCancelled(w.task.task_id) if w.task else None)
            w.conn.close()
        self._wake_r.close()
        self._wake_w.close()

    # -- the monitor thread ----------------------------------------------------------------

    def _wake(self) -> None:
        try:
            self._wake_w.send(b"x")
        except (BlockingIOError, OSError):  # already woken, or closed
            pass

    def _run(self) -> None:
        while True:
            with self._lock:
                closing = self._closing
            if closing:
                self._stop_workers()
                return
            self._check_tracker()
            self._spawn_missing()
            self._send_cancels()
            self._dispatch()
            by_handle = {w.conn: w for w in self._workers}
            by_handle.update({w.process.sentinel: w for w in self._workers})
            for handle in wait([self._wake_r, *by_handle], timeout=TRACKER_CHECK_S):
                if handle is self._wake_r:
                    self._drain_wake()
                elif (worker := by_handle[handle]) in self._workers:
                    self._service(worker, handle)

    def _drain_wake(self) -> None:
        try:
            while self._wake_r.recv(4096):
                pass
        except (BlockingIOError, OSError):
            pass

    def _check_tracker(self) -> None:
        now = time.monotonic()
        if now - self._tracker_checked >= TRACKER_CHECK_S:
            self._tracker_checked = now
            resource_tracker.ensure_running()  # relaunches it if it died

    def _spawn_missing(self) -> None:
        now = time.monotonic()
        while len(self._workers) < self.size and now >= self._respawn_at:
            parent, child = self._ctx.Pipe()
            process = self._ctx.Process(
                target=worker_main, args=(child, *self._initargs), name="uavplan-worker"
            )
            process.daemon = True
            process.start()
            child.close()
            with self._lock:
                self._workers.append(_Worker(process, parent))

    def _send_cancels(self) -> None:
        with self._lock:
            wanted, self._cancels = set(self._cancels), deque()
        for w in self._workers:
            if w.task is not None and w.task.task_id in wanted:
                w.task.cancelled = True
                self._send(w, ("cancel", w.task.task_id))

    def _dispatch(self) -> None:
        for w in self._workers:
            if not (w.ready and w.task is None):
                continue
            with self._lock:
                if not self._queue:
                    return
                task = self._queue.popleft()
            if not (task.future.running() or task.future.set_running_or_notify_cancel()):
                continue
            w.task = task
            try:
                w.conn.send(("run", task.task_id, task.fn, task.args, task.kwargs))
            except (OSError, EOFError):  # the worker is dying: its sentinel will tell
                pass
            except Exception as err:  # the task cannot be pickled
                w.task = None
                task.future.set_exception(err)

    def _send(self, w: _Worker, message) -> None:
        try:
            w.conn.send(message)
        except (OSError, EOFError):
            pass

    def _service(self, w: _Worker, handle) -> None:
        if handle is w.conn:
            try:
                message = w.conn.recv()
            except (EOFError, OSError):
                return self._bury(w)
            except Exception as err:  # an answer that cannot be unpickled here
                message = ("done", w.task.task_id if w.task else "", False, err)
            self._handle(w, message)
        elif not w.process.is_alive():
            self._bury(w)

    def _handle(self, w: _Worker, message) -> None:
        kind = message[0]
        if kind == "ready":
            w.ready = True
            startup = time.monotonic() - w.started
            log.info("worker %s ready, %.1f s after it was started", w.process.pid, startup)
        elif kind == "event":
            self._on_event(*message[1:])
        elif kind == "done" and w.task is not None and w.task.task_id == message[1]:
            task, w.task = w.task, None
            _, _, ok, value = message
            task.future.set_result(value) if ok else task.future.set_exception(value)

    def _bury(self, w: _Worker) -> None:
        """A worker died: retry the task it held once (or fail it), and let the next round
        replace the worker."""
        w.process.join(timeout=1)
        with self._lock:
            self._workers.remove(w)
            self.replaced += 1
            if not w.ready:
                self._respawn_at = time.monotonic() + RESPAWN_BACKOFF_S
        task, w.task = w.task, None
        w.conn.close()
        retry = task is not None and task.tries == 0 and not task.cancelled
        log.warning(
            "worker %s died (exit code %s) holding %s; starting a new one",
            w.process.pid,
            w.process.exitcode,
            "no task"
            if task is None
            else f"task {task.task_id} ({'retried' if retry else 'failed'})",
        )
        if retry:
            task.tries += 1
            with self._lock:
                self._queue.appendleft(task)
        elif task is not None and task.cancelled:
            task.future.set_exception(TaskCancelled(task.task_id))
        elif task is not None:
            task.future.set_exception(
                WorkerLost("the task's worker process died, and so did the one it was retried on")
            )

    @staticmethod
    def _fail(w: _Worker, err: Exception | None) -> None:
        if w.task is not None and err is not None and not w.task.future.done():
            w.task.future.set_exception(err)
        w.task = None

    def _stop_workers(self) -> None:
        for w in self._workers:
            if w.task is not None:
                self._send(w, ("cancel", w.task.task_id))
            self._send(w, ("stop",))
