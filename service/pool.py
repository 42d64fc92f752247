"""The bounded task pool: planning (and validation, experiments) never runs on the event loop.

``TaskPool`` admits at most ``workers + queue_size`` tasks at once and refuses the next with
``PoolFull`` (the service answers 429), so a flood never turns into an unbounded queue. Tasks
run on a backend with an executor-style interface, ``submit(task_id, fn, args, kwargs)`` ->
future: ``LocalBackend`` (service.procpool's spawned processes, replaced when they die) or
``DaskBackend`` (a ``distributed.Client``, chosen by ``UAVPLAN_DASK_ADDRESS``). Both send
events ("running", "progress") back from the worker; the pool hands them to the task's
listener on the loop.
"""

from __future__ import annotations

import asyncio
import logging
import math
import os
import threading
import time
import uuid

from uavplan.service.procpool import ProcessPool, WorkerLost
from uavplan.service.settings import Settings
from uavplan.service.worker import DaskReporter, TaskCancelled, cancel_event_name, run_task

log = logging.getLogger("uavplan.service")

__all__ = ["PoolFull", "TaskPool", "TaskCancelled", "WorkerLost"]


class PoolFull(Exception):
    def __init__(self, retry_after_s: int):
        super().__init__(f"all workers are busy and the queue is full; retry in {retry_after_s} s")
        self.retry_after_s = retry_after_s


HEALTH_TIMEOUT_S = 3.0
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


class LocalBackend:
    """Spawned worker processes, watched and replaced when they die (service.procpool)."""

    name = "local"

    def __init__(self, settings: Settings, on_event):
        # parallelism is across worker processes: a multi-threaded BLAS in each of them
        # oversubscribes the cores (5x slower at 400 samples on 2 cores)
        for var in BLAS_THREAD_VARIABLES:
            os.environ.setdefault(var, "1")  # inherited by the spawned workers
        self._pool = ProcessPool(
            settings.workers, on_event, (settings.warm_up, settings.terrain_cache_bytes)
        )

    def submit(self, task_id: str, fn, args: tuple, kwargs: dict):
        return self._pool.submit(task_id, fn, args, kwargs)

    def cancel(self, task_id: str, future) -> None:
        self._pool.cancel(task_id, future)

    def forget(self, task_id: str) -> None:
        pass

    def state(self) -> dict:
        """Workers alive and ready (warmed up), tasks running and queued."""
        return self._pool.state()

    def close(self) -> None:
        self._pool.close()


class DaskBackend:
    name = "dask"

    def __init__(self, settings: Settings, on_event):
        from distributed import Client, Queue

        self._client = Client(settings.dask_address, timeout="10s")
        self._queue_name = f"uavplan-events-{uuid.uuid4().hex}"
        self._queue = Queue(self._queue_name, client=self._client)
        self._closing = threading.Event()
        self._drain = threading.Thread(target=self._drain_events, args=(on_event,), daemon=True)
        self._drain.start()

    def _drain_events(self, on_event) -> None:
        # a blocking get: the scheduler logs every get that times out as an error
        while not self._closing.is_set():
            try:
                event = self._queue.get()
            except Exception:  # the scheduler went away; tasks will fail on their own
                if self._closing.wait(1.0):
                    return
                continue
            if event is not None:
                on_event(*event)

    def submit(self, task_id: str, fn, args: tuple, kwargs: dict):
        reporter = DaskReporter(self._queue_name)
        return self._client.submit(
            run_task, task_id, fn, args, kwargs, reporter, key=f"uavplan-{task_id}", pure=False
        )

    def state(self) -> dict:
        """The cluster as its scheduler sees it (blocking: call it in a thread)."""
        try:
            workers = self._client.scheduler_info(n_workers=-1)["workers"].values()
            tasks = self._client.processing()
        except Exception as err:  # the scheduler is unreachable
            log.warning("dask scheduler unreachable: %s: %s", type(err).__name__, err)
            return {"workers_alive": 0, "workers_ready": 0, "running": 0, "queued": 0}
        threads = sum(w.get("nthreads", 1) for w in workers)
        return {
            "workers_alive": len(workers),
            "workers_ready": len(workers) if self._client.status == "running" else 0,
            "threads": threads,
            "running": sum(len(keys) for keys in tasks.values()),
            "queued": 0,
        }

    def cancel(self, task_id: str, future) -> None:
        from distributed import Event

        Event(cancel_event_name(task_id), client=self._client).set()
        future.cancel()

    def forget(self, task_id: str) -> None:
        from distributed import Event

        Event(cancel_event_name(task_id), client=self._client).clear()

    def close(self) -> None:
        self._closing.set()
        self._queue.put(None)
        self._drain.join(timeout=5)
        self._client.close()


class TaskPool:
    """Admission control and bookkeeping on the event loop; the work runs on the backend."""

    def __init__(self, settings: Settings):
        self.settings = settings
        self.capacity = settings.workers + settings.queue_size
        self._tasks: dict[str, object] = {}  # task id -> backend future
        self._listeners: dict[str, object] = {}
        self._mean_task_s = 1.0
        self._loop: asyncio.AbstractEventLoop | None = None
        self._backend = None

    @property
    def in_flight(self) -> int:
        return len(self._tasks)

    @property
    def backend_name(self) -> str:
        return self._backend.name if self._backend else "none"

    async def state(self) -> dict:
        """The backend's live state; no workers ready when it has not started or has closed."""
        backend = self._backend
        if backend is None:
            return {"workers_alive": 0, "workers_ready": 0, "running": 0, "queued": 0}
        try:
            return await asyncio.wait_for(asyncio.to_thread(backend.state), HEALTH_TIMEOUT_S)
        except TimeoutError:
            return {"workers_alive": 0, "workers_ready": 0, "running": 0, "queued": 0}

    async def start(self) -> None:
        self._loop = asyncio.get_running_loop()
        backend = DaskBackend if self.settings.dask_address else LocalBackend
        # in a thread: process start-up blocks, and a Dask client must own its own loop
        self._backend = await asyncio.to_thread(backend, self.settings, self._on_event)

    async def close(self) -> None:
        backend, self._backend = self._backend, None
        if backend is not None:
            for task_id, future in list(self._tasks.items()):
                backend.cancel(task_id, future)
            await asyncio.to_thread(backend.close)

    def submit(self, fn, *args, listener=None, **kwargs) -> tuple[str, asyncio.Future]:
        """Queue ``fn(*args, progress=..., **kwargs)``; returns its id and an asyncio future.

        ``listener(kind, payload)`` is called on the loop for "running" and "progress" events.
        """
        if self.in_flight >= self.capacity:
            raise PoolFull(self.retry_after_s())
        task_id = uuid.uuid4().hex
        future = self._backend.submit(task_id, fn, args, kwargs)
        self._tasks[task_id] = future
        if listener is not None:
            self._listeners[task_id] = listener
        result = self._loop.create_future()
        started = time.monotonic()
        future.add_done_callback(
            lambda f: self._call_on_loop(self._finish, task_id, f, result, started)
        )
        return task_id, result

    def cancel(self, task_id: str) -> None:
        if task_id in self._tasks:
            self._backend.cancel(task_id, self._tasks[task_id])

    def retry_after_s(self) -> int:
        """A guess at when a slot frees: one mean task time, at least 1 s."""
        return max(1, min(60, math.ceil(self._mean_task_s)))

    def _call_on_loop(self, fn, *args) -> None:
        try:
            self._loop.call_soon_threadsafe(fn, *args)
        except RuntimeError:  # the loop has closed: the server is shutting down
            pass

    def _on_event(self, task_id: str, kind: str, payload) -> None:
        self._call_on_loop(self._dispatch, task_id, kind, payload)

    def _dispatch(self, task_id: str, kind: str, payload) -> None:
        listener = self._listeners.get(task_id)
        if listener is not None:
            listener(kind, payload)

    def _finish(self, task_id: str, future, result: asyncio.Future, started: float) -> None:
        self._tasks.pop(task_id, None)
        self._listeners.pop(task_id, None)
        if self._backend is not None:
            self._backend.forget(task_id)
        self._mean_task_s = 0.8 * self._mean_task_s + 0.2 * (time.monotonic() - started)
        if result.done():
            return
        if future.cancelled():
            result.set_exception(TaskCancelled(task_id))
            return
        err = future.exception()
        if type(err).__name__ == "KilledWorker":  # Dask gave up on a task that kills workers
            err = WorkerLost(f"the task's Dask workers died: {err}")
        if err is not None:
            result.set_exception(err)
        else:
            result.set_result(future.result())
