"""Jobs: work that outlasts a request. Any task the pool can run is a job of some ``kind``
("plan", "validate", ...); its record moves queued -> running -> done | failed | cancelled."""

from __future__ import annotations

import asyncio
import time
import uuid
from dataclasses import dataclass, field

from uavplan.planner.errors import UserError
from uavplan.service.errors import NotFound
from uavplan.service.pool import TaskCancelled, TaskPool
from uavplan.service.settings import Settings

FINISHED = frozenset({"done", "failed", "cancelled"})
VIEW_FIELDS = "id kind state progress result error created_at started_at finished_at".split()


@dataclass
class Job:
    kind: str
    id: str = field(default_factory=lambda: uuid.uuid4().hex)
    state: str = "queued"
    progress: dict | None = None
    result: dict | None = None
    error: str | None = None
    created_at: float = field(default_factory=time.time)
    started_at: float | None = None
    finished_at: float | None = None
    task_id: str | None = None

    def on_event(self, kind: str, payload) -> None:
        if self.state in FINISHED:
            return  # a late event from the worker must not revive a finished job
        if kind == "running" and self.state == "queued":
            self.state, self.started_at = "running", time.time()
        elif kind == "progress":
            self.progress = {"done": payload[0], "total": payload[1]}

    def finish(self, future: asyncio.Future) -> None:
        err = future.exception()  # retrieved even when no longer wanted, so asyncio stays quiet
        if self.state in FINISHED:
            return
        self.finished_at = time.time()
        if err is None:
            self.state, self.result = "done", future.result()
        elif isinstance(err, TaskCancelled):
            self.state = "cancelled"
        elif isinstance(err, UserError):
            self.state, self.error = "failed", str(err)
        else:
            self.state, self.error = "failed", f"{type(err).__name__}: {err}"

    def view(self) -> dict:
        return {k: getattr(self, k) for k in VIEW_FIELDS}


class JobStore:
    def __init__(self, pool: TaskPool, settings: Settings):
        self.pool = pool
        self.settings = settings
        self._jobs: dict[str, Job] = {}

    def __len__(self) -> int:
        return len(self._jobs)

    def values(self):
        return self._jobs.values()

    def submit(self, kind: str, fn, *args, **kwargs) -> Job:
        """Queue ``fn`` as a job; raises PoolFull like any task."""
        self._evict()
        job = Job(kind)
        job.task_id, future = self.pool.submit(fn, *args, listener=job.on_event, **kwargs)
        future.add_done_callback(job.finish)
        deadline = asyncio.get_running_loop().call_later(
            self.settings.job_timeout_s, self._expire, job
        )
        future.add_done_callback(lambda _: deadline.cancel())  # or it holds the job for hours
        self._jobs[job.id] = job
        return job

    def _expire(self, job: Job) -> None:
        if job.state not in FINISHED:
            self.pool.cancel(job.task_id)
            job.state, job.finished_at = "failed", time.time()
            job.error = f"not done within {self.settings.job_timeout_s:g} s (UAVPLAN_JOB_TIMEOUT_S)"

    def get(self, job_id: str) -> Job:
        self._evict()
        try:
            return self._jobs[job_id]
        except KeyError:
            raise NotFound(f"no job {job_id!r} (unknown, or expired)") from None

    def cancel(self, job_id: str) -> Job:
        """Cancel an unfinished job; forget a finished one."""
        job = self.get(job_id)
        if job.state in FINISHED:
            del self._jobs[job_id]
            return job
        self.pool.cancel(job.task_id)
        job.state, job.finished_at = "cancelled", time.time()
        return job

    def _evict(self) -> None:
        now = time.time()
        for job_id, job in list(self._jobs.items()):
            if job.state in FINISHED and now - job.finished_at > self.settings.job_ttl_s:
                del self._jobs[job_id]
        finished = [j for j in self._jobs.values() if j.state in FINISHED]
        for job in sorted(finished, key=lambda j: j.finished_at)[
            : max(0, len(self._jobs) - self.settings.max_jobs + 1)
        ]:
            del self._jobs[job.id]
