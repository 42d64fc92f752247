"""The shared geodetic frame (mission.geo) against pyproj.Geod's geodesics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import Geod
from uavplan.mission.geo import (
    GeoFrame,
    Origin,
    as_frame,
    autopilot_leg,
    geodetic_to_local,
    local_to_geodetic,
)
from uavplan.planner.errors import UserError
from uavplan.planner.scenario import load_scenario

GEOD = Geod(ellps="WGS84")
PAPER = load_scenario()
PAPER_X = (PAPER.bounds.x[0] * 1000, PAPER.bounds.x[1] * 1000)
PAPER_Y = (PAPER.bounds.y[0] * 1000, PAPER.bounds.y[1] * 1000)


def geodesic_m(frame, a, b):
    lat, lon = frame.to_geodetic(np.array([a[0], b[0]]), np.array([a[1], b[1]]))
    return GEOD.inv(lon[0], lat[0], lon[1], lat[1])[2]


def random_legs(rng, n, length_m):
    """n legs of ``length_m`` in random directions, starting anywhere inside the paper bounds."""
    a = np.column_stack([rng.uniform(*PAPER_X, n), rng.uniform(*PAPER_Y, n)])
    ang = rng.uniform(0, 2 * np.pi, n)
    return a, a + length_m * np.column_stack([np.sin(ang), np.cos(ang)])


@pytest.mark.parametrize("lat", [0.0, 47.0, 65.0, -33.9])
@pytest.mark.parametrize("length_m", [1_000.0, 50_000.0])
def test_scale_error_over_the_paper_scenario_is_below_half_a_percent(lat, length_m):
    frame = GeoFrame.for_scenario(Origin(lat, 8.0, 0.0), PAPER)
    a, b = random_legs(np.random.default_rng(7), 400, length_m)
    lat_a, lon_a = frame.to_geodetic(a[:, 0], a[:, 1])
    lat_b, lon_b = frame.to_geodetic(b[:, 0], b[:, 1])
    geodesic = GEOD.inv(lon_a, lat_a, lon_b, lat_b)[2]
    error = np.abs(length_m / geodesic - 1)
    assert error.max() < 0.005
    assert error.max() > 1e-5  # a projection, not the geodesic itself: the test can see error


@pytest.mark.parametrize("lat", [0.0, 47.0, 65.0])
def test_corner_to_corner_matches_the_geodesic(lat):
    frame = GeoFrame.for_scenario(Origin(lat, 8.0, 0.0), PAPER)
    a, b = (PAPER_X[0], PAPER_Y[0]), (PAPER_X[1], PAPER_Y[1])
    local = math.dist(a, b)
    assert abs(local / geodesic_m(frame, a, b) - 1) < 0.005


def test_local_zero_is_the_origin_and_round_trips():
    origin = Origin(-33.9, 151.2, 10.0)
    frame = GeoFrame.for_scenario(origin, PAPER)
    assert frame.to_geodetic(0.0, 0.0) == pytest.approx((origin.lat, origin.lon), abs=1e-9)
    x = np.linspace(*PAPER_X, 7)
    y = np.linspace(*PAPER_Y, 7)
    back = frame.to_local(*frame.to_geodetic(x, y))
    assert np.allclose(back, (x, y), atol=1e-6)


def test_axes_are_true_east_and_north_at_the_projection_centre():
    frame = GeoFrame.for_scenario(Origin(47.0, 8.0, 0.0), PAPER)
    lat, lon = frame.centre_geodetic
    cx, cy = frame.to_local(lat, lon)
    assert (cx, cy) == pytest.approx(frame.centre_m, abs=1e-4)
    lat_n, lon_n = frame.to_geodetic(cx, cy + 1000.0)
    lat_e, lon_e = frame.to_geodetic(cx + 1000.0, cy)
    north_az = GEOD.inv(lon, lat, lon_n, lat_n)[0]
    east_az = GEOD.inv(lon, lat, lon_e, lat_e)[0]
    assert north_az == pytest.approx(0.0, abs=1e-3)
    assert east_az == pytest.approx(90.0, abs=1e-3)


@pytest.mark.parametrize("lat", [0.0, 47.0, 65.0, -33.9])
def test_the_geodesic_from_the_centre_reaches_the_origin_as_the_local_vector(lat):
    origin = Origin(lat, 8.0, 0.0)
    frame = GeoFrame.for_scenario(origin, PAPER)
    cx, cy = np.mean(PAPER_X), np.mean(PAPER_Y)
    lat_c, lon_c = frame.centre_geodetic
    az, _, dist = GEOD.inv(lon_c, lat_c, origin.lon, origin.lat)
    assert dist == pytest.approx(math.hypot(cx, cy), rel=1e-9)
    assert az == pytest.approx(math.degrees(math.atan2(-cx, -cy)), abs=1e-6)


def test_longitudes_wrap_at_the_date_line():
    frame = GeoFrame.for_scenario(Origin(10.0, 179.0, 0.0), PAPER)
    x = np.linspace(*PAPER_X, 101)
    lat, lon = frame.to_geodetic(x, np.zeros_like(x))
    assert (lon >= -180).all() and (lon < 180).all()
    assert lon[0] == pytest.approx(179.0) and lon[-1] < -170  # crossed eastwards
    steps = GEOD.inv(lon[:-1], lat[:-1], lon[1:], lat[1:])[2]
    assert np.allclose(steps, np.diff(x), rtol=0.005)  # no 27 000 km jump
    assert np.allclose(frame.to_local(lat, lon)[0], x, atol=1e-5)


@pytest.mark.parametrize("lat", [85.0, 86.0])
def test_an_origin_whose_scenario_reaches_the_north_pole_is_refused(lat):
    with pytest.raises(UserError, match="origin: .*north pole") as err:
        GeoFrame.for_scenario(Origin(lat, 8.0, 0.0), PAPER)
    assert "\n" not in str(err.value)


def test_bounds_reaching_the_south_pole_are_refused():
    with pytest.raises(UserError, match="origin: .*km of the south pole"):
        GeoFrame.for_bounds(Origin(-85.0, 8.0, 0.0), (0.0, 1e6), (-6e5, 0.0))


def test_an_origin_well_away_from_the_poles_is_accepted():
    for lat in (80.0, -84.0):  # the scenario spans 600 km north of the origin
        GeoFrame.for_scenario(Origin(lat, 8.0, 0.0), PAPER)


def test_jacobian_matches_steps_along_the_geodesic():
    frame = GeoFrame.for_scenario(Origin(65.0, 8.0, 0.0), PAPER)
    lat, lon = frame.to_geodetic(900e3, 550e3)
    jac = frame.local_per_metre(lat, lon)
    for az, col in ((90.0, 0), (0.0, 1)):
        lon2, lat2, _ = GEOD.fwd(lon, lat, az, 10.0)
        step = np.array(frame.to_local(lat2, lon2)) - frame.to_local(lat, lon)
        assert step / 10.0 == pytest.approx(jac[:, col], abs=1e-5)
    heading = frame.true_heading(lat, lon, math.atan2(*jac[:, 1]))  # along local "north" of true
    assert heading == pytest.approx(0.0, abs=1e-6) or heading == pytest.approx(2 * math.pi)


def test_module_functions_take_a_frame_or_an_origin():
    origin = Origin(47.0, 8.0, 0.0)
    frame = GeoFrame.for_scenario(origin, PAPER)
    assert local_to_geodetic(5e5, 3e5, frame) == frame.to_geodetic(5e5, 3e5)
    assert as_frame(origin).centre_geodetic == (47.0, 8.0)
    lat, lon = local_to_geodetic(1000.0, 2000.0, origin)
    assert geodetic_to_local(lat, lon, origin) == pytest.approx((1000.0, 2000.0), abs=1e-6)


@pytest.mark.parametrize("text", ["47,8", "91,8,0", "47,181,0", "nan,8,0", "47;8", "47", "a,b,c"])
def test_origin_text_needs_three_valid_numbers(text):
    with pytest.raises(UserError, match="origin"):
        Origin.parse(text)


def test_origin_text_takes_a_southern_western_origin():
    assert Origin.parse("-33.9,-151.2,-10") == Origin(-33.9, -151.2, -10.0)


def test_the_autopilot_leg_east_west_bows_equatorward_as_a_rhumb_line():
    """ArduPlane's line between two waypoints on one latitude keeps that latitude (a rhumb line):
    at 47 degrees, on a 98.6 km leg, its middle lies about L^2 tan(lat) / (8 R) = 204 m
    equatorward of the projection's straight chord, which is close to the geodesic."""
    frame = GeoFrame.for_bounds(Origin(47.0, 8.0, 0.0), (0.0, 100_000.0), (-5_000.0, 5_000.0))
    lat, lon = frame.to_geodetic(np.array([0.0, 98_600.0]), np.array([0.0, 0.0]))
    a, b = (lat[0], lon[0]), (lat[1], lon[1])
    assert abs(lat[1] - lat[0]) < 1e-3  # the two ends are nearly on one parallel
    x, y = autopilot_leg(frame, a, b, np.linspace(0, 1, 11))
    assert np.allclose([x[0], y[0], x[-1], y[-1]], [0, 0, 98_600, 0], atol=1e-3)
    chord_y = np.interp(x[5], [x[0], x[-1]], [y[0], y[-1]])
    bow = chord_y - y[5]
    radius = 6_371_000.0
    assert bow == pytest.approx(98_600**2 * math.tan(math.radians(47)) / (8 * radius), rel=0.03)
    mid_lat, _ = frame.to_geodetic(x[5], y[5])
    assert mid_lat == pytest.approx((lat[0] + lat[1]) / 2, abs=1e-9)


def test_the_autopilot_leg_north_south_is_the_meridian():
    frame = GeoFrame.for_bounds(Origin(47.0, 8.0, 0.0), (-5_000.0, 5_000.0), (0.0, 100_000.0))
    x, y = autopilot_leg(frame, (47.0, 8.0), (47.9, 8.0), np.linspace(0, 1, 7))
    assert np.abs(x).max() < 1e-6
    assert np.all(np.diff(y) > 0)


def test_ardupilots_homing_ends_at_home_and_bends_off_the_fixed_line():
    """ArduPlane's RTL steers for the flat-earth bearing to home taken afresh at every step: on a
    700 km return from 66 N to 64 N every step heads that way (checked against the formula here)
    and the way leaves the line fixed in north/east offsets from its start by far more than a
    leg's tolerance."""
    from uavplan.mission.geo import ardupilot_homing

    a, b = (66.0, 20.0), (64.0, 5.0)
    lat, lon = ardupilot_homing(a, b, 200.0)
    assert (lat[-1], lon[-1]) == b
    azimuth, _, steps = GEOD.inv(lon[:-2], lat[:-2], lon[1:-1], lat[1:-1])
    assert np.allclose(steps, 200.0)
    mean = np.radians((lat[:-2] + b[0]) / 2)
    bearing = np.degrees(np.arctan2((b[1] - lon[:-2]) * np.cos(mean), b[0] - lat[:-2]))
    assert np.allclose(azimuth, bearing, atol=1e-6)
    frame = GeoFrame.for_bounds(Origin(65.0, 12.5, 0.0), (-400_000, 400_000), (-200_000, 200_000))
    x, y = frame.to_local(lat, lon)
    fx, fy = autopilot_leg(frame, a, b, np.linspace(0, 1, 4001))
    off = np.hypot(x[:, None] - fx[None], y[:, None] - fy[None]).min(axis=1)
    assert off.max() > 100.0
