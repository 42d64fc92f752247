"""Answering within the request: a pool task awaited under the request timeout, and
withdrawn when nobody will read its answer (timeout, or the client hung up)."""

from __future__ import annotations

import asyncio

from fastapi import Request
from uavplan.service.errors import RequestTimeout

CLIENT_GONE = object()


async def run_for_request(request: Request, what: str, fn, *args, **kwargs):
    """``fn``'s result, or CLIENT_GONE; raises RequestTimeout, PoolFull and the task's error."""
    pool, timeout = request.app.state.pool, request.app.state.settings.request_timeout_s
    task_id, future = pool.submit(fn, *args, **kwargs)
    future.add_done_callback(_consume)
    gone = asyncio.ensure_future(_client_gone(request))
    try:
        done, _ = await asyncio.wait({future, gone}, timeout=timeout, return_when="FIRST_COMPLETED")
    except asyncio.CancelledError:  # the shutdown cut this request off
        pool.cancel(task_id)
        raise
    finally:
        gone.cancel()
    if future in done:
        return future.result()
    pool.cancel(task_id)  # nobody will read the answer: free the worker
    if gone in done:
        return CLIENT_GONE
    raise RequestTimeout(
        f"the {what} did not finish within {timeout:g} s (UAVPLAN_REQUEST_TIMEOUT_S)"
    )


async def _client_gone(request: Request) -> None:
    """Returns when the client hangs up (the body is already read, so only that can come)."""
    while (await request.receive())["type"] != "http.disconnect":
        pass


def _consume(future: asyncio.Future) -> None:
    """Retrieve the outcome of a task nobody awaits any more."""
    if not future.cancelled():
        future.exception()
