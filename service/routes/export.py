import json
from urllib.parse import quote

from fastapi import APIRouter, HTTPException, Request, Response
from uavplan.mission.waypoints import ExportRefused
from uavplan.planner.errors import UserError
from uavplan.planner.plandoc import PlanDocument
from uavplan.service.errors import plan_error
from uavplan.service.parsing import read_plan_carrier
from uavplan.service.routes.plan import TIMEOUT
from uavplan.service.schemas import (
    BODY_RESPONSES,
    UNAUTHORIZED,
    WORK_RESPONSES,
    ErrorMessage,
    ExportRequest,
    body_ref,
)
from uavplan.service.sync import CLIENT_GONE, run_for_request
from uavplan.service.tasks import export_task, lean_plan

router = APIRouter(tags=["export"], responses=UNAUTHORIZED)

NOTES_HEADER = "X-Uavplan-Notes"
MISSION_FILE = {
    200: {
        "description": "the mission file, as an attachment (Content-Disposition names it)",
        "content": {
            "text/plain": {"schema": {"type": "string"}},
            "application/json": {"schema": {"type": "object"}},
            "application/vnd.google-earth.kml+xml": {"schema": {"type": "string"}},
            "application/geo+json": {"schema": {"type": "object"}},
        },
        "headers": {
            NOTES_HEADER: {
                "description": "the exporter's notes (a loosened tolerance, a forced export) "
                "as a JSON array of strings, ASCII-escaped",
                "schema": {"type": "string"},
            }
        },
    },
    409: {
        "model": ErrorMessage,
        "description": "the plan is infeasible (its constraints evaluated afresh from its "
        "control points), or its flown spline enters a no-fly zone, passes below the terrain "
        "clearance between samples or leaves the scenario's bounds; force exports it anyway",
    },
}


@router.post(
    "/export",
    response_class=Response,
    responses={**MISSION_FILE, **BODY_RESPONSES, **WORK_RESPONSES, **TIMEOUT},
    openapi_extra=body_ref("ExportRequest"),
)
async def export(request: Request) -> Response:
    """A plan as a MAVLink mission: QGC WPL 110 (``wpl``, text) or QGroundControl ``.plan``; or
    as KML / GeoJSON of the path, waypoints, threats and zones.  An infeasible plan, or one whose
    flown spline breaks no-fly or terrain between samples, answers 409 unless ``force``."""
    req = await read_plan_carrier(request, ExportRequest)
    # the worker judges whether the plan may be flown (mission.waypoints.check_exportable): the
    # judgement evaluates the plan afresh, too much work for the event loop
    try:
        answer = await run_for_request(
            request,
            "export",
            export_task,
            lean_plan(req.plan),
            req.origin.to_origin(),
            req.format,
            tolerance_m=req.tolerance_m,
            acceptance_radius_m=req.acceptance_radius_m,
            max_items=req.max_items,
            end=req.end,
            aircraft=req.aircraft,
            force=req.force,
        )
    except ExportRefused as refused:
        raise HTTPException(409, str(refused)) from None
    except UserError as err:
        raise _request_error(str(err)) from None
    if answer is CLIENT_GONE:
        return Response(status_code=499)
    content, media_type, filename, notes = answer
    headers = {
        "Content-Disposition": attachment(filename),
        NOTES_HEADER: json.dumps(notes),  # ensure_ascii: a header must be ASCII
    }
    return Response(content, media_type=media_type, headers=headers)


# the exporter speaks of the CLI's options; a request names its fields
_REQUEST_TERMS = {
    "tolerance: ": "tolerance_m: ",
    "acceptance_radius: ": "acceptance_radius_m: ",
    "raise --max-items": "raise max_items",
}


def _request_error(message: str) -> Exception:
    """The exporter's error in the request's terms: about one of the plan document's own
    fields (its control points), located under ``plan``; else with the CLI's option names
    replaced by the request's fields."""
    if message.split(":", 1)[0].split(".")[0] in PlanDocument.model_fields:
        return plan_error(message)
    for cli, field in _REQUEST_TERMS.items():
        message = message.replace(cli, field)
    return UserError(message)


def attachment(filename: str) -> str:
    """RFC 6266: ``filename*`` (RFC 5987, UTF-8) for any name, after a plain ``filename`` of
    its ASCII-safe form for clients that know only that."""
    fallback = "".join(c if " " <= c <= "~" and c not in '"\\%' else "_" for c in filename)
    encoded = quote(filename, safe="!#$&+-.^_`|~")
    return f"attachment; filename=\"{fallback}\"; filename*=UTF-8''{encoded}"
