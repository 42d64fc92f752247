"""Per-waypoint acceptance radii: a vehicle that turns early must not cut into a no-fly zone."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from uavplan.aircraft import load_profile
from uavplan.mission.geo import GeoFrame, Origin
from uavplan.mission.mavlink import export_mission, mavwp
from uavplan.mission.waypoints import (
    DEFAULT_ACCEPTANCE_RADIUS_M,
    MAV_CMD_NAV_WAYPOINT,
    TurnModel,
    build_mission,
    eas2tas_squared,
    segment_distances,
    spline_points_m,
    turn_tracks,
)
from uavplan.validator.flight import l1_distance
from uavplan.validator.mission import mission_route

from tests.mission.corner import GAP, corner_plan, sharp_corner_plan, with_fixed_radius
from tests.mission.test_waypoints import paper_plan

ORIGIN = Origin(46.5, 7.9, 600.0)
LATLON_ROUNDING_M = 0.2
AIRCRAFT = ("aerosonde", "c172x")


def waypoints_m(mission, plan) -> np.ndarray:
    """(n, 3) local metres of the takeoff and every waypoint, z above the plan's z = 0."""
    items = [it for it in mission.items[1:] if it.command in (22, MAV_CMD_NAV_WAYPOINT)]
    frame = GeoFrame.for_scenario(ORIGIN, plan.scenario)
    x, y = frame.to_local(np.array([it.lat for it in items]), np.array([it.lon for it in items]))
    ground = mission.home.alt - ORIGIN.alt
    return np.column_stack([x, y, [it.alt + ground for it in items]])


def zone_of(plan):
    zone = plan.scenario.no_fly_zones[0]
    return np.array([zone.x, zone.y]), zone.radius


def closest_turn_approach(wps, radii, model, centre) -> np.ndarray:
    """Per corner: the nearest the turn model's track comes to ``centre``."""
    a, b, c = wps[:-2, :2], wps[1:-1, :2], wps[2:, :2]
    switch = np.asarray(radii) * eas2tas_squared(ORIGIN.alt + wps[1:-1, 2])
    track, along = turn_tracks(a, b, c, switch, model)
    dist = np.hypot(track[..., 0] - centre[0], track[..., 1] - centre[1])
    beyond = along > np.hypot(*(c - b).T)[:, None]
    return np.where(beyond, np.inf, dist).min(axis=1)


@pytest.mark.parametrize("name", ["aerosonde", "c172x"])
def test_turn_model_is_the_validators_l1(name):
    model, profile = TurnModel.of(name), load_profile(name)
    assert model.speed_mps == profile["cruise_speed_mps"]
    assert model.l1_m == pytest.approx(l1_distance(profile, model.speed_mps))
    assert model.bank_limit_rad == pytest.approx(math.radians(profile["bank_limit_deg"]))


def test_eas2tas_squared_is_the_isa_density_ratio():
    assert eas2tas_squared(0.0) == pytest.approx(1.0)
    assert eas2tas_squared(1500.0) == pytest.approx(1.225 / 1.0581, rel=2e-3)
    assert eas2tas_squared(3000.0) == pytest.approx(1.225 / 0.9092, rel=2e-3)


@pytest.mark.parametrize("name", ["aerosonde", "c172x"])
def test_switching_earlier_cuts_deeper_into_the_corner(name):
    model = TurnModel.of(name)
    a, b, c = np.array([[0.0, 0.0]]), np.array([[2000.0, 0.0]]), np.array([[2000.0, 2000.0]])
    inside = b[0] + np.array([-1.0, 1.0]) * 30.0  # on the bisector, inside the left turn
    nearest = []
    for switch in (5.0, 25.0, 50.0, 100.0):
        track, along = turn_tracks(a, b, c, np.array([switch]), model)
        start = track[0, 0]
        assert start == pytest.approx(b[0] - [switch, 0.0])  # on the leg, that far before b
        nearest.append(np.hypot(*(track[0] - inside).T).min())
        # settling onto the new leg within the horizon: its overshoot has passed its peak
        off = np.abs(track[0, :, 0] - 2000.0)[along[0] > 0]
        assert off[-1] < min(6.0, 0.5 * off.max())  # the c172x, rolling in: 5.06 m
    assert nearest == sorted(nearest, reverse=True)
    assert nearest[0] - nearest[-1] > 5.0


def test_radii_shrink_near_the_zone_and_nowhere_else():
    plan = corner_plan()
    mission = build_mission(plan, ORIGIN, aircraft="aerosonde")
    radii = np.array(mission.acceptance_radii_m)
    params = [it.params[1] for it in mission.items[2:] if it.command == MAV_CMD_NAV_WAYPOINT]
    assert params == list(radii)
    wps = waypoints_m(mission, plan)
    centre, zone_r = zone_of(plan)
    to_edge = np.hypot(*(wps[1:, :2] - centre).T) - zone_r
    near = to_edge < 150.0
    assert near.sum() >= 5
    assert (radii[near] < DEFAULT_ACCEPTANCE_RADIUS_M).all()
    assert (radii[~near] == DEFAULT_ACCEPTANCE_RADIUS_M).all() and (~near).any()
    assert (radii >= 1.0).all() and (radii == np.floor(radii)).all()  # whole metres, as ArduPlane
    # every reduced radius is in the notes, item by item
    listed = {
        int(k): float(r) for k, r in re.findall(r"item (\d+): (\d+) m", " ".join(mission.notes))
    }
    assert listed == {k + 2: r for k, r in enumerate(radii) if r < DEFAULT_ACCEPTANCE_RADIUS_M}


def test_the_fitted_turns_keep_out_of_the_zone_where_the_fixed_radius_cuts_in():
    plan = corner_plan()
    mission = build_mission(plan, ORIGIN, aircraft="aerosonde")
    model = TurnModel.of("aerosonde")
    wps = waypoints_m(mission, plan)
    centre, zone_r = zone_of(plan)
    fitted = closest_turn_approach(wps, mission.acceptance_radii_m[:-1], model, centre)
    fixed = closest_turn_approach(wps, np.full(len(wps) - 2, 50.0), model, centre)
    assert fitted.min() >= zone_r + GAP / 2 - LATLON_ROUNDING_M
    assert fixed.min() < zone_r  # the old fixed 50 m: the turn enters the zone
    assert (fitted >= fixed - 1e-9).all()


def test_legs_keep_half_the_splines_margin_from_the_zone():
    plan = corner_plan()
    centre, zone_r = zone_of(plan)
    spline = spline_points_m(plan, 1.0)
    margin = np.hypot(*(spline[:, :2] - centre).T).min() - zone_r
    assert margin == pytest.approx(GAP, abs=0.01)
    wps = waypoints_m(build_mission(plan, ORIGIN), plan)
    pairs = zip(wps[:-1, :2], wps[1:, :2], strict=True)
    legs = [segment_distances(centre[None], a, b)[0] for a, b in pairs]
    assert min(legs) >= zone_r + margin / 2 - LATLON_ROUNDING_M


def test_legs_cut_no_deeper_than_the_spline_into_a_radar():
    plan = corner_plan("radars")
    radar = plan.scenario.radars[0]
    centre = np.array([radar.x, radar.y])
    mission = build_mission(plan, ORIGIN)
    wps = waypoints_m(mission, plan)
    pairs = zip(wps[:-1, :2], wps[1:, :2], strict=True)
    legs = [segment_distances(centre[None], a, b)[0] for a, b in pairs]
    slack = 0.01 * mission.tolerance_m  # THREAT_DEPTH_SLACK
    assert min(legs) >= radar.radius - slack - LATLON_ROUNDING_M
    # without the rule the 25 m tolerance cuts 23 m into it (measured): the legs hug the arc
    assert mission.max_deviation_m < 5.0


@pytest.mark.parametrize("plan", [corner_plan, paper_plan], ids=["corner", "paper"])
def test_no_waypoint_circle_overlaps_the_next(plan):
    plan = plan()
    mission = build_mission(plan, ORIGIN)
    wps = waypoints_m(mission, plan)
    legs = np.hypot(*np.diff(wps[1:, :2], axis=0).T)
    radii = np.array(mission.acceptance_radii_m)
    assert (radii[:-1] + radii[1:] <= legs + LATLON_ROUNDING_M).all()
    assert radii[0] <= np.hypot(*(wps[1, :2] - wps[0, :2])) / 2 + LATLON_ROUNDING_M


def test_without_an_aircraft_every_profiles_turn_is_allowed_for():
    plan = sharp_corner_plan()
    each = [build_mission(plan, ORIGIN, aircraft=a).acceptance_radii_m for a in AIRCRAFT]
    both = build_mission(plan, ORIGIN).acceptance_radii_m
    assert both == list(np.minimum(*each))
    assert "aerosonde's and c172x's L1 turns" in " ".join(build_mission(plan, ORIGIN).notes)


def test_the_paper_plan_keeps_the_default_everywhere():
    mission = build_mission(paper_plan(), ORIGIN)
    assert set(mission.acceptance_radii_m) == {DEFAULT_ACCEPTANCE_RADIUS_M}
    assert not [n for n in mission.notes if "acceptance radius" in n]  # the fence's note stays


def test_fitted_radii_read_back_from_wpl_and_plan(tmp_path):
    plan = corner_plan()
    radii = build_mission(plan, ORIGIN, aircraft="aerosonde").acceptance_radii_m
    text, _, _ = export_mission(plan, ORIGIN, "wpl", aircraft="aerosonde")
    path = tmp_path / "corner.waypoints"
    path.write_text(text)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == text.count("\n") - 1
    wpl = [w.param2 for w in loader.wpoints[2:] if w.command == MAV_CMD_NAV_WAYPOINT]
    assert wpl == radii
    doc = json.loads(export_mission(plan, ORIGIN, "plan", aircraft="aerosonde")[0])
    items = doc["mission"]["items"]
    assert [it["params"][1] for it in items if it["command"] == MAV_CMD_NAV_WAYPOINT] == radii
    # the old export, for comparison, wrote one radius
    old = with_fixed_radius(build_mission(plan, ORIGIN).items, 50.0)
    assert {it.params[1] for it in old[2:] if it.command == MAV_CMD_NAV_WAYPOINT} == {50.0}


@pytest.mark.parametrize(("asked", "written"), [(50.7, 50.0), (300.0, 255.0), (0.4, 1.0)])
def test_the_asked_radius_is_written_as_arduplane_flies_it(asked, written):
    """ArduPlane truncates param2 to whole metres and caps it at 255: the file says so."""
    mission = build_mission(paper_plan(), ORIGIN, acceptance_radius_m=asked)
    assert mission.acceptance_radius_m == written
    assert set(mission.acceptance_radii_m) == {written}
    assert any(f"{asked:g} m written as {written:g} m" in n for n in mission.notes)


def test_the_validator_flies_param2_as_arduplane_keeps_it():
    plan = corner_plan()
    items = build_mission(plan, ORIGIN, aircraft="aerosonde").items
    odd = with_fixed_radius(items, 50.7)
    assert list(mission_route(odd, plan, ORIGIN)[1][1:]) == [50.0] * 10
    assert list(mission_route(with_fixed_radius(items, 400.0), plan, ORIGIN)[1][1:]) == [255.0] * 10
    assert list(mission_route(with_fixed_radius(items, 0.5), plan, ORIGIN)[1][1:]) == [50.0] * 10
