from fastapi import APIRouter, Request, Response
from fastapi.responses import JSONResponse
from uavplan.service.parsing import read_plan_request
from uavplan.service.schemas import (
    BODY_RESPONSES,
    UNAUTHORIZED,
    WORK_RESPONSES,
    ErrorMessage,
    PlanResponse,
    body_ref,
)
from uavplan.service.sync import CLIENT_GONE, run_for_request
from uavplan.service.tasks import lean, plan_task

router = APIRouter(tags=["plan"])

PLAN_BODY = body_ref("PlanRequest")
TIMEOUT = {504: {"model": ErrorMessage, "description": "not done within UAVPLAN_REQUEST_TIMEOUT_S"}}


@router.post(
    "/plan",
    response_model=PlanResponse,
    responses={**UNAUTHORIZED, **BODY_RESPONSES, **WORK_RESPONSES, **TIMEOUT},
    openapi_extra=PLAN_BODY,
)
async def plan(request: Request):
    """Plan one path and answer with the plan document. Long runs belong in POST /jobs/plan
    (a plan past UAVPLAN_REQUEST_TIMEOUT_S is cancelled and answered 504)."""
    req = await read_plan_request(request)
    doc = await run_for_request(request, "plan", plan_task, lean(req.scenario), **plan_options(req))
    if doc is CLIENT_GONE:
        return Response(status_code=499)  # nginx's "client closed request"; nobody receives it
    return JSONResponse(doc)  # checked against PlanResponse in the worker


def plan_options(req) -> dict:
    return {"algorithm": req.algorithm, "seed": req.seed, "max_fe": req.max_fe, "init": req.init}
