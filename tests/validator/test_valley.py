"""The shipped UAV-scale scenario, and the loop planner -> aircraft limits -> flight."""

import pytest
from uavplan.planner.planning import make_plan
from uavplan.planner.scenario import load_scenario
from uavplan.validator import planning_limits, validate_plan

from uavplan.commands import with_aircraft_limits


def test_valley_is_a_uav_scale_scenario():
    sc = load_scenario("valley")
    assert sc.unit == "m"
    width, depth = sc.bounds.x[1] - sc.bounds.x[0], sc.bounds.y[1] - sc.bounds.y[0]
    assert 10_000 <= width <= 30_000 and 10_000 <= depth <= 30_000
    assert 300 <= sc.terrain_map.heights.max() <= 1500
    assert sc.radars and sc.artillery and sc.no_fly_zones


def test_plan_with_aircraft_limits_is_flyable():
    sc = with_aircraft_limits(load_scenario("valley"), "aerosonde")
    limits = planning_limits("aerosonde", "m", (0.0, 1200.0))  # the valley's bounds z
    assert sc.uav.max_climb_deg == pytest.approx(limits["max_climb_deg"])
    assert sc.uav.max_curvature == pytest.approx(limits["max_curvature"])
    plan = make_plan(sc, seed=1, max_fe=6000)
    assert plan["feasible"]
    report = validate_plan(plan, "aerosonde")
    assert report["flyable"], report["violations"]
    assert report["errors"]["altitude_max_m"] < report["tolerance"]["altitude_m"]


@pytest.mark.slow
def test_paper_plan_flies_with_the_c172x_and_keeps_its_reserve():
    """The shipped paper scenario planned and flown end to end: about 5.7 simulated hours,
    landing with more than the 30-minute reserve (validator/README.md)."""
    plan = make_plan(load_scenario("paper-table3"), seed=1)
    report = validate_plan(plan, "c172x")
    assert report["end"] == "goal"
    assert report["duration_s"] > 5 * 3600
    assert report["flyable"], report["violations"]
    assert report["fuel"]["remaining_kg"] > report["fuel"]["reserve_kg"] > 0
