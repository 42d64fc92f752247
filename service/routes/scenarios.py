from functools import lru_cache

from fastapi import APIRouter
from uavplan.planner.scenario import Scenario, load_scenario, shipped_scenarios
from uavplan.service.errors import NotFound
from uavplan.service.schemas import NOT_FOUND, UNAUTHORIZED, ScenarioList

router = APIRouter(prefix="/scenarios", tags=["scenarios"], responses=UNAUTHORIZED)


@router.get("", response_model=ScenarioList)
async def list_scenarios() -> dict:
    """The scenarios shipped with uavplan."""
    return {"scenarios": sorted(shipped_scenarios())}


@router.get("/{name}", response_model=Scenario, responses=NOT_FOUND)
def get_scenario(name: str) -> Scenario:  # sync: validating rasterises terrain, off the loop
    """One shipped scenario, ready to send back in a plan request."""
    if name not in shipped_scenarios():
        raise NotFound(f"no shipped scenario {name!r}; GET /scenarios lists them")
    return _load(name)


@lru_cache(maxsize=16)
def _load(name: str) -> Scenario:
    return load_scenario(name)
