"""The exported mission read as a vehicle reads it: home replaced by the arming point on the
ground, every waypoint's height above MSL against the plan's, legs against pyproj's geodesics."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pyproj import Geod
from scipy.interpolate import BSpline
from uavplan.mission.geo import GeoFrame, Origin
from uavplan.mission.mavlink import export_with_mission, mavwp
from uavplan.planner.path import clamped_knots
from uavplan.planner.plandoc import parse_plan
from uavplan.planner.planning import make_plan
from uavplan.planner.scenario import load_scenario

GEOD = Geod(ellps="WGS84")
ORIGINS = [Origin(-33.9, 151.2, 10.0), Origin(0.0, 30.0, 1200.0), Origin(65.0, -18.0, 50.0)]
RELATIVE, GLOBAL = 3, 0  # MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_FRAME_GLOBAL


@pytest.fixture(scope="module")
def shipped_plan():
    """The shipped scenario planned as the README's first commands do (GBSO-CR, seed 1)."""
    return parse_plan(make_plan(load_scenario(), seed=1))


def ground_under_start_amsl(plan, origin) -> float:
    s = plan.scenario.start
    return origin.alt + float(plan.scenario.terrain_map.height(s.x, s.y)) * 1000.0


def dense_spline_m(plan) -> np.ndarray:
    """The plan's B-spline in local metres, 20 000 samples (about 60 m apart)."""
    ctrl = np.asarray(plan.control_points) * plan.scenario.metres_per_unit
    spline = BSpline(clamped_knots(len(ctrl), 3), ctrl, 3)
    return spline(np.linspace(0.0, 1.0, 20_000))


def planned_amsl_at(plan, origin, local_xy: np.ndarray) -> np.ndarray:
    """The plan's height above MSL at the spline point nearest each local (x, y): refined by a
    parabola through the three nearest samples' heights, which are at most 60 m apart."""
    pts = dense_spline_m(plan)
    out = []
    for p in local_xy:
        d = np.hypot(*(pts[:, :2] - p).T)
        k = int(np.clip(np.argmin(d), 1, len(pts) - 2))
        seg = pts[k - 1 : k + 2]
        t = np.linspace(0, 1, 201)
        fine = np.vstack(
            [seg[0] + t[:, None] * (seg[1] - seg[0]), seg[1] + t[:, None] * (seg[2] - seg[1])]
        )
        out.append(fine[np.argmin(np.hypot(*(fine[:, :2] - p).T)), 2])
    return origin.alt + np.array(out)


def flown_amsl(items, arming_amsl: float) -> np.ndarray:
    """Each item's height above MSL as the autopilot takes it, home being the arming point."""
    out = []
    for item in items:
        frame, alt = item["frame"], item["alt"]
        assert frame in (RELATIVE, GLOBAL), f"unexpected altitude frame {frame}"
        out.append(arming_amsl + alt if frame == RELATIVE else alt)
    return np.array(out)


def wpl_items(tmp_path, content) -> list[dict]:
    path = tmp_path / "m.waypoints"
    path.write_text(content)
    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    return [
        {"command": w.command, "frame": w.frame, "lat": w.x, "lon": w.y, "alt": w.z}
        for w in loader.wpoints
    ]


def plan_items(content) -> list[dict]:
    doc = json.loads(content)
    mission = doc["mission"]
    assert mission["globalPlanAltitudeMode"] == 1  # QGC's "Relative": above home
    lat, lon, amsl = mission["plannedHomePosition"]
    items = [{"command": 16, "frame": GLOBAL, "lat": lat, "lon": lon, "alt": amsl}]
    for item in mission["items"]:
        assert item["AltitudeMode"] == 1 and item["frame"] == RELATIVE
        assert item["Altitude"] == item["params"][6]
        p = item["params"]
        items.append(
            {
                "command": item["command"],
                "frame": item["frame"],
                "lat": p[4],
                "lon": p[5],
                "alt": p[6],
            }
        )
    return items


@pytest.mark.parametrize("fmt", ["wpl", "plan"])
@pytest.mark.parametrize("origin", ORIGINS, ids=lambda o: f"lat{o.lat:g}")
def test_a_vehicle_armed_on_the_ground_flies_the_plans_heights(tmp_path, shipped_plan, origin, fmt):
    plan = shipped_plan
    content, _, _, mission = export_with_mission(plan, origin, fmt)
    items = wpl_items(tmp_path, content) if fmt == "wpl" else plan_items(content)
    frame = GeoFrame.for_scenario(origin, plan.scenario)
    start = np.array(plan.path[0]) * 1000.0

    # as ArduPilot does: home (seq 0) becomes the arming point, here the ground under the start
    arming = ground_under_start_amsl(plan, origin)
    home = items[0]
    assert abs(home["alt"] - arming) < 5.0
    assert np.hypot(*(np.array(frame.to_local(home["lat"], home["lon"])) - start[:2])) < 0.2
    amsl = flown_amsl(items[1:], arming)

    takeoff, waypoints, end = items[1], items[2:-1], items[-1]
    assert takeoff["command"] == 22
    assert abs(amsl[0] - (origin.alt + start[2])) < 5.0  # up to the start's height
    assert [w["command"] for w in waypoints] == [16] * len(waypoints)
    local = np.column_stack(
        frame.to_local([w["lat"] for w in waypoints], [w["lon"] for w in waypoints])
    )
    errors = np.abs(amsl[1:-1] - planned_amsl_at(plan, origin, local))
    assert errors.max() <= mission.tolerance_m
    assert errors.max() < 0.5  # in fact: waypoints are samples of the spline itself
    assert end["command"] == 17 and abs(amsl[-1] - (origin.alt + plan.path[-1][2] * 1000)) < 0.01


@pytest.mark.parametrize("origin", ORIGINS, ids=lambda o: f"lat{o.lat:g}")
def test_legs_match_the_geodesics_within_half_a_percent(shipped_plan, origin):
    plan = shipped_plan
    _, _, _, mission = export_with_mission(plan, origin, "wpl")
    frame = GeoFrame.for_scenario(origin, plan.scenario)
    route = [mission.items[1], *mission.items[2:-1]]  # takeoff at the start, then the waypoints
    lat = np.array([w.lat for w in route])
    lon = np.array([w.lon for w in route])
    x, y = frame.to_local(lat, lon)
    local = np.hypot(np.diff(x), np.diff(y))
    geodesic = GEOD.inv(lon[:-1], lat[:-1], lon[1:], lat[1:])[2]
    assert np.abs(local / geodesic - 1).max() < 0.005
    assert abs(local.sum() / geodesic.sum() - 1) < 0.005
    # and the whole flight, home to goal, against the planned length
    planned = np.linalg.norm(np.diff(dense_spline_m(plan)[:, :2], axis=0), axis=1).sum()
    assert abs(geodesic.sum() / planned - 1) < 0.005
