"""The functions the workers run for each kind of job. They return JSON-ready dicts, checked
against their response model in the worker so the event loop only forwards them."""

from __future__ import annotations

import hashlib
import json

from pydantic import ValidationError
from uavplan.planner.errors import UserError
from uavplan.planner.planning import make_plan
from uavplan.planner.scenario import Scenario
from uavplan.service.caches import ByteBudgetCache
from uavplan.service.schemas import PlanResponse

# per worker process; its budget is set from UAVPLAN_TERRAIN_CACHE_BYTES when the worker starts
terrain_cache = ByteBudgetCache(96 << 20)


def lean(scenario: Scenario) -> Scenario:
    """A copy without its rasterised terrain (megabytes to pickle per task); the worker
    rebuilds that once per terrain and keeps it."""
    copy = scenario.model_copy()
    copy.__dict__.pop("terrain_map", None)  # where functools.cached_property keeps it
    return copy


def _with_terrain(scenario: Scenario) -> Scenario:
    terrain_json = scenario.model_dump_json(include={"bounds", "terrain"}).encode()
    key = hashlib.sha256(terrain_json).hexdigest()  # a grid's JSON would be a 1 MB key
    if (terrain := terrain_cache.get(key)) is not None:
        scenario.__dict__["terrain_map"] = terrain
    else:
        terrain_cache.put(key, scenario.terrain_map)
    return scenario


def plan_task(
    scenario: Scenario, *, algorithm: str, seed: int, max_fe: int, init="routes", progress=None
):
    scenario = _with_terrain(scenario)
    doc = make_plan(
        scenario, algorithm=algorithm, seed=seed, max_fe=max_fe, progress=progress, init=init
    )
    try:  # the validated Scenario itself, so the check does not rasterise the terrain again
        plan = PlanResponse.model_validate({**doc, "scenario": scenario})
    except ValidationError as err:
        if all(e["type"] == "finite_number" for e in err.errors()):
            raise UserError(
                "scenario: the plan's costs overflow to infinity (at "
                f"{', '.join(str(e['loc'][0]) for e in err.errors()[:3])}); are weights or "
                "lengths absurdly large?"
            ) from None
        raise
    return plan.model_dump(mode="json")


def lean_plan(plan):
    return plan.model_copy(update={"scenario": lean(plan.scenario)})


def validate_task(
    plan, *, aircraft: str, origin, conditions=None, mission=False, progress=None
) -> dict:
    """The flyability report; with ``mission``, of the mission exported with the default
    options at ``origin`` (the default origin when none is given), flown leg by leg."""
    from uavplan.mission.geo import DEFAULT_ORIGIN
    from uavplan.mission.waypoints import build_mission
    from uavplan.validator import Conditions, validate_plan

    plan = plan.model_copy(update={"scenario": _with_terrain(plan.scenario)})
    items = build_mission(plan, origin or DEFAULT_ORIGIN).items if mission else None
    report = validate_plan(
        plan,
        aircraft=aircraft,
        origin=origin or DEFAULT_ORIGIN,
        progress=progress,
        conditions=Conditions(**(conditions or {})),
        mission=items,
    )
    return json.loads(json.dumps(report))  # plain JSON types, whatever numpy left in it


def export_task(plan, origin, fmt: str, progress=None, **options) -> tuple[str, str, str, list]:
    """(content, media type, file name, the exporter's notes)."""
    from uavplan.mission.mavlink import export_with_mission

    plan = plan.model_copy(update={"scenario": _with_terrain(plan.scenario)})
    content, media_type, filename, mission = export_with_mission(plan, origin, fmt, **options)
    return content, media_type, filename, list(mission.notes)


def experiment_task(scenario: Scenario, *, algorithms, runs: int, max_fe: int, progress=None):
    """The runs one after another in this worker (the pool's other workers serve others),
    reporting progress and honouring cancellation between runs."""
    from uavplan.planner.experiment import aggregate, run_one

    doc = scenario.model_dump(mode="json")
    wanted = [(a, seed) for seed in range(1, runs + 1) for a in algorithms]
    records = {}
    for done, (algorithm, seed) in enumerate(wanted):
        if progress is not None:
            progress(done, len(wanted))
        records[algorithm, seed] = run_one(doc, algorithm, seed, max_fe)
    return aggregate(scenario.name, list(algorithms), runs, max_fe, records)
