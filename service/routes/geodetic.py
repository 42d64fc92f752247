import numpy as np
from fastapi import APIRouter

from planner.geo import GeoFrame
from service.schemas import BODY_RESPONSES, UNAUTHORIZED, GeodeticRequest, GeodeticResponse

router = APIRouter(tags=["geodetic"], responses=UNAUTHORIZED)


@router.post("/geodetic", response_model=GeodeticResponse, responses=BODY_RESPONSES)
def geodetic(req: GeodeticRequest) -> dict:  # sync: pyproj runs off the event loop
    """Local points of a scenario placed at ``origin`` as [lat, lon], for the page's cursor
    readout; the same projection as the mission files."""
    per_unit = 1000.0 if req.unit == "km" else 1.0
    b = req.bounds
    frame = GeoFrame.for_bounds(
        req.origin.to_origin(),
        (b.x[0] * per_unit, b.x[1] * per_unit),
        (b.y[0] * per_unit, b.y[1] * per_unit),
    )
    xy = np.asarray(req.points, dtype=float).reshape(-1, 2) * per_unit
    lat, lon = frame.to_geodetic(xy[:, 0], xy[:, 1])
    return {"points": np.column_stack([lat, lon]).tolist()}
