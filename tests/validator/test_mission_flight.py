"""Flying the exported mission file itself, leg by leg (``uavplan validate --mission``)."""

import json

import pytest
from uavplan.mission.geo import Origin
from uavplan.mission.mavlink import export_mission
from uavplan.planner.plandoc import parse_plan
from uavplan.planner.planning import make_plan
from uavplan.planner.scenario import load_scenario
from uavplan.validator import validate_plan

from tests.validator import handmade
from uavplan.cli import main
from uavplan.commands import with_aircraft_limits

ORIGIN = Origin(46.5, 7.9, 600.0)
ORIGIN_TEXT = "46.5,7.9,600"


@pytest.fixture(scope="module")
def valley_plan():
    scenario = with_aircraft_limits(load_scenario("valley"), "aerosonde")
    # the paper's random start: the seeded seed-1 plan hugs the no-fly zone at 1.5 m, and its
    # mission, flown with the 50 m acceptance radius, cuts that corner 8 cm into the zone (the
    # validator says so: not flyable); this test is of the mission flight, not of that margin
    plan = make_plan(scenario, seed=1, max_fe=6000, init="random")
    assert plan["feasible"]
    return parse_plan(plan)


def export(plan, tmp_path, fmt="wpl", **options):
    text, _, name = export_mission(plan, ORIGIN, fmt, **options)
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("fmt", ["wpl", pytest.param("plan", marks=pytest.mark.slow)])
def test_exported_valley_mission_is_flyable_for_the_aerosonde(valley_plan, tmp_path, fmt):
    path = export(valley_plan, tmp_path, fmt, aircraft="aerosonde")
    report = validate_plan(valley_plan, "aerosonde", origin=ORIGIN, mission=str(path))
    assert report["flyable"], report["violations"]
    mission = report["mission"]
    assert mission["waypoints"] > 3 and mission["end_action"] == "loiter"
    assert mission["acceptance_radius_m"] == 50.0
    # the tolerance grows by the acceptance radius: the autopilot turns that far before a waypoint
    spline = validate_plan(valley_plan, "aerosonde", origin=ORIGIN)
    tol, spline_tol = report["tolerance"], spline["tolerance"]
    assert tol["cross_track_m"] == pytest.approx(spline_tol["cross_track_m"] + 50.0)
    # the legs are the spline within the exporter's tolerance: the same flight, give or take
    assert report["duration_s"] == pytest.approx(spline["duration_s"], rel=0.05)
    assert report["exposure"]["radar"] == pytest.approx(spline["exposure"]["radar"], abs=300)


def test_mission_with_a_kink_is_judged_on_the_plan(tmp_path):
    plan = handmade.kink(20.0, 48.3)
    path = export(plan, tmp_path)
    report = validate_plan(plan, "c172x", origin=ORIGIN, mission=str(path))
    assert [v["limit"] for v in report["violations"]] == ["curvature"]
    assert report["mission"]["waypoints"] >= 2


def test_validate_mission_on_the_command_line(valley_plan, tmp_path, capsys):
    plan_file = tmp_path / "valley.json"
    plan_file.write_text(valley_plan.model_dump_json())
    mission = export(valley_plan, tmp_path)
    out = tmp_path / "report.json"
    argv = ["validate", str(plan_file), "--aircraft", "aerosonde", "--mission", str(mission)]
    assert main([*argv, "--origin", ORIGIN_TEXT, "--out", str(out)]) == 0
    assert json.loads(out.read_text())["mission"]["waypoints"] > 3
    assert "the mission" in capsys.readouterr().err
    assert main(argv) == 2  # no --origin: where would the file's latitudes be?
    assert "--origin" in capsys.readouterr().err
    broken = tmp_path / "broken.waypoints"
    broken.write_text("not a mission\n")
    assert main([*argv[:-1], str(broken), "--origin", ORIGIN_TEXT]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "broken.waypoints" in err
