"""Flying the exported mission file itself, leg by leg (``uavplan validate --mission``)."""

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from uavplan.mission.geo import GeoFrame, Origin
from uavplan.mission.mavlink import export_mission
from uavplan.mission.waypoints import MAV_CMD_NAV_WAYPOINT, build_mission, spline_points_m
from uavplan.planner.errors import UserError
from uavplan.planner.plandoc import parse_plan
from uavplan.planner.planning import make_plan
from uavplan.planner.scenario import load_scenario
from uavplan.validator import validate_plan
from uavplan.validator.mission import load_mission, mission_route

from tests.mission.corner import corner_plan, sharp_corner_plan, with_fixed_radius
from tests.validator import handmade
from uavplan.cli import main
from uavplan.commands import with_aircraft_limits

ORIGIN = Origin(46.5, 7.9, 600.0)
ORIGIN_TEXT = "46.5,7.9,600"


@pytest.fixture(scope="module")
def valley_plan():
    # the default plan (seeded routes; at 15ddd7e its samples pass 1.08 m outside the no-fly
    # zone; the plan of 412ca68, 1.44 m off, is flown from data/ below)
    scenario = with_aircraft_limits(load_scenario("valley"), "aerosonde")
    plan = make_plan(scenario, seed=1, max_fe=6000)
    assert plan["feasible"] and plan["init"] == "routes"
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
    assert not [v for v in report["violations"] if v["limit"] == "no_fly"]
    mission = report["mission"]
    assert mission["waypoints"] > 3 and mission["end_action"] == "loiter"
    assert mission["acceptance_radius_m"] == 50.0
    assert 1.0 <= mission["acceptance_radius_min_m"] <= 50.0
    # the tolerance grows by the acceptance radius: the autopilot turns that far before a waypoint
    spline = validate_plan(valley_plan, "aerosonde", origin=ORIGIN)
    tol, spline_tol = report["tolerance"], spline["tolerance"]
    assert tol["cross_track_m"] == pytest.approx(spline_tol["cross_track_m"] + 50.0)
    # the legs are the spline within the exporter's tolerance: the same flight, give or take
    assert report["duration_s"] == pytest.approx(spline["duration_s"], rel=0.05)
    assert report["exposure"]["radar"] == pytest.approx(spline["exposure"]["radar"], abs=300)


def test_the_valley_plan_that_hugged_the_zone_now_flies_clear(tmp_path):
    """The default seed-1 valley plan as planned before the route stage kept off zones
    (5b7cf4f): its spline passes 1.44 m outside the no-fly zone.  Exported with 50 m at every
    waypoint and legs allowed to touch the zone, its mission flew 0.08 m into it; now flyable."""
    plan = parse_plan(
        json.loads((Path(__file__).parent / "data/valley_seed1_hugging.json").read_text())
    )
    zone = plan.scenario.no_fly_zones[0]
    spline = spline_points_m(plan, 1.0)
    assert np.hypot(spline[:, 0] - zone.x, spline[:, 1] - zone.y).min() - zone.radius < 2.0
    path = export(plan, tmp_path, aircraft="aerosonde")
    report = validate_plan(plan, "aerosonde", origin=ORIGIN, mission=str(path))
    assert report["flyable"], report["violations"]
    track = np.array(report["track"], dtype=float)
    assert (np.hypot(track[:, 1] - zone.x, track[:, 2] - zone.y) > zone.radius).all()


def no_fly(report):
    return [v for v in report["violations"] if v["limit"] == "no_fly"]


def test_fitted_radii_keep_the_turns_out_of_a_no_fly_corner(tmp_path):
    """The hand-made path round a zone 1.5 m off: the same waypoints with the old fixed 50 m
    cut into it; with the radii the exporter fits, the Aerosonde stays out."""
    plan = corner_plan()
    path = export(plan, tmp_path, aircraft="aerosonde")
    items = load_mission(path)
    radii = [it.params[1] for it in items[2:] if it.command == MAV_CMD_NAV_WAYPOINT]
    assert min(radii) < 50.0
    # the validator flies each waypoint with its own radius (the takeoff point's is never used)
    assert list(mission_route(items, plan, ORIGIN)[1][1:]) == radii
    fitted = validate_plan(plan, "aerosonde", origin=ORIGIN, mission=str(path))
    assert not no_fly(fitted) and fitted["flyable"], fitted["violations"]
    assert fitted["mission"]["acceptance_radius_min_m"] == min(radii)
    fixed = validate_plan(plan, "aerosonde", origin=ORIGIN, mission=with_fixed_radius(items, 50.0))
    assert no_fly(fixed)


def zone_gaps(plan, report):
    track = np.array(report["track"], dtype=float)
    return [
        float(np.hypot(track[:, 1] - z.x, track[:, 2] - z.y).min() - z.radius)
        for z in plan.scenario.no_fly_zones
    ]


def fitted_radii(items):
    return [it.params[1] for it in items[2:] if it.command == MAV_CMD_NAV_WAYPOINT]


def test_the_turn_model_alone_keeps_a_sharp_corner_out_of_the_zone_inside_it():
    """A 70-degree corner with a 10 m zone inside it: no leg comes near the zone and no leg is
    short, so only the turn model (turn_margins) can shrink the corner's radius.  At 50 m the
    Aerosonde cuts into the zone (measured: 1.52 m); at the fitted radius it keeps out (25 m:
    3.74 m outside).  Stubbing the turn model out leaves 50 m and fails here."""
    plan = sharp_corner_plan()
    items = build_mission(plan, ORIGIN, aircraft="aerosonde").items
    radii = fitted_radii(items)
    assert radii[0] < 50.0 and radii[1:] == [50.0, 50.0]
    fitted = validate_plan(plan, "aerosonde", origin=ORIGIN, mission=items)
    assert fitted["flyable"], fitted["violations"]
    assert zone_gaps(plan, fitted)[0] > 0.0
    fixed = validate_plan(plan, "aerosonde", origin=ORIGIN, mission=with_fixed_radius(items, 50.0))
    assert no_fly(fixed) and zone_gaps(plan, fixed)[0] < 0.0


def test_the_turn_model_keeps_the_outside_of_a_corner_too():
    """The same corner with a 200 m zone outside the turn, its edge about 29 m beyond the
    spline: a radius small enough for the inside zone must not swing the Aerosonde into the
    outside one.  The instant-bank model picked 17 m (17 m at every waypoint flew 0.96 m into
    the outside zone); the model with the roll-in picks one that keeps out of both (38 m:
    1.82 m outside the inner zone, 19.04 m outside the outer one)."""
    plan = sharp_corner_plan(outside=True)
    items = build_mission(plan, ORIGIN, aircraft="aerosonde").items
    assert 17.0 < fitted_radii(items)[0] < 50.0
    report = validate_plan(plan, "aerosonde", origin=ORIGIN, mission=items)
    assert report["flyable"], report["violations"]
    assert min(zone_gaps(plan, report)) > 0.0


def test_the_spline_of_the_corner_plan_is_flyable():
    """The corner case is the mission's: the plan's own spline, flown directly, keeps out."""
    report = validate_plan(corner_plan(), "aerosonde", origin=ORIGIN)
    assert report["flyable"], report["violations"]


def test_validator_takes_param2_waypoint_by_waypoint():
    plan = corner_plan()
    items = build_mission(plan, ORIGIN, aircraft="aerosonde").items
    radii = [7.0 + k for k in range(len(items))]
    items = [
        it.__class__(it.command, it.frame, it.lat, it.lon, it.alt, (0.0, r, 0.0, 0.0))
        if it.command == MAV_CMD_NAV_WAYPOINT and k > 0
        else it
        for k, (it, r) in enumerate(zip(items, radii, strict=True))
    ]
    points, got, about = mission_route(items, plan, ORIGIN)
    pairs = enumerate(zip(items, radii, strict=True))
    waypoint = [r for k, (it, r) in pairs if k > 1 and it.command == MAV_CMD_NAV_WAYPOINT]
    assert list(got[1:]) == waypoint
    assert about["acceptance_radius_m"] == max(waypoint)
    assert about["acceptance_radius_min_m"] == min(waypoint)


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


def test_a_large_goal_radius_does_not_end_the_flight_short_of_the_goal():
    """With --acceptance-radius 300 (written as 255) the mission used to be done 300 m short of
    the goal and still count as at it; now the goal is reached within 5 m or at its line, and
    the goal's radius no longer widens the cross-track tolerance."""
    plan = sharp_corner_plan()
    items = build_mission(plan, ORIGIN, aircraft="aerosonde", acceptance_radius_m=300.0).items
    report = validate_plan(plan, "aerosonde", origin=ORIGIN, mission=items)
    assert report["end"] == "goal"
    mission = report["mission"]
    assert mission["acceptance_radius_m"] == 255.0 and mission["goal_reached_within_m"] == 5.0
    track = np.array(report["track"], dtype=float)
    goal = spline_points_m(plan, 1.0)[-1]
    last = track[-1, 1:3]
    # on the goal's square line (the last leg runs north) or within 5 m of it
    assert last[1] >= goal[1] - 5.0 - 1.0, last
    spline_tol = validate_plan(plan, "aerosonde", origin=ORIGIN)["tolerance"]["cross_track_m"]
    turns = mission["acceptance_radius_turns_m"]
    assert turns < 255.0
    assert report["tolerance"]["cross_track_m"] == pytest.approx(spline_tol + turns, abs=0.01)


def _moved(plan, items, which, dx=0.0, dy=0.0, dz=0.0):
    """``items`` with those at indices ``which`` moved by (dx, dy) metres and dz in height."""
    frame = GeoFrame.for_scenario(ORIGIN, plan.scenario)
    out = list(items)
    for k in which:
        x, y = frame.to_local(items[k].lat, items[k].lon)
        lat, lon = frame.to_geodetic(x + dx, y + dy)
        out[k] = replace(items[k], lat=float(lat), lon=float(lon), alt=items[k].alt + dz)
    return out


def _against_plan(report):
    return [v for v in report["violations"] if v.get("against") == "plan"]


def test_a_mission_edited_away_from_its_plan_is_not_flyable_where_it_strays():
    """A mission flies its own legs; a goal moved 2 km, or a waypoint lowered 200 m, is flown
    as faithfully as the export, and used to pass.  The flight is judged against the plan's
    spline too: the export is flyable, each edit is not, named where it strays."""
    plan = handmade.turn(800.0)
    items = build_mission(plan, ORIGIN).items
    report = validate_plan(plan, "c172x", origin=ORIGIN, mission=items)
    assert report["flyable"], report["violations"]
    assert report["plan_deviation"]["cross_track_m"] < 30.0
    goal = [k for k, it in enumerate(items) if k > 1 and _at(it, items[-1])]
    away = validate_plan(plan, "c172x", origin=ORIGIN, mission=_moved(plan, items, goal, 2000.0))
    assert not away["flyable"]
    (strays,) = _against_plan(away)
    assert strays["axis"] == "cross_track" and strays["achieved"] == pytest.approx(2000, abs=50)
    assert [v["reason"] for v in away["violations"] if v["limit"] == "goal"]
    middle = 2 + (len(items) - 3) // 2
    assert items[middle].command == MAV_CMD_NAV_WAYPOINT and middle not in goal
    low = validate_plan(
        plan, "c172x", origin=ORIGIN, mission=_moved(plan, items, [middle], dz=-200)
    )
    (dips,) = _against_plan(low)
    x, y = GeoFrame.for_scenario(ORIGIN, plan.scenario).to_local(
        items[middle].lat, items[middle].lon
    )
    # the c172x does not dive the whole 200 m between neighbouring waypoints; what it flew is
    # named, well beyond the tolerance
    assert dips["axis"] == "altitude" and 100.0 < dips["achieved"] <= 200.5
    assert dips["achieved"] > 2 * dips["asked"]
    assert math.hypot(dips["x"] - x, dips["y"] - y) < 100.0


def _at(item, other) -> bool:
    return (item.lat, item.lon) == (other.lat, other.lon)


def test_a_mission_flown_at_another_origin_than_its_own_is_refused():
    plan = handmade.turn(800.0)
    items = build_mission(plan, ORIGIN).items
    for origin, what in (
        (Origin(ORIGIN.lat + 0.02, ORIGIN.lon, ORIGIN.alt), r"22\d\d m from the plan.s start"),
        (Origin(ORIGIN.lat, ORIGIN.lon, ORIGIN.alt - 200.0), "but the ground under"),
    ):
        with pytest.raises(UserError, match=f"mission: its home \\(item 0\\) .*{what}.*--origin"):
            validate_plan(plan, "c172x", origin=origin, mission=items)


CORRIDOR_ORIGIN = Origin(47.0, 8.0, 400.0)


@pytest.fixture(scope="module")
def corridor_plan():
    """A plan down a 300 km corridor at 47 degrees whose legs run east past a zone of 5 km: its
    spline keeps 315 m clear of the zone; the mission exported before the legs were read along
    ArduPlane's line (data/corridor47_straight_legs.plan, at 47,8,400) has one 194 km leg."""
    return parse_plan(json.loads((Path(__file__).parent / "data/corridor47_plan.json").read_text()))


def test_a_long_leg_is_flown_along_the_autopilots_line_not_the_local_chord(corridor_plan):
    """ArduPlane flies a leg straight in its north/east offsets from the previous waypoint, which
    bows 807 m off the local straight chord on this 194 km leg at 47 degrees: the old export's
    straight legs kept out of the zone, its flown legs enter it by some 496 m."""
    path = Path(__file__).parent / "data/corridor47_straight_legs.plan"
    report = validate_plan(corridor_plan, "c172x", origin=CORRIDOR_ORIGIN, mission=str(path))
    assert not report["flyable"]
    (no_fly,) = [v for v in report["violations"] if v["limit"] == "no_fly"]
    assert 400.0 < no_fly["achieved"] < 600.0
    assert report["plan_deviation"]["cross_track_m"] > 700.0


def test_the_corridor_mission_exported_now_flies_clear_of_the_zone(corridor_plan):
    items = build_mission(corridor_plan, CORRIDOR_ORIGIN).items
    report = validate_plan(corridor_plan, "c172x", origin=CORRIDOR_ORIGIN, mission=items)
    assert report["flyable"], report["violations"]
    assert report["plan_deviation"]["cross_track_m"] < 60.0
    zone = corridor_plan.scenario.no_fly_zones[0]
    track = np.array(report["track"], dtype=float)
    assert (
        np.hypot(track[:, 1] - zone.x, track[:, 2] - zone.y) - zone.radius
    ).min() > 0.2  # km: 200 m
