"""The verdict on hand-made c172x paths: the right limit, at the right place (issue 13).

The c172x turns no tighter than about 440 m and climbs about 6 degrees; each path is 4 km, about
80 s of flight."""

import json
import math
import os

import numpy as np
import pytest
from uavplan.aircraft import load_profile
from uavplan.mission.geo import Origin
from uavplan.planner.errors import UserError
from uavplan.validator import Conditions, validate_plan
from uavplan.validator import report as report_module
from uavplan.validator.reference import ReferencePath

from tests.validator import handmade

AIRCRAFT = "c172x"
R_MIN = load_profile(AIRCRAFT)["probed"]["min_turn_radius_m"]


def kinds(report):
    return sorted({v["limit"] for v in report["violations"]})


def only(report, limit):
    return [v for v in report["violations"] if v["limit"] == limit]


def test_weave_of_150_m_turns_is_curvature_at_each_turn():
    plan = handmade.weave(267.0)
    assert 1 / ReferencePath(np.asarray(plan.control_points)).curvature.max() == pytest.approx(
        150, abs=3
    )
    report = validate_plan(plan, AIRCRAFT)
    assert not report["flyable"]
    turns = only(report, "curvature")
    # the seven free points make seven bends; each is named where the path bends
    assert len(turns) == 7
    assert sorted(round(v["x"]) for v in turns)[1:-1] == [1199, 1600, 2000, 2400, 2801]
    assert min(v["asked"] for v in turns) == pytest.approx(150, abs=3)
    # the limit is R_min at the speed flown there: a turn flown faster is wider
    cruise = load_profile(AIRCRAFT)["cruise_speed_mps"]
    for v in turns:
        speed = flown_mean(report, 4, v["t_start_s"], v["t_end_s"])
        assert v["achieved"] == pytest.approx(R_MIN * (speed / cruise) ** 2, rel=0.01)
        assert v["achieved"] == pytest.approx(R_MIN, rel=0.03)


def flown_mean(report, column, t0, t1):
    track = np.array(report["track"])
    rows = (track[:, 0] >= t0) & (track[:, 0] <= t1)
    return float(track[rows, column].mean())


def test_gentle_weave_is_flyable():
    report = validate_plan(handmade.weave(30.0), AIRCRAFT)
    assert report["flyable"], report["violations"]
    assert report["limits"]["path"]["min_turn_radius_m"] > 2 * R_MIN


def test_20_degree_kink_at_135_m_is_curvature_at_the_kink():
    report = validate_plan(handmade.kink(20.0, 48.3), AIRCRAFT)
    (turn,) = report["violations"]
    assert turn["limit"] == "curvature"
    assert turn["asked"] == pytest.approx(135, abs=3)
    assert (turn["x"], turn["y"]) == pytest.approx((2000, 0), abs=10)
    # the aircraft cut the corner by a few metres: tracking alone would have let it pass
    assert report["errors"]["cross_track_max_m"] < report["tolerance"]["cross_track_m"]


def test_sharp_km_kink_is_one_curvature_stretch_asking_the_path_radius():
    """A 75 deg corner rounded by points 40 m apart in a km plan: the path's samples crowd
    about the corner, and the report must still name one stretch, at the path's own radius."""
    report = validate_plan(handmade.kink_km(75.0, 0.04), AIRCRAFT, Origin(47.0, 8.0, 400.0))
    (turn,) = only(report, "curvature")
    path_radius = report["limits"]["path"]["min_turn_radius_m"]
    assert path_radius < 50
    assert turn["asked"] == pytest.approx(path_radius, rel=0.01)
    assert turn["achieved"] == pytest.approx(R_MIN, rel=0.01)
    assert turn["t_end_s"] - turn["t_start_s"] > 1.0


def test_flag_runs_widen_by_distance_on_uneven_samples():
    s = np.r_[np.arange(0.0, 1000.0, 100.0), np.arange(1000.0, 1100.0, 1.0)]
    flag = np.zeros(len(s), bool)
    flag[[12, 20, 40, 60]] = True  # at 1002, 1010, 1030 and 1050 m
    assert report_module._runs(s, flag, 25.0) == [(10, 85)]
    assert report_module._runs(s, flag, 5.0) == [(10, 25), (35, 45), (55, 65)]


def test_skim_6_7_m_over_a_crest_when_10_m_is_asked_is_clearance_at_the_crest():
    report = validate_plan(handmade.crest(6.7), AIRCRAFT)
    assert kinds(report) == ["clearance"]
    (low,) = report["violations"]
    assert low["asked"] == 10.0 and low["achieved"] == pytest.approx(6.7, abs=1.5)
    assert low["x"] == pytest.approx(handmade.LENGTH / 2, abs=60)
    assert report["clearance_min"] == low["achieved"]
    assert report["end"] == "goal"


def test_77_degree_end_climb_is_climb_at_the_end_and_a_missed_goal():
    report = validate_plan(handmade.end_climb(100.0, 23.0), AIRCRAFT)
    (climb,) = only(report, "climb")
    assert climb["asked"] == pytest.approx(77, abs=1)
    assert climb["x"] > handmade.LENGTH - 100
    (goal,) = only(report, "goal")
    assert goal["achieved"] > report["tolerance"]["altitude_m"]
    assert "below" in goal["reason"]


def test_a_9_degree_climb_is_climb_and_says_the_speed_its_limit_is_for():
    """The c172x's limit (5.8 deg) is probed at cruise; slowed towards its protection speed it
    climbs steeper than that, which the item shows beside the limit."""
    report = validate_plan(handmade.steady_climb(9.0), AIRCRAFT)
    (climb,) = only(report, "climb")
    cruise = load_profile(AIRCRAFT)["cruise_speed_mps"]
    assert climb["asked"] == pytest.approx(9.0, abs=0.3) and climb["achieved"] < 6.5
    assert climb["limit_airspeed_mps"] == cruise
    assert climb["flown_airspeed_mps"] < cruise - 2 and climb["flown"] > climb["achieved"]


def test_2_degree_climb_is_flyable():
    report = validate_plan(handmade.steady_climb(2.0), AIRCRAFT)
    assert report["flyable"], report["violations"]


@pytest.mark.parametrize("far", [0.0, 600_000.0])
def test_a_450_m_turn_is_flyable_at_the_origin_and_600_km_from_it(far):
    plan = handmade.turn(503.0, far)
    radius = 1 / ReferencePath(np.asarray(plan.control_points)).curvature.max()
    assert radius == pytest.approx(450, abs=3)
    report = validate_plan(plan, AIRCRAFT, origin=Origin(47.0, 8.0, 0.0))
    assert report["flyable"], report["violations"]


def test_report_has_the_scenario_fields_and_echoes_the_conditions():
    conditions = Conditions(250.0, 10.0, "light")
    report = validate_plan(handmade.weave(30.0), AIRCRAFT, conditions=conditions)
    assert report["conditions"] == {
        "wind_from_deg": 250.0,
        "wind_speed_ms": 10.0,
        "turbulence": "light",
    }
    assert report["exposure"] == {"radar": 0.0, "artillery": 0.0}
    fuel = report["fuel"]
    assert fuel["start_kg"] == pytest.approx(260 * 0.45359237, abs=0.01)
    # about 17 kg/h at cruise: 80 s burns a few hundred grams
    assert 0.1 < fuel["used_kg"] < 1.0
    assert fuel["remaining_kg"] == pytest.approx(fuel["start_kg"] - fuel["used_kg"], abs=0.02)
    assert fuel["reserve_kg"] == pytest.approx(
        fuel["used_kg"] / report["duration_s"] * 1800, rel=0.02
    )
    json.dumps(report)


def test_crosswind_is_flown_along_the_ground_path():
    """20 m/s from the north on a path due east: the aircraft crabs, its track stays on it."""
    report = validate_plan(handmade.steady_climb(0.0), AIRCRAFT, conditions=Conditions(0, 20))
    assert report["flyable"], report["violations"]
    assert report["errors"]["cross_track_max_m"] < 10
    # a ground speed of sqrt(50^2 - 20^2) = 45.8 m/s over 4 km
    assert report["duration_s"] == pytest.approx(4000 / math.sqrt(50**2 - 20**2), rel=0.05)


def test_turns_tighter_than_a_crabbed_aircraft_can_fly_are_curvature_in_a_crosswind():
    """300 m turns heading east in 35 m/s from the north: crabbed 44 degrees, the c172x's tightest
    ground turn is R_min (gs / V_cruise)^2 / cos(crab) = R_min sqrt(1 - (35/50)^2), 313 m, not the
    223 m of R_min (gs / V_cruise)^2, which passed this weave flown no tighter than 430 m."""
    plan = handmade.weave(133.0)
    assert 1 / ReferencePath(np.asarray(plan.control_points)).curvature.max() == pytest.approx(
        300, abs=3
    )
    report = validate_plan(plan, AIRCRAFT, conditions=Conditions(0, 35))
    assert not report["flyable"]
    turns = only(report, "curvature")
    assert len(turns) >= 2
    crabbed = R_MIN * math.sqrt(1 - (35 / 50) ** 2)
    assert all(v["achieved"] > 0.98 * crabbed and v["flown"] > v["achieved"] for v in turns)


@pytest.mark.parametrize("period", [50.0, 100.0])
def test_a_porpoise_of_one_or_two_seconds_is_a_climb(period):
    """Free points 12 m above and below the level every half period: the path climbs at up to
    26 degrees (50 m) and 14 (100 m).  At 50 m, 1 s of the c172x's flight (the shortest window),
    it gained no height over any window of 1, 2 or 4 s and passed, while the 100 m one, asking
    half the angle, failed."""
    report = validate_plan(handmade.porpoise(period, 12.0), AIRCRAFT)
    assert not report["flyable"]
    climbs = only(report, "climb")
    assert climbs
    assert max(v["asked"] for v in climbs) > 2 * max(v["achieved"] for v in climbs)


def test_same_turbulent_flight_same_report():
    conditions = Conditions(90.0, 5.0, "moderate")
    plan = handmade.weave(30.0)
    assert validate_plan(plan, AIRCRAFT, conditions=conditions) == validate_plan(
        plan, AIRCRAFT, conditions=conditions
    )


def test_no_output_files_and_nothing_on_stdout(tmp_path, capfd, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # a start JSBSim cannot trim prints its complaints on stdout: they must not show
    high = validate_plan(handmade.weave(30.0), AIRCRAFT, origin=Origin(47.0, 8.0, 12000.0))
    assert "cannot trim" in high["violations"][0]["reason"]
    validate_plan(handmade.weave(30.0), AIRCRAFT)
    assert capfd.readouterr().out == ""
    assert os.listdir(tmp_path) == []


def _doc(plan):
    return json.loads(plan.model_dump_json())


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (lambda d: d["control_points"].pop(3), "control_points: the plan has 10"),
        (lambda d: d["control_points"][0].__setitem__(0, 5.0), "control_points[0]"),
        (lambda d: d["control_points"][-1].__setitem__(2, 900.0), "goal"),
        (lambda d: d["control_points"][4].__setitem__(1, 1e300), "control_points[4]"),
        (lambda d: d["scenario"].__setitem__("unit", "km"), "control_points"),
    ],
)
def test_a_plan_not_of_its_scenario_is_refused_in_one_line(edit, needle):
    doc = _doc(handmade.weave(30.0))
    edit(doc)
    with pytest.raises(UserError, match=needle.replace("[", r"\[").replace("]", r"\]")) as err:
        validate_plan(doc, AIRCRAFT)
    assert "\n" not in str(err.value)


def test_too_little_fuel_for_the_reserve_is_fuel():
    """3 kg: enough for the 80 s flight, not for 30 minutes more."""
    plan = handmade.weave(30.0)
    profile = load_profile(AIRCRAFT) | {"fuel_kg": 3.0}
    report = _fly_profile(plan, profile)
    (fuel,) = only(report, "fuel")
    assert report["fuel"]["start_kg"] == pytest.approx(3.0, abs=0.01)
    assert fuel["asked"] == report["fuel"]["reserve_kg"] > fuel["achieved"]
    assert report["end"] == "goal" and not report["flyable"]


def test_angle_of_attack_near_the_stall_is_stall():
    """A profile whose stall angle lies just above its cruise angle of attack (about 1 deg)."""
    profile = load_profile(AIRCRAFT) | {"stall_alpha_deg": 2.5}
    report = _fly_profile(handmade.steady_climb(2.0), profile)
    stalls = only(report, "stall")
    assert stalls and all(v["asked"] == 0.5 and v["achieved"] > 0.5 for v in stalls)


def test_track_through_a_no_fly_zone_and_a_radar_is_named():
    plan = handmade.through_zones()
    report = validate_plan(plan, AIRCRAFT)
    (zone,) = only(report, "no_fly")
    assert zone["zone"] == 0 and zone["achieved"] == pytest.approx(200, abs=10)
    assert zone["x"] == pytest.approx(3000, abs=60)
    # the radar's circle of 300 m spans 600 m of the straight track
    assert report["exposure"]["radar"] == pytest.approx(600, abs=10)
    assert report["exposure"]["artillery"] == 0.0


def _fly_profile(plan, profile):
    from uavplan.mission.geo import DEFAULT_ORIGIN, GeoFrame
    from uavplan.validator import _clearance_function
    from uavplan.validator.conditions import STILL_AIR
    from uavplan.validator.flight import fly
    from uavplan.validator.report import build_report

    sc = plan.scenario
    ref = ReferencePath(np.asarray(plan.control_points))
    clearance = _clearance_function(sc.terrain_map, 1.0)
    log = fly(profile, ref, GeoFrame.for_scenario(DEFAULT_ORIGIN, sc), clearance)
    return build_report(profile, sc, ref, log, 0.0, STILL_AIR)


def test_a_path_beyond_the_scenarios_bounds_is_bounds_where_it_leaves_them():
    """The planner's paths stay in their bounds (control points clipped to them); a hand-laid
    one that swerves 600 m north across a bound at y = 300 is named there, however easily the
    aircraft flies it, and its twin inside the bounds is flyable."""
    plan = handmade.bulge(600.0, 300.0)
    path = ReferencePath(np.asarray(plan.control_points))
    beyond = path.points[:, 1].max() - 300.0
    assert plan.feasible and beyond > 100.0
    report = validate_plan(plan, AIRCRAFT)
    assert kinds(report) == ["bounds"]
    (out,) = only(report, "bounds")
    assert out["axis"] == "y" and out["achieved"] == pytest.approx(beyond, abs=0.05)
    assert out["x"] == pytest.approx(2000.0, abs=50.0) and out["flown"] > 0.9 * beyond
    assert validate_plan(handmade.bulge(600.0, 1000.0), AIRCRAFT)["flyable"]


DATA = os.path.join(os.path.dirname(__file__), "data")


def data_plan(name):
    with open(os.path.join(DATA, name)) as f:
        return json.load(f)


def test_turn_flown_fast_in_a_descent_is_judged_at_that_speed():
    """A 75-degree turn of 450 m in an 8.2-degree descent: the Cessna, at idle, gathers speed to
    about 57 m/s, where 30 degrees of bank turn no tighter than about 560 m.  Judged with the
    airspeed flown in place of the probe's, the limit stayed at about 430 m and it passed, with a
    cross-track error just inside the tolerance; flown level the same turn is flyable."""
    level = validate_plan(data_plan("level_turn_450.json"), AIRCRAFT)
    assert level["flyable"], level["violations"]
    report = validate_plan(data_plan("descending_turn_450.json"), AIRCRAFT)
    assert kinds(report) == ["curvature"]
    (turn,) = only(report, "curvature")
    assert turn["asked"] == pytest.approx(448, abs=2)
    cruise = load_profile(AIRCRAFT)["cruise_speed_mps"]
    speed = flown_mean(report, 4, turn["t_start_s"], turn["t_end_s"])
    assert speed > 1.1 * cruise
    # R_min (gs / cruise)^2 / cos(gamma) at about the speed flown (gs = tas cos(gamma))
    assert turn["achieved"] == pytest.approx(R_MIN * (speed / cruise) ** 2, rel=0.04)
    assert turn["achieved"] > 1.2 * turn["asked"]


def test_wall_thinner_than_a_guidance_step_is_terrain():
    """A ridge 4 m thick and 150 m tall across a level path at 100 m stands between two logged
    rows (5 m apart); the legs between rows are read cell by cell."""
    report = validate_plan(data_plan("thin_wall.json"), AIRCRAFT)
    assert not report["flyable"]
    (hit,) = only(report, "terrain")
    assert hit["achieved"] == pytest.approx(100 - 150, abs=1)
    assert hit["x"] == pytest.approx(1502, abs=5)
    assert report["clearance_min"] == pytest.approx(-50, abs=1)


def test_zone_narrower_than_a_guidance_step_is_no_fly():
    report = validate_plan(data_plan("thin_zone.json"), AIRCRAFT)
    (inside,) = only(report, "no_fly")
    # the zone (radius 2.2 m) is centred 0.6 m beside the line flown (y 1500 +- 2)
    assert 1.0 < inside["achieved"] <= 2.2
    assert inside["x"] == pytest.approx(1502, abs=5)
