"""MAVLink mission export: waypoint reduction, QGC WPL 110 read back by pymavlink, .plan files."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from functools import cache
from types import SimpleNamespace

import numpy as np
import pytest
from pyproj import Geod
from uavplan.mission.geo import GeoFrame, Origin, autopilot_leg
from uavplan.mission.mavlink import export_mission, export_with_mission, mavwp, write_atomically
from uavplan.mission.waypoints import (
    MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    ExportRefused,
    build_mission,
    segment_distances,
    spline_points_m,
)
from uavplan.planner.errors import UserError
from uavplan.planner.plandoc import PlanDocument, parse_plan
from uavplan.planner.planning import plan_document
from uavplan.planner.problem import PathProblem
from uavplan.planner.scenario import load_scenario, parse_scenario

ORIGIN = Origin(47.0, 8.0, 400.0)
LATLON_ROUNDING_M = 0.2  # QGC WPL 110 keeps six decimals of a degree


# -- plans ----------------------------------------------------------------------------------


def hand_laid_plan(scenario, free_points) -> PlanDocument:
    """A plan document whose free control points are given, every figure computed honestly."""
    problem = PathProblem(scenario)
    x = np.asarray(free_points, dtype=float).ravel()
    cost, violation = (float(v[0]) for v in problem.evaluate(x[None]))
    result = SimpleNamespace(
        x=x,
        algorithm="hand-laid",
        seed=0,
        evaluations=1,
        runtime_s=0.0,
        cost=cost,
        violation=violation,
        feasible=violation == 0,
        history=np.array([[1, cost, violation]]),
    )
    return parse_plan(plan_document(problem, result))


@cache
def paper_plan() -> PlanDocument:
    """The shipped paper scenario, swerving south-east of the no-fly zones at 400 m."""
    scenario = load_scenario()
    start, goal = np.array([100.0, 50.0]), np.array([950.0, 500.0])
    t = np.arange(1, 14)[:, None] / 14
    side = np.array([0.468, -0.884])
    xy = start + t * (goal - start) + 130 * np.sin(np.pi * t) * side
    return hand_laid_plan(scenario, np.column_stack([xy, np.full(13, 0.40)]))


@cache
def arc_plan() -> PlanDocument:
    """A path hugging the no-fly zone at (600, 300) r 60 km on a half-circle of control points
    (r 70 km, laid monotone along the start-goal axis, the order the planner keeps)."""
    doc = json.loads(load_scenario().model_dump_json())
    doc["path"]["control_points"] = 9
    u = np.array([850.0, 450.0]) / np.hypot(850.0, 450.0)
    v = np.array([-u[1], u[0]])
    phi = np.radians(np.linspace(180, 0, 7))[:, None]
    arc = np.array([600.0, 300.0]) + 70 * (np.cos(phi) * u - np.sin(phi) * v)
    free = np.vstack([[300, 156], arc, [800, 430]])
    return hand_laid_plan(parse_scenario(doc), np.column_stack([free, np.full(9, 0.42)]))


@cache
def hill_plan(above: float = 0.04) -> PlanDocument:
    """A path whose control points are ``above`` (km; 40 m) the terrain over the hill at
    (700, 120), in a scenario of its own."""
    doc = json.loads(load_scenario().model_dump_json())
    scenario = parse_scenario(doc)
    xs = np.linspace(480, 920, 11)
    ground = scenario.terrain_map.height(xs, np.full_like(xs, 120.0))
    doc["start"] = {"x": 450, "y": 120, "z": 0.1}
    doc["goal"] = {"x": 950, "y": 120, "z": 0.1}
    doc["path"]["control_points"] = 11
    scenario = parse_scenario(doc)
    return hand_laid_plan(scenario, np.column_stack([xs, np.full(11, 120.0), ground + above]))


# -- helpers --------------------------------------------------------------------------------


def local_m(items, scenario):
    """(n, 2) local metres of mission items about ORIGIN, in the scenario's frame."""
    lat = np.array([w.x if hasattr(w, "x") else w.lat for w in items])
    lon = np.array([w.y if hasattr(w, "y") else w.lon for w in items])
    return np.column_stack(GeoFrame.for_scenario(ORIGIN, scenario).to_local(lat, lon))


def load_wpl(tmp_path, content):
    path = tmp_path / "uavplan.mission.waypoints"
    path.write_text(content)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == content.count("\n") - 1
    return loader.wpoints


def distance_to_polyline(poly: np.ndarray, p: np.ndarray) -> float:
    k = int(np.argmin(np.linalg.norm(poly - p, axis=1)))
    near = poly[max(k - 1, 0) : k + 2]
    return min(segment_distances(p[None], a, b)[0] for a, b in zip(near, near[1:], strict=False))


def leg_deviations(spline: np.ndarray, waypoints: np.ndarray, scenario) -> np.ndarray:
    """For each leg between consecutive waypoints, the farthest the spline gets from the line
    ArduPlane flies between them (about ORIGIN), its height sloping evenly."""
    nearest = [int(np.argmin(np.linalg.norm(spline - w, axis=1))) for w in waypoints]
    assert nearest == sorted(nearest), "waypoints out of order along the spline"
    frame = GeoFrame.for_scenario(ORIGIN, scenario)
    lat, lon = frame.to_geodetic(waypoints[:, 0], waypoints[:, 1])
    t = np.linspace(0.0, 1.0, 65)
    out = []
    for k, (i, j) in enumerate(zip(nearest, nearest[1:], strict=False)):
        x, y = autopilot_leg(frame, (lat[k], lon[k]), (lat[k + 1], lon[k + 1]), t)
        z = waypoints[k, 2] + t * (waypoints[k + 1, 2] - waypoints[k, 2])
        line = np.column_stack([x, y, z])
        pieces = [
            segment_distances(spline[i : j + 1], a, b) for a, b in zip(line, line[1:], strict=False)
        ]
        out.append(np.min(pieces, axis=0).max())
    return np.array(out)


# -- QGC WPL 110 round trip -----------------------------------------------------------------


def test_wpl_round_trip_through_mavwp(tmp_path):
    plan = paper_plan()
    content, media_type, filename = export_mission(plan, ORIGIN, "wpl")
    assert media_type.startswith("text/plain") and filename == "paper-table3.waypoints"
    items = load_wpl(tmp_path, content)
    start = np.array(plan.path[0]) * 1000
    goal = np.array(plan.path[-1]) * 1000

    home, takeoff, *waypoints, loiter = items
    assert (home.seq, home.command, home.frame, home.current) == (0, 16, 0, 1)
    assert np.linalg.norm(local_m([home], plan.scenario)[0] - start[:2]) < LATLON_ROUNDING_M
    ground = home_ground_m(plan)
    assert home.z == pytest.approx(ORIGIN.alt + ground, abs=1e-6)  # on the ground under the start
    assert takeoff.z == pytest.approx(start[2] - ground, abs=1e-6)  # up to the start's height
    assert (takeoff.command, takeoff.frame) == (22, 3)
    assert [w.command for w in waypoints] == [16] * len(waypoints)
    assert {w.frame for w in waypoints} == {3}
    assert {w.param2 for w in waypoints} == {50.0}  # the default acceptance radius
    assert (loiter.command, loiter.frame) == (17, 3)

    xyz = np.column_stack([local_m(waypoints, plan.scenario), [w.z + ground for w in waypoints]])
    assert np.linalg.norm(xyz[-1] - goal) < 1.0
    assert np.linalg.norm(local_m([loiter], plan.scenario)[0] - goal[:2]) < 1.0
    spline = spline_points_m(plan, 2.0)
    to_spline = [distance_to_polyline(spline, p) for p in xyz]
    assert max(to_spline) < 0.1 + LATLON_ROUNDING_M  # waypoints lie on the planned spline
    tolerance = 25.0
    assert leg_deviations(spline, np.vstack([start, xyz]), plan.scenario).max() <= tolerance + 1.0
    # altitudes are relative to home on the ground: the path flies 400 m above z = 0
    assert max(w.z for w in waypoints) == pytest.approx(400.0 - ground, abs=1.0)


def test_tolerance_sets_the_waypoint_count_and_bounds_the_deviation():
    plan = paper_plan()
    spline = spline_points_m(plan, 2.0)
    counts = []
    for tolerance in (5.0, 25.0, 200.0):
        mission = build_mission(plan, ORIGIN, tolerance_m=tolerance)
        counts.append(mission.waypoints)
        assert mission.max_deviation_m <= tolerance
        assert mission.max_deviation_m > 0.5 * tolerance  # the reduction uses its allowance
        xyz = np.column_stack(
            [
                local_m(mission.items[2:-1], plan.scenario),
                [w.alt + home_ground_m(plan) for w in mission.items[2:-1]],
            ]
        )
        assert (
            leg_deviations(spline, np.vstack([spline[0], xyz]), plan.scenario).max()
            <= tolerance + 0.5
        )
    assert counts[0] > counts[1] > counts[2] >= 2


def test_default_tolerance_is_half_the_acceptance_radius():
    mission = build_mission(paper_plan(), ORIGIN, acceptance_radius_m=100.0)
    assert mission.tolerance_m == 50.0
    assert {w.params[1] for w in mission.items[2:-1]} == {100.0}


def test_legs_never_cut_into_a_no_fly_zone_the_spline_avoids():
    plan = arc_plan()
    zone = plan.scenario.no_fly_zones[1]
    centre, radius = np.array([zone.x, zone.y]) * 1000, zone.radius * 1000
    spline = spline_points_m(plan, 50.0)
    margin = np.linalg.norm(spline[:, :2] - centre, axis=1).min() - radius
    assert 0 < margin < 8000  # the spline hugs the zone
    mission = build_mission(plan, ORIGIN, tolerance_m=15000.0)
    legs = np.vstack([spline[0, :2], local_m(mission.items[2:-1], plan.scenario)])
    closest = min(
        segment_distances(centre[None], a, b)[0] for a, b in zip(legs, legs[1:], strict=False)
    )
    assert closest >= radius - LATLON_ROUNDING_M


def test_a_coarse_tolerance_still_keeps_every_leg_out_of_the_zones():
    """With --tolerance 1e7 the spline used to be sampled at its start and goal only: one leg,
    unchecked, 47 km deep through a no-fly zone, with a "max deviation" of 0 m."""
    plan = paper_plan()
    mission = build_mission(plan, ORIGIN, tolerance_m=1e7)
    legs = flown_legs(mission.items[1:-1], plan.scenario)  # as ArduPlane flies them
    for zone in plan.scenario.no_fly_zones:
        centre = np.array([zone.x, zone.y]) * 1000
        closest = min(
            segment_distances(centre[None], a, b)[0] for a, b in zip(legs, legs[1:], strict=False)
        )
        assert closest >= zone.radius * 1000 - LATLON_ROUNDING_M
    spline = spline_points_m(plan, 50.0)
    farthest = max(
        distance_to_polyline(np.column_stack([legs, np.zeros(len(legs))]), p)
        for p in np.column_stack([spline[:, :2], np.zeros(len(spline))])[::20]
    )
    assert mission.max_deviation_m == pytest.approx(farthest, rel=0.05) and farthest > 1000


def flown_legs(items, scenario, per_leg=400):
    """(n, 2) local metres along the lines ArduPlane flies between the items' positions."""
    frame = GeoFrame.for_scenario(ORIGIN, scenario)
    ends = [(w.lat, w.lon) for w in items]
    t = np.linspace(0.0, 1.0, per_leg)
    pieces = [
        np.column_stack(autopilot_leg(frame, a, b, t)) for a, b in zip(ends, ends[1:], strict=False)
    ]
    return np.vstack(pieces)


def test_legs_keep_the_terrain_clearance_over_a_hill():
    plan = hill_plan()
    sc = plan.scenario
    spline = spline_points_m(plan, 20.0)
    ground = sc.terrain_map.height(spline[:, 0] / 1000, spline[:, 1] / 1000) * 1000
    floor = min(sc.uav.min_clearance * 1000, (spline[:, 2] - ground).min())
    mission = build_mission(plan, ORIGIN, tolerance_m=2000.0)
    start_z = home_ground_m(plan)
    legs = np.column_stack(
        [
            local_m(mission.items[2:-1], plan.scenario),
            [w.alt + start_z for w in mission.items[2:-1]],
        ]
    )
    legs = np.vstack([spline[0], legs])
    assert mission.waypoints > 2  # a 2 km tolerance alone would fly straight through the hill
    for a, b in zip(legs, legs[1:], strict=False):
        pts = a + np.linspace(0, 1, 400)[:, None] * (b - a)
        clearance = pts[:, 2] - sc.terrain_map.height(pts[:, 0] / 1000, pts[:, 1] / 1000) * 1000
        assert clearance.min() >= floor - 0.5


def test_legs_keep_half_the_splines_margin_above_the_clearance():
    # a mission leg at the clearance itself was flown 1 cm below it by the Aerosonde
    plan = hill_plan(above=0.3)
    sc = plan.scenario
    spline = spline_points_m(plan, 20.0)
    ground = sc.terrain_map.height(spline[:, 0] / 1000, spline[:, 1] / 1000) * 1000
    h_min = sc.uav.min_clearance * 1000
    margin = (spline[:, 2] - ground).min() - h_min
    assert margin > 5.0  # the spline keeps well above the clearance
    mission = build_mission(plan, ORIGIN, tolerance_m=2000.0)
    start_z = home_ground_m(plan)
    legs = np.column_stack(
        [
            local_m(mission.items[2:-1], sc),
            [w.alt + start_z for w in mission.items[2:-1]],
        ]
    )
    legs = np.vstack([spline[0], legs])
    pts = np.vstack(
        [
            a + np.linspace(0, 1, 400)[:, None] * (b - a)
            for a, b in zip(legs[:-1], legs[1:], strict=True)
        ]
    )
    clearance = pts[:, 2] - sc.terrain_map.height(pts[:, 0] / 1000, pts[:, 1] / 1000) * 1000
    assert clearance.min() >= h_min + 0.5 * min(margin, 2000.0) - 0.5


def test_max_items_loosens_the_tolerance_and_says_so():
    plan = paper_plan()
    full = build_mission(plan, ORIGIN)
    mission = build_mission(plan, ORIGIN, max_items=40)
    assert len(mission.items) <= 40 < len(full.items)
    assert mission.tolerance_m > 25.0 >= full.tolerance_m
    assert mission.max_deviation_m <= mission.tolerance_m
    assert mission.notes and "loosened" in mission.notes[0]
    assert mission.items[-2].lat == full.items[-2].lat  # still ends at the goal


def infeasible_plan() -> PlanDocument:
    plan = paper_plan()
    free = np.array(plan.control_points[1:-1])
    free[:, 2] = 0.01  # below the hills
    return hand_laid_plan(plan.scenario, free)


def test_an_infeasible_plan_is_refused_unless_forced():
    low = infeasible_plan()
    assert not low.feasible
    with pytest.raises(ExportRefused, match="plan: infeasible .*terrain.*; not exported"):
        export_with_mission(low, ORIGIN, "wpl")
    mission = export_with_mission(low, ORIGIN, "wpl", force=True)[3]
    assert mission.notes and "exported by force although plan: infeasible" in mission.notes[0]
    notes = export_with_mission(paper_plan(), ORIGIN, "wpl")[3].notes
    assert [n for n in notes if not n.startswith("fence: ")] == []  # the fence's own note only


def test_a_document_that_calls_itself_feasible_is_judged_on_its_control_points():
    low = infeasible_plan()
    clean = {k: 0.0 for k in low.constraints.model_dump()}
    lie = low.model_copy(
        update={"feasible": True, "violation": 0.0, "constraints": clean, "violations": []}
    )
    with pytest.raises(ExportRefused, match="terrain; the document says feasible"):
        export_with_mission(lie, ORIGIN, "wpl")


def test_a_spline_beyond_the_scenarios_bounds_is_refused_unless_forced():
    plan = paper_plan()
    doc = json.loads(plan.scenario.model_dump_json())
    doc["bounds"]["z"] = [0.0, 0.3]  # a ceiling of 300 m under the path's 400 m
    out = hand_laid_plan(parse_scenario(doc), np.array(plan.control_points[1:-1]))
    assert out.feasible and spline_points_m(out, 1000.0)[:, 2].max() > 399.0
    with pytest.raises(ExportRefused, match=r"leaves the scenario's bounds by 0.1 km in z"):
        export_with_mission(out, ORIGIN, "wpl")
    assert export_with_mission(out, ORIGIN, "wpl", force=True)[3].notes


def test_too_few_items_is_a_clear_error():
    with pytest.raises(UserError, match="max_items"):
        build_mission(paper_plan(), ORIGIN, max_items=3)


@pytest.mark.parametrize(("end", "last_command"), [("land", 21), ("none", 16), ("loiter", 17)])
def test_end_action(end, last_command):
    mission = build_mission(paper_plan(), ORIGIN, end=end)
    assert mission.items[-1].command == last_command
    assert len(mission.items) == 2 + mission.waypoints + (end != "none")
    if end == "land":  # on the ground where the 6-degree glide from the goal meets it
        plan = paper_plan()
        land, goal = mission.items[-1], mission.items[-2]
        ahead = np.hypot(*(local_m([land], plan.scenario) - local_m([goal], plan.scenario))[0])
        drop = goal.alt - land.alt
        assert drop == pytest.approx(ahead * np.tan(np.radians(6.0)), abs=0.5)
        xy = local_m([land], plan.scenario)[0] / 1000
        ground = float(plan.scenario.terrain_map.height(*xy)) * 1000
        assert land.alt == pytest.approx(ground - home_ground_m(plan), abs=0.5)


def test_rtl_straight_home_through_a_zone_is_refused():
    """The paper plan's straight line home from the goal crosses no-fly zone 1."""
    with pytest.raises(ExportRefused, match=r"end rtl: .* no_fly_zones\[1\]"):
        build_mission(paper_plan(), ORIGIN, end="rtl")
    forced = build_mission(paper_plan(), ORIGIN, end="rtl", force=True)
    assert forced.items[-1].command == 20


def home_ground_m(plan):
    """The terrain under the start, metres above local z = 0."""
    s = plan.scenario.start
    return float(plan.scenario.terrain_map.height(s.x, s.y)) * plan.scenario.metres_per_unit


@pytest.mark.parametrize("name", ["paper-table3", "valley"])
def test_a_planned_path_exports_within_tolerance(tmp_path, name):
    from uavplan.planner.planning import make_plan

    plan = parse_plan(make_plan(load_scenario(name), seed=3, max_fe=600))
    content, mission = export_with_mission(plan, ORIGIN, "wpl")[0::3]
    items = load_wpl(tmp_path, content)
    assert len(items) == len(mission.items) <= 700
    assert mission.max_deviation_m <= mission.tolerance_m == 25.0
    mpu = plan.scenario.metres_per_unit
    goal = np.array(plan.path[-1]) * mpu
    start = np.array(plan.path[0]) * mpu
    last = items[-2]
    assert np.linalg.norm(local_m([last], plan.scenario)[0] - goal[:2]) < 1.0
    ground = home_ground_m(plan)
    assert last.z == pytest.approx(goal[2] - ground, abs=1e-3)
    spline = spline_points_m(plan, 1.0)
    xyz = np.column_stack(
        [local_m(items[2:-1], plan.scenario), [w.z + ground for w in items[2:-1]]]
    )
    assert leg_deviations(spline, np.vstack([start, xyz]), plan.scenario).max() <= 25.0 + 0.5


# -- the QGroundControl .plan file ----------------------------------------------------------


def test_plan_file_follows_the_qgc_structure(tmp_path):
    from uavplan.aircraft import load_profile

    plan = paper_plan()
    content, media_type, filename = export_mission(plan, ORIGIN, "plan", aircraft="c172x")
    assert (media_type, filename) == ("application/json", "paper-table3.plan")
    doc = json.loads(content)
    assert doc.keys() >= {
        "fileType",
        "version",
        "groundStation",
        "mission",
        "geoFence",
        "rallyPoints",
    }
    assert (doc["fileType"], doc["version"], doc["groundStation"]) == ("Plan", 1, "QGroundControl")
    mission = doc["mission"]
    assert mission.keys() >= {
        "version",
        "firmwareType",
        "vehicleType",
        "cruiseSpeed",
        "hoverSpeed",
        "plannedHomePosition",
        "items",
        "globalPlanAltitudeMode",
    }
    assert mission["version"] == 2
    assert mission["cruiseSpeed"] == load_profile("c172x")["cruise_speed_mps"]

    wpl = load_wpl(tmp_path, export_mission(plan, ORIGIN, "wpl")[0])
    assert mission["plannedHomePosition"] == pytest.approx([wpl[0].x, wpl[0].y, wpl[0].z], abs=1e-6)
    items = mission["items"]
    assert len(items) == len(wpl) - 1  # home is plannedHomePosition, not an item
    for jump_id, (item, w) in enumerate(zip(items, wpl[1:], strict=True), 1):
        assert item.keys() >= {"type", "command", "frame", "params", "autoContinue", "doJumpId"}
        assert (item["type"], item["doJumpId"], item["autoContinue"]) == (
            "SimpleItem",
            jump_id,
            True,
        )
        assert (item["command"], item["frame"]) == (w.command, w.frame)
        assert len(item["params"]) == 7
        assert item["params"] == pytest.approx(
            [w.param1, w.param2, w.param3, w.param4, w.x, w.y, w.z], abs=1e-6
        )

    fence = doc["geoFence"]
    assert (fence["version"], fence["polygons"]) == (2, [])
    zones = plan.scenario.no_fly_zones
    assert len(fence["circles"]) == len(zones) == 2
    written = [c.radius_m for c in build_mission(plan, ORIGIN, aircraft="c172x").fence]
    for circle, zone, radius in zip(fence["circles"], zones, written, strict=True):
        assert (circle["inclusion"], circle["version"]) == (False, 1)
        assert circle["circle"]["radius"] == radius <= zone.radius * 1000
        frame = GeoFrame.for_scenario(ORIGIN, plan.scenario)
        centre = np.array(frame.to_local(*circle["circle"]["center"]))
        assert np.linalg.norm(centre - [zone.x * 1000, zone.y * 1000]) < 1e-3
    assert doc["rallyPoints"] == {"version": 2, "points": []}


def test_fence_items_are_circle_exclusions():
    mission = build_mission(paper_plan(), ORIGIN)
    assert [c.item().command for c in mission.fence] == [MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION] * 2
    assert [c.item().params[0] for c in mission.fence] == [c.radius_m for c in mission.fence]


@pytest.mark.parametrize("origin", [ORIGIN, Origin(65.0, -18.0, 50.0), Origin(-33.9, 151.2, 0.0)])
def test_fence_circles_stay_inside_their_zones_as_every_autopilot_reads_them(origin):
    """Points on a zone's boundary are outside the fence circle by ArduPilot's distance to its
    centre (``Location::get_distance``, computed here from its formula), on PX4's sphere and on
    the ellipsoid, and the circle is the largest whole metre that does so; a circle of the zone's
    own radius would reach past the zone in some reading."""
    plan = paper_plan()
    mission = build_mission(plan, origin)
    frame = GeoFrame.for_scenario(origin, plan.scenario)
    ang = np.random.default_rng(3).uniform(0, 2 * np.pi, 5000)
    lsf = 0.011131884502145034  # ArduPilot's LOCATION_SCALING_FACTOR, metres per 1e-7 degree
    for circle, zone in zip(mission.fence, plan.scenario.no_fly_zones, strict=True):
        r = zone.radius * 1000
        lat, lon = frame.to_geodetic(
            zone.x * 1000 + r * np.cos(ang), zone.y * 1000 + r * np.sin(ang)
        )
        mean = np.radians((lat + circle.lat) / 2)
        ardupilot = np.hypot(lat - circle.lat, (lon - circle.lon) * np.cos(mean)) * 1e7 * lsf
        phi1, phi2 = math.radians(circle.lat), np.radians(lat)
        h = (
            np.sin((phi2 - phi1) / 2) ** 2
            + math.cos(phi1) * np.cos(phi2) * np.sin(np.radians(lon - circle.lon) / 2) ** 2
        )
        px4 = 2 * 6_371_000 * np.arcsin(np.sqrt(h))
        ellipsoid = np.asarray(
            Geod(ellps="WGS84").inv(
                np.full(len(ang), circle.lon), np.full(len(ang), circle.lat), lon, lat
            )[2]
        )
        least = min(ardupilot.min(), px4.min(), ellipsoid.min())
        assert circle.radius_m <= least < r
        assert circle.radius_m > least - 2.0  # the largest: whole metres, 720 boundary points


# -- bad input ------------------------------------------------------------------------------


def test_unknown_format_is_refused():
    with pytest.raises(UserError, match="format"):
        export_mission(paper_plan(), ORIGIN, "kmz")


@pytest.mark.parametrize("text", ["91,8,0", "47,181,0", "nan,8,0", "47;8", "47", "47,8"])
def test_bad_origin_is_refused(text):
    with pytest.raises(UserError, match="origin"):
        Origin.parse(text)


def test_path_beyond_the_pole_is_refused():
    with pytest.raises(UserError, match="origin: .*north pole"):
        build_mission(paper_plan(), Origin(86.0, 0.0, 0.0))


def test_plan_whose_control_points_miss_its_path_is_refused():
    doc = paper_plan().model_dump(mode="json")
    doc["control_points"][5][1] += 10.0
    with pytest.raises(UserError, match="control_points"):
        build_mission(parse_plan(doc), ORIGIN)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("tolerance_m", 0.0),
        ("acceptance_radius_m", -5),
        ("tolerance_m", float("inf")),
        ("tolerance_m", 0.1),
    ],
)
def test_bad_tolerance_or_radius_is_refused(field, value):
    with pytest.raises(UserError, match=field.removesuffix("_m")):
        build_mission(paper_plan(), ORIGIN, **{field: value})


def test_write_atomically_leaves_no_partial_file(tmp_path):
    out = tmp_path / "m.waypoints"
    write_atomically(out, "first\n")
    write_atomically(out, "second\n")
    assert out.read_text() == "second\n"
    assert [p.name for p in tmp_path.iterdir()] == ["m.waypoints"]
    with pytest.raises(UserError, match="out"):
        write_atomically(tmp_path / "missing" / "m.waypoints", "x")


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "uavplan", *args], capture_output=True, text=True, timeout=120
    )


def test_cli_export_writes_the_file(tmp_path):
    plan_file = tmp_path / "plan.json"
    plan_file.write_text(paper_plan().model_dump_json())
    out = tmp_path / "uavplan.mission.plan"
    run = _cli(
        "export", str(plan_file), "--origin", "47,8,400", "--format", "plan", "--out", str(out)
    )
    assert run.returncode == 0, run.stderr
    assert "waypoints" in run.stderr and run.stdout == ""
    assert json.loads(out.read_text())["fileType"] == "Plan"


def test_cli_export_bad_input_is_one_line_and_writes_nothing(tmp_path):
    doc = paper_plan().model_dump(mode="json")
    plan_file = tmp_path / "plan.json"
    out = tmp_path / "uavplan.mission.waypoints"
    cases = [
        (doc, "91,8,0", "latitude"),
        (doc, "47,200,0", "longitude"),
        ({k: v for k, v in doc.items() if k != "path"}, "47,8,0", "path"),
    ]
    for document, origin, word in cases:
        plan_file.write_text(json.dumps(document))
        run = _cli("export", str(plan_file), "--origin", origin, "--out", str(out))
        assert run.returncode == 2
        assert run.stderr.count("\n") == 1 and word in run.stderr and "Traceback" not in run.stderr
        assert not out.exists()


def test_a_leg_across_a_cells_corner_between_two_samples_is_refused():
    """A leg whose samples all clear the ground can still cross the corner of a tall cell
    between two of them: 2.8 m of a leg at 100 m through a 150 m cell, none of its samples
    (12.5 m apart) inside.  Read at the samples alone it passed."""
    from uavplan.mission.waypoints import _LegChecker
    from uavplan.validator.synthetic import flat_scenario, hand_plan

    sc = flat_scenario(4000.0, [500, 500, 100], [3500, 3500, 100], 6)
    heights = np.zeros((40, 40))
    heights[10, 10] = 150.0  # x in [1000, 1100), y in [1000, 1100)
    sc["terrain"] = {"type": "grid", "origin": [0, 0], "cell": 100.0, "heights": heights.tolist()}
    free = np.column_stack([np.linspace(800, 3200, 6), np.linspace(800, 3200, 6) + 600, [100] * 6])
    plan = hand_plan(sc, free)

    def checker_along(offset):  # the line x + y = 2200 - offset, sampled 12.5 m apart
        direction = np.array([1.0, -1.0]) / math.sqrt(2)
        start = np.array([1000.0, 1200.0 - offset]) - 3.1 * direction  # no sample in the cell
        xy = start + np.arange(20)[:, None] * 12.5 * direction
        pts = np.column_stack([xy, np.full(20, 100.0)])
        return _LegChecker(pts, plan, 25.0, GeoFrame.for_scenario(ORIGIN, plan.scenario)), pts

    clip, pts = checker_along(2.0)
    inside = (pts[:, 0] >= 1000) & (pts[:, 0] < 1100) & (pts[:, 1] >= 1000) & (pts[:, 1] < 1100)
    assert not inside.any() and clip.clearance.min() == 100.0  # every sample clears the cell
    assert not clip.ok(0, len(pts) - 1)
    clear, _ = checker_along(-3.0)  # the same line 2.1 m off the corner
    assert clear.ok(0, len(pts) - 1)
