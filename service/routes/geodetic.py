import numpy as np
from fastapi import APIRouter, Request
from fastapi.concurrency import run_in_threadpool
from uavplan.mission.geo import GeoFrame
from uavplan.service.errors import user_error
from uavplan.service.parsing import read_body
from uavplan.service.schemas import (
    BODY_RESPONSES,
    UNAUTHORIZED,
    GeodeticRequest,
    GeodeticResponse,
    body_ref,
)

router = APIRouter(tags=["geodetic"], responses=UNAUTHORIZED)


@router.post(
    "/geodetic",
    response_model=GeodeticResponse,
    responses=BODY_RESPONSES,
    openapi_extra=body_ref("GeodeticRequest"),
)
async def geodetic(request: Request) -> dict:
    """Local points of a scenario placed at ``origin`` as [lat, lon], for the page's cursor
    readout; the same projection as the mission files."""
    req = await read_body(request, GeodeticRequest)
    return await run_in_threadpool(_to_geodetic, req)  # pyproj runs off the event loop


def _to_geodetic(req: GeodeticRequest) -> dict:
    per_unit = 1000.0 if req.unit == "km" else 1.0
    b = req.bounds
    frame = GeoFrame.for_bounds(
        req.origin.to_origin(),
        (b.x[0] * per_unit, b.x[1] * per_unit),
        (b.y[0] * per_unit, b.y[1] * per_unit),
    )
    xy = np.asarray(req.points, dtype=float).reshape(-1, 2) * per_unit
    lat, lon = frame.to_geodetic(xy[:, 0], xy[:, 1])
    points = np.column_stack([lat, lon])
    if not np.isfinite(points).all():
        raise user_error("points: some lie too far from the origin to place on the globe")
    return {"points": points.tolist()}
