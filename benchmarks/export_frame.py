"""The exported shipped plan read back as a vehicle reads it, at origins of latitude -33.9, 0, 65.

Prints, per origin: home's distance from the ground under the start (height), the takeoff's
height against the start's, the largest difference between a waypoint's height above MSL (home
replaced by the ground arming point) and the plan's, and the largest leg-length error against
pyproj.Geod; then the worst scale error of the projection over the paper scenario's bounds,
against a Transverse Mercator on the centre's meridian for comparison.

    python benchmarks/export_frame.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pyproj
from uavplan.mission.geo import GeoFrame, Origin
from uavplan.mission.mavlink import export_with_mission, mavwp
from uavplan.mission.waypoints import spline_points_m
from uavplan.planner.plandoc import parse_plan
from uavplan.planner.planning import make_plan
from uavplan.planner.scenario import load_scenario

GEOD = pyproj.Geod(ellps="WGS84")
ORIGINS = [Origin(-33.9, 151.2, 10.0), Origin(0.0, 30.0, 1200.0), Origin(65.0, -18.0, 50.0)]


def read_back(content: str):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "m.waypoints"
        path.write_text(content)
        loader = mavwp.MAVWPLoader()
        loader.load(str(path))
        return loader.wpoints


def figures(plan, origin: Origin) -> str:
    content, _, _, mission = export_with_mission(plan, origin, "wpl")
    items = read_back(content)
    sc = plan.scenario
    frame = GeoFrame.for_scenario(origin, sc)
    arming = origin.alt + float(sc.terrain_map.height(sc.start.x, sc.start.y)) * 1000.0
    start_amsl = origin.alt + plan.path[0][2] * 1000.0
    home, takeoff, waypoints = items[0], items[1], items[2:-1]
    dense = spline_points_m(plan, 5.0)
    errors = []
    for w in waypoints:
        x, y = frame.to_local(w.x, w.y)
        k = int(np.argmin(np.hypot(dense[:, 0] - x, dense[:, 1] - y)))
        errors.append(abs(arming + w.z - (origin.alt + dense[k, 2])))
    route = [takeoff, *waypoints]
    lat = np.array([w.x for w in route])
    lon = np.array([w.y for w in route])
    x, y = frame.to_local(lat, lon)
    local = np.hypot(np.diff(x), np.diff(y))
    geodesic = GEOD.inv(lon[:-1], lat[:-1], lon[1:], lat[1:])[2]
    leg = np.abs(local / geodesic - 1).max() * 100
    return (
        f"lat {origin.lat:6.1f}: home - ground {home.z - arming:+.3f} m, "
        f"takeoff - start {arming + takeoff.z - start_amsl:+.3f} m, "
        f"waypoint AMSL error max {max(errors):.3f} m ({len(waypoints)} waypoints, "
        f"tolerance {mission.tolerance_m:g} m), leg error max {leg:.3f} %"
    )


def scale_errors(lat: float) -> tuple[float, float]:
    sc = load_scenario()
    frame = GeoFrame.for_scenario(Origin(lat, 8.0, 0.0), sc)
    rng = np.random.default_rng(1)
    a = np.column_stack([rng.uniform(0, 1e6, 4000), rng.uniform(0, 6e5, 4000)])
    ang = rng.uniform(0, 2 * np.pi, 4000)
    b = a + 1000.0 * np.column_stack([np.sin(ang), np.cos(ang)])
    lat_a, lon_a = frame.to_geodetic(*a.T)
    lat_b, lon_b = frame.to_geodetic(*b.T)
    ours = np.abs(1000.0 / GEOD.inv(lon_a, lat_a, lon_b, lat_b)[2] - 1).max()
    lat_c, lon_c = frame.centre_geodetic
    tm = pyproj.Proj(proj="tmerc", lat_0=lat_c, lon_0=lon_c, ellps="WGS84")
    centre = np.array([5e5, 3e5])
    lon_a, lat_a = tm(*(a - centre).T, inverse=True)
    lon_b, lat_b = tm(*(b - centre).T, inverse=True)
    theirs = np.abs(1000.0 / GEOD.inv(lon_a, lat_a, lon_b, lat_b)[2] - 1).max()
    return ours * 100, theirs * 100


def main() -> None:
    plan = parse_plan(make_plan(load_scenario(), seed=1))
    print(f"shipped plan: seed 1, cost {plan.cost:.1f}, feasible {plan.feasible}")
    for origin in ORIGINS:
        print(figures(plan, origin))
    for lat in (0.0, 47.0, 65.0):
        ours, tm = scale_errors(lat)
        print(
            f"scale error of 1 km legs over the paper bounds at lat {lat:g}: "
            f"azimuthal equidistant {ours:.3f} %, Transverse Mercator {tm:.3f} %"
        )


if __name__ == "__main__":
    main()
