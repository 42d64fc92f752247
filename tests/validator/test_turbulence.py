"""Light turbulence must not decide a verdict: flyable twins stay flyable, real failures fail.

The plans in ``data/`` are an outside tester's (a gentle weave, a 2 deg climb, a safe skim over a
crest; a skim below the asked clearance, a weave of turns tighter than the aircraft's).  With
the altitude loop at its old gain (0.2 /s) the twins missed the 21.94 m altitude tolerance by
1-4 m in one seeded gust."""

import json
from pathlib import Path

import pytest
from uavplan.mission.geo import Origin
from uavplan.planner.plandoc import parse_plan
from uavplan.validator import Conditions, validate_plan

DATA = Path(__file__).parent / "data"
ORIGIN = Origin(47.0, 8.0, 400.0)
AIRS = [Conditions(0.0, 0.0, "light"), Conditions(270.0, 10.0, "light")]


def _fly(name, conditions):
    plan = parse_plan(json.loads((DATA / f"{name}.json").read_text()))
    return validate_plan(plan, "c172x", ORIGIN, conditions=conditions)


@pytest.mark.parametrize("conditions", AIRS, ids=["light", "light-wind"])
@pytest.mark.parametrize("name", ["weave_gentle", "climb2_500", "skim_ok"])
def test_flyable_twins_stay_flyable_in_light_turbulence(name, conditions):
    report = _fly(name, conditions)
    assert report["flyable"], report["violations"]
    # with margin: a gust is not a coin toss on the tolerance
    assert report["errors"]["altitude_max_m"] < 0.8 * report["tolerance"]["altitude_m"]


@pytest.mark.parametrize(("name", "limit"), [("skim", "clearance"), ("weave_tight", "curvature")])
def test_real_failures_still_fail_in_light_turbulence(name, limit):
    report = _fly(name, AIRS[1])
    assert not report["flyable"]
    assert limit in {v["limit"] for v in report["violations"]}


def test_a_turn_near_the_limit_stays_flyable_in_light_turbulence():
    """A 90-degree level turn of 452 m at its tightest, 3 % wider than the c172x's 438 m: with the
    turn limit read from the airspeed flown, the gusts' swings of the airspeed made it a
    curvature violation while the aircraft flew within 9 m of it; the ground speed holds still."""
    plan = parse_plan(json.loads((DATA / "turn_458.json").read_text()))
    assert validate_plan(plan, "c172x")["flyable"]
    report = validate_plan(plan, "c172x", conditions=AIRS[0])  # the default origin
    assert report["flyable"], report["violations"]
