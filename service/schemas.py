"""Request and response models, named by role."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator
from uavplan.aircraft import profile_names
from uavplan.mission.geo import Origin
from uavplan.mission.waypoints import DEFAULT_MAX_ITEMS, END_ACTIONS
from uavplan.planner.optimizers import ALGORITHMS
from uavplan.planner.plandoc import PlanDocument
from uavplan.planner.scenario import Bounds, Finite, Scenario

Algorithm = Literal[tuple(ALGORITHMS)]  # type: ignore[valid-type]
JobState = Literal["queued", "running", "done", "failed", "cancelled"]


MAX_FE = 10**9  # the schema's bound; UAVPLAN_MAX_FE is the service's own, lower one


class PlanRequest(BaseModel):
    """``POST /plan`` and ``POST /jobs/plan``: every field but ``scenario`` is optional."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    scenario: Scenario
    algorithm: Algorithm = "gbso-cr"
    seed: int = Field(1, ge=0, lt=2**63)
    max_fe: int = Field(
        20000, ge=1, le=MAX_FE, description="function evaluations; UAVPLAN_MAX_FE caps it lower"
    )
    init: Literal["routes", "random"] = Field(
        "routes",
        description="initial population: seeded from the route stage's corridor (its FEs "
        "count in max_fe), or the paper's random one",
    )


class ExperimentRequest(BaseModel):
    """``POST /jobs/experiment``: the paper's comparison (Table 5) as a job; the result is
    ``results.json`` (docs/design.md section 6)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    scenario: Scenario
    algorithms: list[Algorithm] = Field(default_factory=lambda: list(ALGORITHMS), min_length=1)
    runs: int = Field(25, ge=1, le=1000, description="seeds 1..runs for every algorithm")
    max_fe: int = Field(20000, ge=1, le=MAX_FE)

    @field_validator("algorithms")
    @classmethod
    def _distinct(cls, names: list[str]) -> list[str]:
        if len(set(names)) != len(names):
            raise ValueError("an algorithm is listed twice")
        return names


class PlanResponse(PlanDocument):
    """The plan document: the scenario echoed, the algorithm's run, the cost and its terms, the
    exposure, the constraints and where they break, the control points and the sampled path
    (docs/design.md section 6)."""


class GeoOrigin(BaseModel):
    """Where local (0, 0, 0) lies on the globe (x east, y north, z up)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    lat: float = Field(ge=-89, le=89, description="degrees")
    lon: float = Field(ge=-180, le=180, description="degrees")
    alt: float = Field(
        ge=-20000,
        le=20000,
        description="metres above MSL of local z = 0; required, as in the CLI's --origin: a "
        "height taken as sea level would put every waypoint ALT metres off",
    )

    def to_origin(self) -> Origin:
        return Origin(self.lat, self.lon, self.alt)


def _known_aircraft(name: str | None) -> str | None:
    if name is not None and name not in profile_names():
        raise ValueError(f"unknown aircraft {name!r}; known: {', '.join(profile_names())}")
    return name


class ExportRequest(BaseModel):
    """``POST /export``: a plan as a mission file for a ground station (MAVLink WPL or
    QGroundControl .plan), or as KML / GeoJSON (docs/design.md section 9)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    plan: PlanDocument
    origin: GeoOrigin
    format: Literal["wpl", "plan", "kml", "geojson"] = Field(
        "wpl", description="QGC WPL 110, QGroundControl .plan, KML 2.2 or GeoJSON"
    )
    force: bool = Field(
        False, description="export an infeasible plan anyway (refused with 409 otherwise)"
    )
    tolerance_m: float | None = Field(
        None, gt=0, le=10_000, description="max deviation from the spline"
    )
    acceptance_radius_m: float | None = Field(None, gt=0, le=10_000)
    max_items: int = Field(DEFAULT_MAX_ITEMS, ge=1, le=100_000)
    end: Literal[END_ACTIONS] = "loiter"  # type: ignore[valid-type]
    aircraft: str | None = Field(None, description="profile giving the cruise speed")

    _aircraft = field_validator("aircraft")(_known_aircraft)


MAX_GEODETIC_POINTS = 10_000
LocalPoint = tuple[Finite, Finite]


class GeodeticRequest(BaseModel):
    """``POST /geodetic``: local scenario points to latitude and longitude, in the projection the
    exporter and the validator use (``mission.geo.GeoFrame``, centred on the bounds)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    origin: GeoOrigin
    unit: Literal["m", "km"] = Field(description="the scenario's unit, of bounds and points")
    bounds: Bounds = Field(description="the scenario's bounds (the projection's centre)")
    points: list[LocalPoint] = Field(
        max_length=MAX_GEODETIC_POINTS, description="[x east, y north] in the scenario's unit"
    )


class GeodeticResponse(BaseModel):
    points: list[Annotated[list[float], Field(min_length=2, max_length=2)]] = Field(
        description="[lat, lon] in degrees, per point"
    )  # not a tuple: FastAPI writes a tuple's response schema as OpenAPI 3.1 does not allow


ORIGIN_DEFAULT = "default: 47, 8, 0 (degrees latitude and longitude, metres above mean sea level)"


class ValidateRequest(BaseModel):
    """``POST /jobs/validate``: fly a plan in JSBSim (docs/design.md section 8)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    plan: PlanDocument
    aircraft: str = "c172x"
    origin: GeoOrigin | None = Field(None, description=ORIGIN_DEFAULT)
    wind_from_deg: float = Field(0.0, ge=0, le=360, description="true, where the wind blows from")
    wind_speed_ms: float = Field(0.0, ge=0, le=40, description="steady wind, m/s")
    turbulence: Literal["none", "light", "moderate", "severe"] = "none"
    mission: bool = Field(
        False,
        description="fly the exported mission (default export options, at origin) leg by leg, "
        "as an autopilot does, instead of the spline",
    )

    _aircraft = field_validator("aircraft")(_known_aircraft)


class ScenarioList(BaseModel):
    scenarios: list[str] = Field(description="names for GET /scenarios/{name}")


class Health(BaseModel):
    """The pool's live state. ``ok``: every worker is up; ``degraded``: some are (plans still
    succeed, on fewer workers, while the others are replaced); ``unavailable`` (503): none is,
    so a plan would not run now."""

    status: Literal["ok", "degraded", "unavailable"]
    backend: str
    workers: int = Field(description="worker processes (or Dask workers) configured or known")
    workers_alive: int = Field(description="worker processes running")
    workers_ready: int = Field(description="workers started, warmed up and taking tasks")
    workers_replaced: int = Field(0, description="workers that died and were replaced so far")
    capacity: int = Field(description="tasks admitted at once: workers + queue")
    in_flight: int = Field(description="tasks admitted and not finished")
    running: int
    queued: int
    jobs: int = Field(description="job records held")
    jobs_unfinished: int


class JobCreated(BaseModel):
    id: str
    kind: str
    state: JobState
    url: str


class JobProgress(BaseModel):
    done: int
    total: int


class JobStatus(BaseModel):
    id: str
    kind: str
    state: JobState
    progress: JobProgress | None = None
    result: dict[str, Any] | None = Field(None, description="when done: the plan, the report...")
    error: str | None = Field(None, description="when failed: why")
    created_at: float = Field(description="Unix time")
    started_at: float | None = None
    finished_at: float | None = None


class FieldError(BaseModel):
    loc: list[str | int] = Field(description="where: body, then the field path")
    msg: str
    type: str


class ValidationFailure(BaseModel):
    """422: one entry per offending field."""

    detail: list[FieldError]


class ErrorMessage(BaseModel):
    detail: str


def _error(description: str, model=ErrorMessage, headers: dict | None = None) -> dict:
    response = {"model": model, "description": description}
    if headers:
        response["headers"] = headers
    return response


UNAUTHORIZED = {401: _error("missing or wrong API key (only when UAVPLAN_API_KEY is set)")}
BODY_RESPONSES = {
    408: _error("the body did not arrive within UAVPLAN_BODY_TIMEOUT_S"),
    413: _error("the body is larger than UAVPLAN_MAX_BODY_BYTES"),
    415: _error("the body was not sent as Content-Type application/json"),
    422: _error("invalid input; each entry names its field", ValidationFailure),
}
RETRY_AFTER = {"Retry-After": {"description": "seconds to wait", "schema": {"type": "integer"}}}
WORK_RESPONSES = {
    429: _error("all workers busy and the queue full", headers=RETRY_AFTER),
    503: _error("a worker process died while running the task"),
}
NOT_FOUND = {404: _error("no such resource")}


def body_ref(model_name: str) -> dict:
    """``openapi_extra`` for a body read by hand (service.parsing) rather than by FastAPI."""
    schema = {"$ref": f"#/components/schemas/{model_name}"}
    return {"requestBody": {"required": True, "content": {"application/json": {"schema": schema}}}}
