"""Reading request bodies off the event loop, and the service's own limits on them.

A scenario's validation rasterises its terrain, which can take a while, so bodies are parsed
and validated in a thread, never on the event loop."""

from __future__ import annotations

import hashlib
import json
import math

from fastapi import Request
from fastapi.concurrency import run_in_threadpool
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, ValidationError
from uavplan.planner.scenario import Scenario
from uavplan.service.caches import ByteBudgetCache
from uavplan.service.errors import UnsupportedMediaType, user_error
from uavplan.service.schemas import ExperimentRequest, PlanRequest
from uavplan.service.settings import Settings
from uavplan.service.tasks import lean


class ScenarioCache(ByteBudgetCache):
    """Validated scenarios by their canonical JSON, lean (without their rasterised terrain),
    up to a budget in bytes: clients resend the same scenario, and validating one rasterises
    its terrain (tens of ms of the server's CPU)."""

    @staticmethod
    def key(raw) -> str | None:
        if not isinstance(raw, dict):
            return None
        return hashlib.sha256(json.dumps(raw, sort_keys=True).encode()).hexdigest()

    def put(self, key: str | None, scenario) -> None:
        if key is not None and isinstance(scenario, Scenario):
            super().put(key, lean(scenario))


class DuplicateKey(ValueError):
    pass


def _refuse_duplicates(pairs: list[tuple]) -> dict:
    obj = dict(pairs)
    if len(obj) < len(pairs):
        seen = set()
        name = next(k for k, _ in pairs if k in seen or seen.add(k))
        raise DuplicateKey(f"duplicate key {name!r}: a JSON object names each key once")
    return obj


def require_json(request: Request) -> None:
    media = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if media != "application/json":
        raise UnsupportedMediaType(media)


async def read_body(request: Request, model: type[BaseModel], precheck=None) -> BaseModel:
    require_json(request)
    body = await request.body()
    state = request.app.state
    async with state.parse_slots:  # each may rasterise a terrain: bound the memory at once
        return await run_in_threadpool(parse_body, body, model, precheck, state.scenario_cache)


def parse_body(body: bytes, model: type[BaseModel], precheck=None, cache=None) -> BaseModel:
    """Validate strictly (no strings for numbers, no booleans for integers), refusing
    duplicate keys; a cached scenario is taken as it is, not validated again."""
    try:
        data = json.loads(body, object_pairs_hook=_refuse_duplicates)
    except DuplicateKey as err:
        raise user_error(str(err)) from None
    except (ValueError, RecursionError) as err:
        raise user_error(f"malformed JSON: {err}") from None
    if precheck is not None:
        precheck(data)
    key = ScenarioCache.key(data.get("scenario")) if isinstance(data, dict) else None
    cached = cache.get(key) if cache is not None and key else None
    try:
        if cached is not None:  # an instance is taken as it is; the rest is plain JSON values
            parsed = model.model_validate({**data, "scenario": cached}, strict=True)
        else:  # JSON mode: strict, yet arrays are tuples where the model says so
            parsed = model.model_validate_json(body, strict=True)
    except ValidationError as err:
        errors = err.errors(include_url=False, include_context=False, include_input=False)
        raise RequestValidationError([{**e, "loc": ("body", *e["loc"])} for e in errors]) from None
    except (ArithmeticError, TypeError) as err:  # a model check overwhelmed by absurd numbers
        raise user_error(f"numbers out of range: {type(err).__name__}: {err}") from None
    if cache is not None and cached is None and key:
        cache.put(key, getattr(parsed, "scenario", None))
    return parsed


def terrain_work_check(settings: Settings, where: tuple = ("scenario",)):
    """Refuse, before validating it, a peaks terrain whose rasterisation is too much work."""

    def check(data) -> None:
        try:
            scenario = data
            for key in where:
                scenario = scenario[key]
            terrain, bounds = scenario["terrain"], scenario["bounds"]
            if terrain.get("type") != "peaks":
                return
            cells = abs((bounds["x"][1] - bounds["x"][0]) * (bounds["y"][1] - bounds["y"][0]))
            cells /= terrain["cell"] ** 2
            peaks = max(1, len(terrain.get("peaks", [])))
        except Exception:  # malformed: the validation names the field
            return
        if not math.isfinite(cells):  # a non-finite bound or cell: the validation names it
            return
        if cells * peaks > settings.max_terrain_work:
            raise user_error(
                f"{cells:.0f} cells x {peaks} peaks is more terrain than this service "
                f"rasterises (UAVPLAN_MAX_TERRAIN_WORK={settings.max_terrain_work})",
                ("body", *where, "terrain", "cell"),
            )

    return check


def _over_limits(checks) -> None:
    errors = [
        {
            "loc": ("body", *loc),
            "msg": f"{value} is over this service's limit {limit} ({env})",
            "type": "less_than_equal",
        }
        for loc, value, limit, env in checks
        if value > limit
    ]
    if errors:
        raise RequestValidationError(errors)


def scenario_limits(scenario: Scenario, settings: Settings, where: tuple) -> list:
    """The service's limits on a scenario, tighter than the scenario model's own."""
    path = scenario.path
    checks = [
        ((*where, "path", "samples"), path.samples, settings.max_samples, "UAVPLAN_MAX_SAMPLES"),
        (
            (*where, "path", "control_points"),
            path.control_points,
            settings.max_control_points,
            "UAVPLAN_MAX_CONTROL_POINTS",
        ),
    ]
    for name in ("radars", "artillery", "no_fly_zones"):
        count = len(getattr(scenario, name))
        checks.append(((*where, name), count, settings.max_threats, "UAVPLAN_MAX_THREATS"))
    return checks


async def read_plan_request(request: Request) -> PlanRequest:
    settings = request.app.state.settings
    req = await read_body(request, PlanRequest, terrain_work_check(settings))
    _over_limits(
        [(("max_fe",), req.max_fe, settings.max_fe, "UAVPLAN_MAX_FE")]
        + scenario_limits(req.scenario, settings, ("scenario",))
    )
    return req


async def read_experiment_request(request: Request) -> ExperimentRequest:
    settings = request.app.state.settings
    req = await read_body(request, ExperimentRequest, terrain_work_check(settings))
    total = req.runs * len(req.algorithms) * req.max_fe
    _over_limits(
        [
            (("max_fe",), req.max_fe, settings.max_fe, "UAVPLAN_MAX_FE"),
            (
                ("runs",),
                total,
                settings.max_experiment_fe,
                "UAVPLAN_MAX_EXPERIMENT_FE: the FEs of runs x algorithms x max_fe",
            ),
        ]
        + scenario_limits(req.scenario, settings, ("scenario",))
    )
    return req


async def read_plan_carrier(request: Request, model: type[BaseModel]):
    """A body with a plan document under ``plan`` (export, validation)."""
    settings = request.app.state.settings
    where = ("plan", "scenario")
    req = await read_body(request, model, terrain_work_check(settings, where))
    _over_limits(scenario_limits(req.plan.scenario, settings, where))
    return req
