"""The task pool on its own, with real worker processes and trivial tasks."""

from __future__ import annotations

import asyncio
import time

import pytest
from uavplan.planner.errors import UserError
from uavplan.service.pool import PoolFull, TaskCancelled, TaskPool
from uavplan.service.settings import Settings

from tests.service.service_pool_tasks import count, refuse


def run(coro_fn, **settings):
    async def main():
        pool = TaskPool(Settings(warm_up=False, **settings))
        await pool.start()
        try:
            return await coro_fn(pool)
        finally:
            await pool.close()

    return asyncio.run(main())


def test_result_events_and_errors_come_back():
    async def scenario(pool):
        events = []
        _, fut = pool.submit(count, 5, 0.1, listener=lambda k, p: events.append((k, p)))
        assert await fut == 5
        _, bad = pool.submit(refuse)
        with pytest.raises(UserError, match="widget.size"):
            await bad
        return events

    events = run(scenario, workers=1, queue_size=1)
    assert events[0] == ("running", None)
    assert ("progress", (1, 5)) in events
    assert all(k == "progress" and p[1] == 5 for k, p in events[1:])


def test_admission_is_bounded_and_frees_on_completion():
    async def scenario(pool):
        futures = [pool.submit(count, 3, 0.1)[1] for _ in range(pool.capacity)]
        with pytest.raises(PoolFull) as full:
            pool.submit(count, 1, 0.0)
        assert full.value.retry_after_s >= 1
        assert await asyncio.gather(*futures) == [3] * 3
        assert pool.in_flight == 0
        return await pool.submit(count, 1, 0.0)[1]

    assert run(scenario, workers=2, queue_size=1) == 1


def test_cancel_stops_running_and_queued_tasks():
    async def scenario(pool):
        running_id, running = pool.submit(count, 200, 0.05)
        queued_id, queued = pool.submit(count, 200, 0.05)
        await asyncio.sleep(0.5)
        t0 = time.monotonic()
        pool.cancel(running_id)
        pool.cancel(queued_id)
        for fut in (running, queued):
            with pytest.raises(TaskCancelled):
                await fut
        return time.monotonic() - t0

    assert run(scenario, workers=1, queue_size=1) < 2.0
