"""The end actions beyond the goal: a straight-in landing and the vehicle's own return home,
checked against bounds, zones and terrain on hand-made flat scenarios."""

from __future__ import annotations

import math

import numpy as np
import pytest
from uavplan.mission.endings import LAND_GLIDE_DEG
from uavplan.mission.geo import GeoFrame, Origin
from uavplan.mission.waypoints import (
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    ExportRefused,
    build_mission,
)
from uavplan.validator.synthetic import flat_scenario, hand_plan

ORIGIN = Origin(-33.9, 151.2, 35.0)
HEIGHT = 200.0  # the path's height above the flat ground, metres
GOAL_X = 4000.0


def straight_plan(**edits):
    """Due east at 200 m from (500, 2000) to (4000, 2000), in 8 x 4 km of flat ground."""
    sc = flat_scenario(8000.0, [500, 2000, HEIGHT], [GOAL_X, 2000, HEIGHT], 6)
    sc["bounds"] = {"x": [0, 8000], "y": [0, 4000], "z": [0, 1000]}
    for key, value in edits.items():
        sc[key] = value
    free = np.column_stack([np.linspace(1000, 3500, 6), np.full(6, 2000.0), np.full(6, HEIGHT)])
    return hand_plan(sc, free)


def local(plan, item) -> np.ndarray:
    frame = GeoFrame.for_scenario(ORIGIN, plan.scenario)
    return np.array(frame.to_local(item.lat, item.lon), dtype=float)


def test_land_touches_down_where_the_glide_from_the_goal_meets_the_ground():
    plan = straight_plan()
    mission = build_mission(plan, ORIGIN, end="land")
    land = mission.items[-1]
    assert land.command == MAV_CMD_NAV_LAND
    ahead = HEIGHT / math.tan(math.radians(LAND_GLIDE_DEG))  # 1902.9 m
    assert local(plan, land) == pytest.approx([GOAL_X + ahead, 2000.0], abs=0.5)
    assert land.alt == pytest.approx(0.0, abs=0.2)  # on the ground, which is home's height
    before = mission.items[-2]  # the slope is flown from the goal
    assert local(plan, before) == pytest.approx([GOAL_X, 2000.0], abs=0.5)
    assert any(f"{ahead:.0f} m long" in note for note in mission.notes)


def test_land_into_a_no_fly_zone_is_refused_and_forced_says_so():
    zone = {"x": 5000.0, "y": 2000.0, "radius": 100.0}
    plan = straight_plan(no_fly_zones=[zone])
    with pytest.raises(ExportRefused, match=r"end land: .* crosses no_fly_zones\[0\]"):
        build_mission(plan, ORIGIN, end="land")
    forced = build_mission(plan, ORIGIN, end="land", force=True)
    assert any(n.startswith("exported by force although end land") for n in forced.notes)
    assert forced.items[-1].command == MAV_CMD_NAV_LAND


def test_land_beyond_the_bounds_is_refused():
    plan = straight_plan(bounds={"x": [0, 5000], "y": [0, 4000], "z": [0, 1000]})
    with pytest.raises(ExportRefused, match="leaves the scenario's bounds"):
        build_mission(plan, ORIGIN, end="land")


def test_land_skimming_a_ridge_short_of_the_touchdown_is_refused():
    # the glide passes x = 5000 at 200 - 1000 tan 6 = 94.9 m; a 90 m ridge leaves it 4.9 m over
    ridge = {"x": 5000.0, "y": 2000.0, "height": 90.0, "sx": 60.0, "sy": 3000.0}
    plan = straight_plan(terrain={"type": "peaks", "cell": 10.0, "peaks": [ridge]})
    with pytest.raises(
        ExportRefused, match=r"passes [0-9] m over the terrain at \((49|50)[0-9]{2}, 2000\)"
    ):
        build_mission(plan, ORIGIN, end="land")


def test_land_on_a_hillside_is_refused():
    hill = {"x": 6600.0, "y": 2000.0, "height": 150.0, "sx": 600.0, "sy": 3000.0}
    plan = straight_plan(terrain={"type": "peaks", "cell": 10.0, "peaks": [hill]})
    with pytest.raises(ExportRefused, match="on ground that rises or falls"):
        build_mission(plan, ORIGIN, end="land")


def test_rtl_through_a_zone_is_refused():
    # the path bows north round a zone that sits on the straight line home
    sc_zone = {"x": 2250.0, "y": 2000.0, "radius": 300.0}
    sc = flat_scenario(8000.0, [500, 2000, HEIGHT], [GOAL_X, 2000, HEIGHT], 6)
    sc["bounds"] = {"x": [0, 8000], "y": [0, 4000], "z": [0, 1000]}
    sc["no_fly_zones"] = [sc_zone]
    sc["uav"]["max_curvature"] = 0.01
    free = np.column_stack(
        [np.linspace(1000, 3500, 6), [2300, 2800, 2900, 2900, 2800, 2300], np.full(6, HEIGHT)]
    )
    plan = hand_plan(sc, free)
    assert plan.feasible
    with pytest.raises(ExportRefused, match=r"end rtl: .* crosses no_fly_zones\[0\] \(600 m"):
        build_mission(plan, ORIGIN, end="rtl")
    assert build_mission(plan, ORIGIN, end="loiter").items  # the plan itself is fine


def test_rtl_notes_the_altitude_its_straight_return_needs():
    hill = {"x": 2000.0, "y": 2000.0, "height": 120.0, "sx": 400.0, "sy": 400.0}
    plan = straight_plan(terrain={"type": "peaks", "cell": 10.0, "peaks": [hill]})
    mission = build_mission(plan, ORIGIN, end="rtl")
    assert mission.items[-1].command == MAV_CMD_NAV_RETURN_TO_LAUNCH
    need = plan.scenario.terrain_map.height(np.linspace(500, 4000, 3501), np.full(3501, 2000.0))
    home = float(plan.scenario.terrain_map.height(500.0, 2000.0))
    want = need.max() + plan.scenario.uav.min_clearance - home  # about 130 m
    (note,) = [n for n in mission.notes if "RTL altitude" in n]
    assert f"at least {want:.0f} m above home" in note


def test_rtl_reads_its_altitude_on_the_autopilots_line_not_the_chord():
    """A 300 km return due west at 65 degrees: ArduPlane flies it along the parallel (straight in
    its north/east offsets), which runs about L^2 tan(lat) / (8 R) = 3.8 km south of the local
    chord at its middle; a 300 m hill there, 3.8 km off the chord, sets the RTL altitude."""
    y0, height = 50_000.0, 200.0
    sc = flat_scenario(320_000.0, [10_000, y0, height], [310_000, y0, height], 6)
    sc["bounds"] = {"x": [0, 320_000], "y": [0, 100_000], "z": [0, 2000]}
    sc["terrain"] = {"type": "peaks", "cell": 200.0, "peaks": []}
    free = np.column_stack([np.linspace(60_000, 260_000, 6), np.full(6, y0), np.full(6, height)])
    flat = hand_plan(sc, free)
    frame = GeoFrame.for_scenario(Origin(65.0, 10.0, 0.0), flat.scenario)
    (lat_goal, lat_home), (lon_goal, lon_home) = frame.to_geodetic(
        np.array([310_000.0, 10_000.0]), np.array([y0, y0])
    )
    assert abs(lat_goal - lat_home) < 1e-6  # the chord's two ends lie on one parallel
    mid_x, mid_y = frame.to_local(lat_goal, (lon_goal + lon_home) / 2)
    assert 3_500.0 < y0 - mid_y < 4_100.0
    hill = {"x": float(mid_x), "y": float(mid_y), "height": 300.0, "sx": 600.0, "sy": 600.0}
    sc["terrain"]["peaks"] = [hill]
    plan = hand_plan(sc, free)
    assert float(plan.scenario.terrain_map.height(mid_x, y0)) < 1.0  # nothing under the chord
    mission = build_mission(plan, Origin(65.0, 10.0, 0.0), end="rtl")
    (note,) = [n for n in mission.notes if "RTL altitude" in n]
    need = float(plan.scenario.terrain_map.height(mid_x, mid_y)) + 10.0  # the min_clearance
    assert f"at least {need:.0f} m above home" in note


def test_loiter_writes_the_aircrafts_own_circle():
    from uavplan.mission.waypoints import MAV_CMD_NAV_LOITER_UNLIM

    plan = straight_plan()
    for aircraft, radius in (("c172x", 486.0), ("aerosonde", 101.0), (None, 486.0)):
        (item,) = [i for i in build_mission(plan, ORIGIN, aircraft=aircraft).items[-1:]]
        assert item.command == MAV_CMD_NAV_LOITER_UNLIM
        # V^2 / (g tan bank) + 10 %, up: 50^2 / (9.80665 tan 30) = 441.5, 25^2 / (g tan 35) = 91.0
        assert item.params[2] == radius


def test_loiter_round_a_goal_by_a_hill_is_refused():
    # 486 m east of the goal, a hill 250 m high: the c172x's 486 m circle at 200 m flies over its
    # top, the path (ending at the goal) and the Aerosonde's 101 m circle keep far from it
    hill = {"x": GOAL_X + 486.0, "y": 2000.0, "height": 250.0, "sx": 150.0, "sy": 150.0}
    plan = straight_plan(terrain={"type": "peaks", "cell": 10.0, "peaks": [hill]})
    assert plan.feasible
    with pytest.raises(ExportRefused, match=r"end loiter: .* 486 m.* under uav.min_clearance"):
        build_mission(plan, ORIGIN, aircraft="c172x")
    # the Aerosonde's 100 m circle stays clear of it
    assert build_mission(plan, ORIGIN, aircraft="aerosonde").items


def test_loiter_into_a_zone_is_refused_and_one_past_the_bounds_noted():
    zone = {"x": GOAL_X, "y": 2700.0, "radius": 300.0}  # 400 m from the goal, off the path
    plan = straight_plan(no_fly_zones=[zone])
    with pytest.raises(ExportRefused, match=r"end loiter: .* crosses no_fly_zones\[0\]"):
        build_mission(plan, ORIGIN, aircraft="c172x")
    near_edge = straight_plan(bounds={"x": [0, 4300], "y": [0, 4000], "z": [0, 1000]})
    notes = build_mission(near_edge, ORIGIN, aircraft="c172x").notes
    assert any("end loiter: " in n and "leaves the bounds" in n for n in notes)
