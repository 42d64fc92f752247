"""The uavplan HTTP service (docs/design.md section 7): ``uavplan serve [--host H] [--port P]``.

Endpoints (the full contract is ``GET /openapi.json``; ``/docs`` renders it):

- ``POST /plan``: ``{"scenario", "algorithm"="gbso-cr", "seed"=1, "max_fe"=20000}`` -> 200 plan.
- ``POST /jobs/plan``, ``POST /jobs/validate`` (``{"plan", "aircraft"="c172x", "origin"}``),
  ``POST /jobs/experiment`` (``{"scenario", "algorithms", "runs"=25, "max_fe"}``, the result
  is ``results.json``) -> 202 ``{"id", "url"}``; ``GET /jobs/{id}`` -> ``{"state":
  queued|running|done|failed|cancelled, "progress", "result", "error"}``;
  ``DELETE /jobs/{id}`` cancels (or forgets a finished job).
- ``POST /export``: ``{"plan", "origin": {"lat", "lon", "alt"}, "format": "wpl"|"plan", ...}`` ->
  the mission file as an attachment.
- ``GET /scenarios``, ``GET /scenarios/{name}``, ``GET /health`` (never needs the API key).

Errors: invalid input is 422 with ``detail: [{"loc": ["body", ...field path], "msg", "type"}]``;
413 for a body over the limit, 415 for one not sent as application/json, 408 for one too slow
to arrive; 429 with ``Retry-After`` when the workers and queue are full; 504 when a synchronous
plan outlasts ``UAVPLAN_REQUEST_TIMEOUT_S`` (the plan is then cancelled); 401 without the API
key when one is set; 503 when a task's worker died twice (it is retried once), or when the
shutdown cut the request off.

Work runs in ``UAVPLAN_WORKERS`` spawned processes that are replaced when they die
(service.procpool), or on the Dask scheduler at ``UAVPLAN_DASK_ADDRESS``; at most
``UAVPLAN_WORKERS + UAVPLAN_QUEUE_SIZE`` tasks are admitted at once. ``GET /health`` is their
live state, 503 while no worker can take a task. Cancellation (DELETE, timeouts, a client
hanging up) is cooperative: a running task stops at its next progress report, a fraction of a
second later. All settings: service.settings.
"""
