from fastapi import APIRouter, Request, Response
from uavplan.mission.geo import DEFAULT_ORIGIN
from uavplan.planner.errors import UserError
from uavplan.service.errors import plan_error
from uavplan.service.parsing import read_experiment_request, read_plan_carrier, read_plan_request
from uavplan.service.routes.plan import PLAN_BODY, plan_options
from uavplan.service.schemas import (
    BODY_RESPONSES,
    NOT_FOUND,
    UNAUTHORIZED,
    WORK_RESPONSES,
    JobCreated,
    JobStatus,
    ValidateRequest,
    body_ref,
)
from uavplan.service.tasks import experiment_task, lean, lean_plan, plan_task, validate_task
from uavplan.validator import check_plan

router = APIRouter(prefix="/jobs", tags=["jobs"], responses=UNAUTHORIZED)
SUBMIT_RESPONSES = {**BODY_RESPONSES, **WORK_RESPONSES}


def accepted(request: Request, response: Response, job) -> dict:
    url = str(request.url_for("get_job", job_id=job.id).path)
    response.headers["Location"] = url
    return {"id": job.id, "kind": job.kind, "state": job.state, "url": url}


@router.post(
    "/plan",
    status_code=202,
    response_model=JobCreated,
    responses=SUBMIT_RESPONSES,
    openapi_extra=PLAN_BODY,
)
async def submit_plan(request: Request, response: Response) -> dict:
    """Plan as a job: answers 202 at once; GET /jobs/{id} follows it."""
    req = await read_plan_request(request)
    job = request.app.state.jobs.submit("plan", plan_task, lean(req.scenario), **plan_options(req))
    return accepted(request, response, job)


@router.post(
    "/validate",
    status_code=202,
    response_model=JobCreated,
    responses=SUBMIT_RESPONSES,
    openapi_extra=body_ref("ValidateRequest"),
)
async def submit_validation(request: Request, response: Response) -> dict:
    """Fly a plan in JSBSim as a job; the result is the flyability report (docs/design.md
    section 8)."""
    req = await read_plan_carrier(request, ValidateRequest)
    origin = req.origin.to_origin() if req.origin else None
    try:  # a plan that is not its scenario's is bad input now, not a failed job later
        check_plan(req.plan, origin or DEFAULT_ORIGIN)
    except UserError as err:
        raise plan_error(err) from None
    conditions = {k: getattr(req, k) for k in ("wind_from_deg", "wind_speed_ms", "turbulence")}
    job = request.app.state.jobs.submit(
        "validate",
        validate_task,
        lean_plan(req.plan),
        aircraft=req.aircraft,
        origin=origin,
        conditions=conditions,
        mission=req.mission,
    )
    return accepted(request, response, job)


@router.post(
    "/experiment",
    status_code=202,
    response_model=JobCreated,
    responses=SUBMIT_RESPONSES,
    openapi_extra=body_ref("ExperimentRequest"),
)
async def submit_experiment(request: Request, response: Response) -> dict:
    """The comparison of algorithms over seeded runs as a job; progress counts runs."""
    req = await read_experiment_request(request)
    options = {"algorithms": req.algorithms, "runs": req.runs, "max_fe": req.max_fe}
    job = request.app.state.jobs.submit(
        "experiment", experiment_task, lean(req.scenario), **options
    )
    return accepted(request, response, job)


@router.get("/{job_id}", response_model=JobStatus, responses=NOT_FOUND)
async def get_job(job_id: str, request: Request) -> dict:
    """State (queued, running, done, failed, cancelled), progress, and the result when done."""
    return request.app.state.jobs.get(job_id).view()


@router.delete("/{job_id}", response_model=JobStatus, responses=NOT_FOUND)
async def cancel_job(job_id: str, request: Request) -> dict:
    """Cancel a queued or running job (a running one stops at its next progress report);
    on a finished job, forget it."""
    return request.app.state.jobs.cancel(job_id).view()
