"""The plan document (docs/design.md section 6): what ``uavplan plan --out`` writes, what
``POST /plan`` answers, and what the validator and the MAVLink exporter read."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from uavplan.planner.documents import read_json
from uavplan.planner.errors import UserError
from uavplan.planner.flown import breaches
from uavplan.planner.scenario import Scenario, format_validation_error

Finite = Annotated[float, Field(allow_inf_nan=False)]
Vec3 = tuple[Finite, Finite, Finite]


class Terms(BaseModel):
    radar: float
    artillery: float
    length: float


class Exposure(BaseModel):
    radar: float
    artillery: float


class Constraints(BaseModel):
    terrain: float
    curvature: float
    climb: float
    no_fly: float


class Blocked(BaseModel):
    """Why the route stage found no way: the walls that close it and the furthest point
    reachable towards the goal."""

    constraint: Literal["no_fly", "terrain", "no_fly+terrain"]
    x: float
    y: float
    message: str


class Race(BaseModel):
    """One corridor's short run when the cheapest seeds were within ``RACE_TIE`` of each other
    (:func:`planner.planning._race`): its best cost and violation."""

    corridor: int = Field(ge=0)
    cost: Finite
    violation: Finite


class RouteStage(BaseModel):
    """What the route stage found (:mod:`planner.routes`): its corridors (x, y polylines), the
    one chosen to seed the run, the race that chose it if there was one, its FEs (within the
    plan's ``evaluations``, races included) and time."""

    corridors: list[list[tuple[Finite, Finite]]]
    chosen: int
    raced: list[Race] | None = None
    evaluations: int
    runtime_s: float
    blocked: Blocked | None = None


class Polish(BaseModel):
    """The polish that ends a seeded run (:mod:`planner.optimizers.polish`): its FEs (within the
    plan's ``evaluations``) and the best path's cost and violation before it."""

    evaluations: int
    cost_before: float
    violation_before: float


class Violation(BaseModel):
    """One stretch of samples ``i_start..i_end`` of ``path`` breaking one constraint; ``x, y, z``
    its worst point, ``amount`` its share of the constraint's term (``planner.violations``)."""

    constraint: Literal["terrain", "curvature", "climb", "no_fly"]
    i_start: int = Field(ge=0)
    i_end: int = Field(ge=0)
    x: Finite
    y: Finite
    z: Finite
    amount: Finite


class FlownCheck(BaseModel):
    """The spline the exporter and validator fly, checked densely (:mod:`planner.flown`): its
    deepest no-fly intrusion and terrain depth below clearance (0 when clear, worst point in
    ``*_at``), its exposure, its largest horizontal deviation from ``path``, its dense points."""

    no_fly: Finite = Field(ge=0)
    no_fly_at: Vec3 | None = None
    no_fly_zone: int | None = Field(default=None, ge=0)
    terrain: Finite = Field(ge=0)
    terrain_at: Vec3 | None = None
    curvature: Finite = Field(default=0.0, ge=0)  # absent in documents written before it
    curvature_at: Vec3 | None = None
    climb: Finite = Field(default=0.0, ge=0)
    climb_at: Vec3 | None = None
    exposure: Exposure
    max_deviation: Finite = Field(ge=0)
    samples: int = Field(ge=2)


class PlanDocument(BaseModel):
    model_config = ConfigDict(extra="ignore", allow_inf_nan=False)

    scenario: Scenario
    algorithm: str
    seed: int
    evaluations: int
    runtime_s: float
    cost: float
    violation: float
    feasible: bool
    terms: Terms
    exposure: Exposure
    constraints: Constraints
    violations: list[Violation] = Field(default_factory=list)
    control_points: list[Vec3] = Field(min_length=2)
    path: list[Vec3] = Field(min_length=2)
    history: list[tuple[float, float, float]]
    init: Literal["routes", "random"] = "random"
    route_stage: RouteStage | None = None
    polish: Polish | None = None
    flown_check: FlownCheck | None = None  # None in documents written before it existed

    @model_validator(mode="after")
    def _samples_of_old_documents(self) -> PlanDocument:
        """A document written before ``path.spacing`` existed sampled its path evenly in the
        spline parameter: its scenario is read so, so that its path is read where it was
        made (every document since writes the spacing)."""
        path = self.scenario.path
        if "spacing" not in path.model_fields_set:
            old = path.model_copy(update={"spacing": "parameter"})
            self.scenario = self.scenario.model_copy(update={"path": old})
        return self

    @model_validator(mode="after")
    def _path_matches(self) -> PlanDocument:
        if len(self.path) != self.scenario.path.samples:
            raise ValueError(
                f"path: has {len(self.path)} points, scenario.path.samples is "
                f"{self.scenario.path.samples}"
            )
        return self


EXPOSURE_SLACK_M = 100.0  # with 10 %: the flown exposure beyond the samples' that is noted


def summary(doc: dict) -> str:
    """The plan in one line: cost and its terms, exposure, feasibility (with the broken
    constraints), e.g. ``cost 1060.5 (radar 6.7, artillery 0, length 1053.8), exposure radar
    13.5 km, artillery 0 km, feasible``."""
    unit = doc["scenario"]["unit"]
    terms = ", ".join(f"{k} {_figure(v)}" for k, v in doc["terms"].items())
    exposure = ", ".join(f"{k} {_figure(v)} {unit}" for k, v in doc["exposure"].items())
    if doc["feasible"]:
        state = "feasible"
    else:
        broken = ", ".join(f"{k} {v:.4g}" for k, v in doc["constraints"].items() if v > 0)
        state = f"INFEASIBLE (violation {doc['violation']:.4g}: {broken})"
    return f"cost {doc['cost']:.1f} ({terms}), exposure {exposure}, {state}" + flown_warning(doc)


def flown_warning(doc: dict) -> str:
    """``"; WARNING: the flown spline ..."`` when the densely checked spline breaks a hard
    constraint (whatever the samples say), and ``"; NOTE: ..."`` when it flies markedly longer
    inside threat circles than the samples the cost reads; empty otherwise (and for documents
    without the check)."""
    # more samples help only a path whose samples keep clear: an infeasible one breaks at them
    hint = " (raise path.samples)" if doc["feasible"] else ""
    breaks = flown_breaches(doc)
    out = (
        f"; WARNING: the flown spline {' and '.join(breaks)} between samples{hint}"
        if breaks
        else ""
    )
    more = flown_exposure_excess(doc)
    if more:
        unit = doc["scenario"]["unit"]
        said = ", ".join(f"{v:.3g} {unit} inside {k} circles" for k, v in more.items())
        read = ", ".join(f"{doc['exposure'][k]:.3g} {unit}" for k in more)
        hint = "" if breaks else hint  # said once
        out += f"; NOTE: between samples the flown spline flies {said} (the samples: {read}){hint}"
    return out


def flown_exposure_excess(doc: dict) -> dict[str, float]:
    """Each threat kind whose flown exposure (``flown_check.exposure``) exceeds the samples'
    (``exposure``, what the cost's legs read) by more than 10 % and 100 m: its flown length.  A
    path whose samples keep 1.2 m outside a radar circle flew 1.78 km inside it, and the plan
    read "radar 0, exposure radar 0 km"."""
    check = doc.get("flown_check")
    if not check:
        return {}
    mpu = 1000.0 if doc["scenario"]["unit"] == "km" else 1.0
    return {
        k: v
        for k, v in check["exposure"].items()
        if v - doc["exposure"][k] > max(0.1 * doc["exposure"][k], EXPOSURE_SLACK_M / mpu)
    }


def flown_breaches(doc: dict) -> list[str]:
    """The hard constraints the plan's ``flown_check`` says the flown spline breaks."""
    check = doc.get("flown_check")
    if not check:
        return []
    sc = doc["scenario"]
    return breaches(check, 1000.0 if sc["unit"] == "km" else 1.0, sc["unit"])


def flown_feasible(doc: dict) -> bool:
    """Feasible on the samples (the paper's model) and on the flown spline."""
    return bool(doc["feasible"]) and not flown_breaches(doc)


def _figure(value: float) -> str:
    return "0" if value == 0 else f"{value:.1f}"


def parse_plan(data: dict | str | bytes) -> PlanDocument:
    try:
        if isinstance(data, dict):
            return PlanDocument.model_validate(data)
        return PlanDocument.model_validate_json(data, strict=True)  # no strings for numbers
    except ValidationError as err:
        raise UserError(f"invalid plan: {format_validation_error(err)}") from None


def load_plan(path: str | Path) -> PlanDocument:
    return parse_plan(read_json(path, "plan"))
