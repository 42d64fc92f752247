"""The one projection between local scenario coordinates and WGS84, shared by the MAVLink exporter,
the validator and the page (``POST /geodetic``).

Local axes: x east, y north, z up, in metres here (callers scale scenario units);
``origin = (lat, lon, alt)`` is the geodetic position of local (0, 0) and ``alt`` the height above
mean sea level of local z = 0.

The projection (:class:`GeoFrame`) is pyproj's azimuthal equidistant (``+proj=aeqd``, WGS84)
centred on the scenario's centre C and shifted so that local (0, 0) is the origin exactly.  C is
the point whose geodesic to the origin leaves C in the direction of local (0, 0) as seen from the
centre of the bounds, and is as long as that local vector: so both anchor points hold exactly.
The local axes point true east and north at C; elsewhere they turn by the meridians'
convergence (about 5 degrees at the paper scenario's corners at latitude 47, so at the origin
there local +y is 5 degrees off true north).

Why azimuthal equidistant and not Transverse Mercator: its scale is exact along every line
through the centre and too large across them by about (rho / R)^2 / 6 at distance rho, while a
Transverse Mercator on the centre's meridian is too large by (x / R)^2 / 2 at x east of it.  Over
the paper scenario (1000 x 600 km) the worst scale error of a 1 km leg against ``pyproj.Geod``
is 0.13 % for this projection and 0.31 % for a Transverse Mercator, at latitudes 0, 47 and 65
alike (``python benchmarks/export_frame.py``).  Longitudes come back wrapped into [-180, 180);
the projection itself is continuous across the date line.  A scenario that would come within
:data:`POLE_MARGIN_M` of a pole is refused: headings and longitudes degenerate there and
JSBSim's frame with them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pyproj
from uavplan.planner.errors import UserError

WGS84 = pyproj.Geod(ellps="WGS84")
POLE_MARGIN_M = 100_000.0
CENTRE_ITERATIONS = 50
LOCATION_SCALING_FACTOR = 0.011131884502145034  # ArduPilot: metres per 1e-7 degree
PX4_EARTH_RADIUS_M = 6_371_000.0
HOMING_MAX_STEPS = 100_000
ORIGIN_FORMAT = "LAT,LON,ALT (degrees, degrees, metres above MSL; south and west negative)"


@dataclass(frozen=True)
class Origin:
    lat: float
    lon: float
    alt: float = 0.0

    def __post_init__(self):
        for name, value, limit in (("latitude", self.lat, 90.0), ("longitude", self.lon, 180.0)):
            if not math.isfinite(value) or abs(value) > limit:
                raise UserError(f"origin: {name} {value} is outside ±{limit:g}")
        if abs(self.lat) > 89.0:
            raise UserError(
                f"origin: latitude {self.lat} is too close to a pole for this projection"
            )
        if not math.isfinite(self.alt) or abs(self.alt) > 20000:
            raise UserError(f"origin: altitude {self.alt} m is not a plausible height above MSL")

    @classmethod
    def parse(cls, text: str) -> Origin:
        """``"LAT,LON,ALT"``; all three are required, so that no height is assumed silently."""
        try:
            parts = [float(p) for p in str(text).split(",")]
        except ValueError:
            raise UserError(f"origin: expected {ORIGIN_FORMAT}, got {text!r}") from None
        if len(parts) != 3:
            raise UserError(f"origin: expected {ORIGIN_FORMAT}, got {text!r}")
        return cls(*parts)


DEFAULT_ORIGIN = Origin(47.0, 8.0, 0.0)


class GeoFrame:
    """Local metres <-> WGS84 about ``origin``, with the projection centred at local
    ``centre_m`` (the scenario's centre; see the module docstring)."""

    def __init__(self, origin: Origin, centre_m: tuple[float, float] = (0.0, 0.0)):
        self.origin = origin
        self.centre_m = (float(centre_m[0]), float(centre_m[1]))
        lat_c, lon_c = _centre(origin, *self.centre_m)
        self.centre_geodetic = (float(lat_c), float(lon_c))
        self._proj = _aeqd(lat_c, lon_c)
        e0, n0 = self._proj.transform(origin.lon, origin.lat)
        self._offset = (float(e0), float(n0))

    @classmethod
    def for_bounds(cls, origin: Origin, x_m: tuple[float, float], y_m: tuple[float, float]):
        """The frame for a scenario whose bounds span ``x_m`` by ``y_m`` local metres; refuses
        bounds that reach within :data:`POLE_MARGIN_M` of a pole."""
        frame = cls(origin, ((x_m[0] + x_m[1]) / 2, (y_m[0] + y_m[1]) / 2))
        frame._refuse_pole(x_m, y_m)
        return frame

    @classmethod
    def for_scenario(cls, origin: Origin, scenario) -> GeoFrame:
        """The frame of a :class:`planner.scenario.Scenario` placed at ``origin``."""
        mpu = scenario.metres_per_unit
        b = scenario.bounds
        return _scenario_frame(origin, tuple(b.x), tuple(b.y), mpu)

    def _refuse_pole(self, x_m, y_m) -> None:
        for pole_lat, name in ((90.0, "north"), (-90.0, "south")):
            px, py = self.to_local(pole_lat, self.centre_geodetic[1])
            dx = max(x_m[0] - px, 0.0, px - x_m[1])
            dy = max(y_m[0] - py, 0.0, py - y_m[1])
            gap = math.hypot(dx, dy)
            if gap < POLE_MARGIN_M:
                raise UserError(
                    f"origin: about ({self.origin.lat:g}, {self.origin.lon:g}) the scenario's "
                    f"bounds come within {gap / 1000:.0f} km of the {name} pole (the least "
                    f"allowed is {POLE_MARGIN_M / 1000:.0f} km); choose an origin further from it"
                )

    def to_geodetic(self, x_m, y_m):
        """Local metres east/north to (lat_deg, lon_deg); arrays broadcast, lon in [-180, 180)."""
        x, y = np.broadcast_arrays(np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float))
        e, n = x + self._offset[0], y + self._offset[1]
        lon, lat = self._proj.transform(e, n, direction="INVERSE")
        lon = (np.asarray(lon) + 180.0) % 360.0 - 180.0
        return _like(lat), _like(lon)

    def to_local(self, lat_deg, lon_deg):
        """Inverse of :meth:`to_geodetic`: (x_m east, y_m north)."""
        lat, lon = np.broadcast_arrays(np.asarray(lat_deg, float), np.asarray(lon_deg, float))
        e, n = self._proj.transform(lon, lat)
        x = np.asarray(e) - self._offset[0]
        y = np.asarray(n) - self._offset[1]
        return _like(x), _like(y)

    def local_per_metre(self, lat_deg: float, lon_deg: float) -> np.ndarray:
        """The 2x2 Jacobian d(x, y) / d(east, north) at a point: local metres per metre travelled
        east (first column) and north (second column).  By a 1 m central difference on the
        ellipsoid's radii of curvature there."""
        m, n = _radii(lat_deg)
        dlat = math.degrees(0.5 / m)
        dlon = math.degrees(0.5 / (n * math.cos(math.radians(lat_deg))))
        lats = np.array([lat_deg, lat_deg, lat_deg - dlat, lat_deg + dlat])
        lons = np.array([lon_deg - dlon, lon_deg + dlon, lon_deg, lon_deg])
        x, y = self.to_local(lats, lons)
        return np.array([[x[1] - x[0], x[3] - x[2]], [y[1] - y[0], y[3] - y[2]]])

    def true_heading(self, lat_deg: float, lon_deg: float, local_heading: float) -> float:
        """A local heading (rad from +y towards +x) as a true heading (rad, [0, 2 pi))."""
        local = [math.sin(local_heading), math.cos(local_heading)]
        d = np.linalg.solve(self.local_per_metre(lat_deg, lon_deg), local)
        return math.atan2(d[0], d[1]) % (2 * math.pi)


def as_frame(where: Origin | GeoFrame) -> GeoFrame:
    """A :class:`GeoFrame` as given, or the frame centred at an :class:`Origin` (for places
    that have no scenario bounds, such as the aircraft probe)."""
    return where if isinstance(where, GeoFrame) else _origin_frame(where)


def local_to_geodetic(x_m, y_m, where: Origin | GeoFrame):
    """Local metres east/north to (lat_deg, lon_deg) in ``where``'s frame; arrays broadcast."""
    return as_frame(where).to_geodetic(x_m, y_m)


def geodetic_to_local(lat_deg, lon_deg, where: Origin | GeoFrame):
    """Inverse of :func:`local_to_geodetic`: (x_m east, y_m north)."""
    return as_frame(where).to_local(lat_deg, lon_deg)


def autopilot_leg(frame: GeoFrame, a_deg, b_deg, t) -> tuple[np.ndarray, np.ndarray]:
    """Local (x, y) at the fractions ``t`` of the line an autopilot flies from waypoint ``a_deg``
    to ``b_deg`` ((lat, lon) each): ArduPlane's L1 guidance tracks the line from the previous
    waypoint that is straight in its flat-earth north/east offsets from it
    (``Location::get_distance_NE``: latitude difference, and longitude difference times the
    cosine of the two points' mean latitude).  So the point at fraction ``t`` has the latitude
    ``lat_a + t dlat``, and its longitude offset times ``cos((lat_a + lat) / 2)`` is ``t`` times
    the waypoint's.  On a leg running east or west this is a rhumb line, which bows away from the
    projection's straight line by about ``L^2 tan(lat) / (8 R)``: 204 m on a 98.6 km leg at 47
    degrees, 37.6 km on an 809 km one at 70."""
    t = np.asarray(t, dtype=float)
    lat_a, lon_a = (float(v) for v in a_deg)
    lat_b, lon_b = (float(v) for v in b_deg)
    dlon = (lon_b - lon_a + 180.0) % 360.0 - 180.0
    lat = lat_a + t * (lat_b - lat_a)
    scale = math.cos(math.radians((lat_a + lat_b) / 2)) / np.cos(np.radians((lat_a + lat) / 2))
    return frame.to_local(lat, lon_a + t * dlon * scale)


def ardupilot_distance_m(a_deg, lat_deg, lon_deg) -> np.ndarray:
    """Metres from ``a_deg`` to (lat, lon) as ArduPilot measures them (``Location::get_distance``:
    latitude difference, and longitude difference times the cosine of the two points' mean
    latitude, on its sphere of ``LOCATION_SCALING_FACTOR``).  Its fence checks an exclusion
    circle this way, from the vehicle to the circle's centre (``AC_PolyFence_loader::breached``)."""
    lat0, lon0 = (float(v) for v in a_deg)
    lat, lon = np.asarray(lat_deg, dtype=float), np.asarray(lon_deg, dtype=float)
    dlon = ((lon - lon0 + 180.0) % 360.0 - 180.0) * np.cos(np.radians((lat + lat0) / 2))
    return np.hypot(lat - lat0, dlon) * 1e7 * LOCATION_SCALING_FACTOR


def ardupilot_homing(a_deg, b_deg, step_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(lat, lon) every ``step_m`` of the way a vehicle under ArduPilot flies from ``a_deg`` to
    ``b_deg`` when it homes with no cross-track (its RTL: ``do_RTL`` sets the previous waypoint
    to the vehicle, so it steers for the bearing to home from wherever it is): each step on the
    ellipsoid along the flat-earth bearing to ``b_deg`` from the point reached
    (``Location::get_bearing_to``: the latitude difference against the longitude difference
    times the cosine of the mean latitude); the last point is ``b_deg``.  On a long return this
    is neither the geodesic nor the line straight in north/east offsets from the start (by an
    outside audit's integration, up to 878 m off that line on a 697 km return)."""
    lat, lon = (float(v) for v in a_deg)
    lat_b, lon_b = (float(v) for v in b_deg)
    lats, lons = [lat], [lon]
    for _ in range(HOMING_MAX_STEPS):
        dlon = (lon_b - lon + 180.0) % 360.0 - 180.0
        north = lat_b - lat
        east = dlon * math.cos(math.radians((lat + lat_b) / 2))
        if math.hypot(north, east) * 1e7 * LOCATION_SCALING_FACTOR <= step_m:
            break
        lon, lat, _ = WGS84.fwd(lon, lat, math.degrees(math.atan2(east, north)), step_m)
        lats.append(lat)
        lons.append(lon)
    lats.append(lat_b)
    lons.append(lon_b)
    return np.array(lats), np.array(lons)


def haversine_m(a_deg, lat_deg, lon_deg) -> np.ndarray:
    """Great-circle metres from ``a_deg`` on PX4's sphere (``CONSTANTS_RADIUS_OF_EARTH``)."""
    lat1, lon1 = (math.radians(float(v)) for v in a_deg)
    lat2, lon2 = np.radians(lat_deg), np.radians(lon_deg)
    h = (
        np.sin((lat2 - lat1) / 2) ** 2
        + math.cos(lat1) * np.cos(lat2) * np.sin((lon2 - lon1) / 2) ** 2
    )
    return 2 * PX4_EARTH_RADIUS_M * np.arcsin(np.sqrt(np.minimum(h, 1.0)))


def _centre(origin: Origin, cx: float, cy: float) -> tuple[float, float]:
    """The point C from which the geodesic to ``origin`` leaves at the local azimuth of
    (-cx, -cy) and runs hypot(cx, cy): so that the azimuthal equidistant about C puts the origin
    at exactly (-cx, -cy), C at (cx, cy) once shifted.  Found by shooting from the origin."""
    dist = math.hypot(cx, cy)
    if dist == 0.0:
        return origin.lat, origin.lon
    want = math.degrees(math.atan2(-cx, -cy))  # azimuth at C towards the origin
    az = math.degrees(math.atan2(cx, cy))
    for _ in range(CENTRE_ITERATIONS):
        lon_c, lat_c, back = WGS84.fwd(origin.lon, origin.lat, az, dist)
        miss = (want - back + 180.0) % 360.0 - 180.0
        az += miss
        if abs(miss) < 1e-10:
            break
    return lat_c, lon_c


@lru_cache(maxsize=64)
def _aeqd(lat: float, lon: float) -> pyproj.Transformer:
    crs = pyproj.CRS.from_proj4(f"+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +ellps=WGS84 +units=m")
    return pyproj.Transformer.from_crs(crs.geodetic_crs, crs, always_xy=True)


@lru_cache(maxsize=64)
def _origin_frame(origin: Origin) -> GeoFrame:
    return GeoFrame(origin)


@lru_cache(maxsize=64)
def _scenario_frame(origin: Origin, x: tuple, y: tuple, mpu: float) -> GeoFrame:
    return GeoFrame.for_bounds(origin, (x[0] * mpu, x[1] * mpu), (y[0] * mpu, y[1] * mpu))


def _radii(lat_deg: float) -> tuple[float, float]:
    """(meridional M, prime-vertical N) radii of curvature of WGS84 in metres."""
    a, f = WGS84.a, WGS84.f
    e2 = f * (2 - f)
    w = math.sqrt(1.0 - e2 * math.sin(math.radians(lat_deg)) ** 2)
    return a * (1 - e2) / w**3, a / w


def _like(values):
    """Scalars back as floats, arrays as arrays."""
    values = np.asarray(values, dtype=float)
    return float(values) if values.ndim == 0 else values
