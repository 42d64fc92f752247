"""Flying hand-laid plans with the Aerosonde: what is flyable, and what the report names."""

import json

import numpy as np
import pytest
from uavplan.aircraft import load_profile
from uavplan.aircraft.envelope import limits_at
from uavplan.mission.geo import Origin
from uavplan.validator import validate_plan
from uavplan.validator.conditions import STILL_AIR
from uavplan.validator.flight import fly
from uavplan.validator.reference import ReferencePath
from uavplan.validator.report import build_report
from uavplan.validator.synthetic import flat_scenario, hand_plan

from tests.validator.conftest import SIZE, Z0, step_climb_plan, weave_plan

UAV = "aerosonde"
REPORT_KEYS = {
    "aircraft",
    "flyable",
    "duration_s",
    "errors",
    "limits",
    "violations",
    "track",
    "conditions",
    "exposure",
    "clearance_min",
    "energy",
}


def kinds(report):
    return {v["limit"] for v in report["violations"]}


def test_gentle_plan_is_flyable_with_small_errors(gentle_plan):
    report = validate_plan(gentle_plan, UAV)
    assert REPORT_KEYS <= set(report)
    assert report["flyable"] and report["end"] == "goal"
    assert report["violations"] == []
    assert report["errors"]["cross_track_max_m"] < 5.0
    assert report["errors"]["altitude_max_m"] < 5.0
    assert report["duration_s"] == pytest.approx(SIZE / 25.0, rel=0.15)
    assert (
        report["limits"]["path"]["min_turn_radius_m"]
        > load_profile(UAV)["probed"]["min_turn_radius_m"]
    )
    expected = {"altitude_m": Z0, **limits_at(load_profile(UAV), Z0)}
    assert report["limits"]["aircraft"] == pytest.approx(expected, abs=0.006)
    track = report["track"]
    assert all(len(row) == 7 for row in track)
    assert track[0][1:4] == pytest.approx([0.0, SIZE / 2, Z0], abs=1.0)
    assert track[-1][1] == pytest.approx(SIZE, abs=30.0)
    json.dumps(report)  # JSON-ready


def test_same_plan_same_report(gentle_plan):
    assert validate_plan(gentle_plan, UAV) == validate_plan(gentle_plan, UAV)


@pytest.mark.parametrize("origin", [Origin(-33.9, 151.2, 500.0), Origin(31.5, 35.5, -420.0)])
def test_origin_moves_the_flight_not_the_verdict(gentle_plan, origin):
    """Sydney, and the Dead Sea shore: the path's 300 m is then below sea level."""
    report = validate_plan(gentle_plan, UAV, origin=origin)
    assert report["flyable"]
    assert report["errors"]["cross_track_max_m"] < 5.0


def test_climb_beyond_the_aircraft_is_named_climb():
    plan = step_climb_plan(300.0)  # about 16 degrees at its steepest
    report = validate_plan(plan, UAV)
    probed = load_profile(UAV)["probed"]
    assert not report["flyable"]
    assert report["limits"]["path"]["max_climb_deg"] > 1.5 * probed["max_climb_deg"]
    climbs = [v for v in report["violations"] if v["limit"] == "climb"]
    assert climbs, report["violations"]
    worst = max(climbs, key=lambda v: v["asked"])
    # what it achieves is its sustained climb, give or take the airspeed it trades away
    assert worst["achieved"] == pytest.approx(probed["max_climb_deg"], abs=2.5)
    assert worst["asked"] > worst["achieved"] + 5
    assert 1000 < worst["x"] < 2000  # where the path climbs
    assert "tracking" in kinds(report)  # and it falls behind the path


def test_turn_tighter_than_the_minimum_radius_is_named_curvature():
    plan = weave_plan(900.0)
    report = validate_plan(plan, UAV)
    r_min = load_profile(UAV)["probed"]["min_turn_radius_m"]
    assert report["limits"]["path"]["min_turn_radius_m"] < 0.85 * r_min
    turns = [v for v in report["violations"] if v["limit"] == "curvature"]
    assert turns and not report["flyable"]
    assert all(v["asked"] < r_min for v in turns)
    assert all(v["achieved"] > 0.9 * r_min for v in turns)


def test_path_into_terrain_is_named_terrain():
    scenario = flat_scenario(SIZE, [0, SIZE / 2, Z0], [SIZE, SIZE / 2, Z0], 5)
    scenario["terrain"]["peaks"] = [
        {"x": SIZE / 2, "y": SIZE / 2, "height": 600, "sx": 300, "sy": 300}
    ]
    plan = hand_plan(scenario, [[SIZE * (i + 1) / 6, SIZE / 2, Z0] for i in range(5)])
    report = validate_plan(plan, UAV)
    assert not report["flyable"] and report["end"] == "terrain"
    (hit,) = [v for v in report["violations"] if v["limit"] == "terrain"]
    assert hit["achieved"] < 0 and hit["asked"] == 10.0  # the scenario's min_clearance
    assert 1000 < hit["x"] < SIZE / 2
    (goal,) = [v for v in report["violations"] if v["limit"] == "goal"]
    assert "hit the terrain" in goal["reason"]
    assert report["duration_s"] < SIZE / 2 / 25.0


def test_dive_beyond_the_airspeed_band_is_named_dive():
    plan = step_climb_plan(-250.0)
    report = validate_plan(plan, UAV)
    assert "dive" in kinds(report)
    assert not report["flyable"]


def test_progress_is_reported(gentle_plan):
    calls = []
    validate_plan(gentle_plan, UAV, progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1][0] == pytest.approx(calls[-1][1])
    assert all(done <= total + 1e-9 or total == calls[-1][1] for done, total in calls)


def test_stall_ends_the_flight_and_is_named(gentle_plan):
    """A profile whose minimum airspeed lies above its cruise: the monitor must call a stall."""
    profile = load_profile(UAV) | {"airspeed_min_mps": 26.0}
    ref = ReferencePath(np.asarray(gentle_plan.control_points))
    log = fly(profile, ref, Origin(47.0, 8.0, 0.0), lambda x, y, z: z)
    report = build_report(profile, gentle_plan.scenario, ref, log, 0.0, STILL_AIR)
    assert report["end"] == "stall" and not report["flyable"]
    (stall,) = [v for v in report["violations"] if v["limit"] == "stall"]
    assert stall["asked"] == 26.0 and stall["achieved"] < 26.0
    assert report["duration_s"] < 5.0


def test_an_untrimmable_start_is_not_flyable(gentle_plan):
    """At 12 000 m above MSL the c172x cannot be trimmed at cruise: valid input, and the answer
    is no (it used to be refused as bad input, exit 2)."""
    report = validate_plan(gentle_plan, "c172x", origin=Origin(47.0, 8.0, 12000.0))
    assert not report["flyable"] and report["end"] == "untrimmed"
    (goal,) = report["violations"]
    assert goal["limit"] == "goal" and "cannot trim c172x" in goal["reason"]
    length = ReferencePath(np.asarray(gentle_plan.control_points)).length
    assert goal["achieved"] == pytest.approx(length, abs=0.01)  # the whole path left unflown
    assert report["errors"] is None and report["track"] == []
    json.dumps(report)


def test_steep_climb_at_4000_m_nears_the_stall_angle():
    """A 12 deg climb: at sea level only beyond the climb; at 4000 m the Aerosonde also pulls its
    angle of attack within the 2 deg margin of its 14 deg stall."""
    plan = step_climb_plan(150.0)
    low = validate_plan(plan, UAV, origin=Origin(47.0, 8.0, 0.0))
    high = validate_plan(plan, UAV, origin=Origin(47.0, 8.0, 3700.0))
    assert "climb" in kinds(low) and "stall" not in kinds(low)
    (stall,) = [v for v in high["violations"] if v["limit"] == "stall"]
    assert stall["asked"] == 12.0 and 12.0 < stall["achieved"] < 14.0
    assert 1000 < stall["x"] < 2000  # in the climb
