from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse
from uavplan.service.jobs import FINISHED
from uavplan.service.schemas import Health, _error

router = APIRouter(tags=["health"])


@router.get(
    "/health",
    response_model=Health,
    responses={503: _error("no worker can take a task now", Health)},
)
async def health(request: Request) -> JSONResponse:
    """The live state of the pool (never needs the API key): 200 while a plan would run,
    503 while none would."""
    pool, jobs = request.app.state.pool, request.app.state.jobs
    state = await pool.state()
    ready, configured = state["workers_ready"], pool.settings.workers
    if pool.backend_name == "dask":
        configured = state["workers_alive"]
    status = "ok" if ready >= configured > 0 else "degraded" if ready else "unavailable"
    body = {
        "status": status,
        "backend": pool.backend_name,
        "workers": configured,
        "workers_alive": state["workers_alive"],
        "workers_ready": ready,
        "workers_replaced": state.get("replaced", 0),
        "capacity": pool.capacity,
        "in_flight": pool.in_flight,
        "running": state["running"],
        "queued": state["queued"],
        "jobs": len(jobs),
        "jobs_unfinished": sum(j.state not in FINISHED for j in jobs.values()),
    }
    return JSONResponse(body, status_code=200 if ready else 503)
