"""One JSBSim aircraft, placed in the local frame of ``mission.geo`` and read back in it.

The frame is the plan's :class:`mission.geo.GeoFrame` (the exporter's), or the frame centred at an
:class:`mission.geo.Origin` where there is no scenario (the aircraft probe).

Local x east, y north, z up in metres; ``origin.alt`` is the height above MSL of z = 0.  The
aircraft is flown by its controls only (aileron, elevator, rudder, throttle): nothing here writes
JSBSim's state after the initial conditions.
"""

from __future__ import annotations

import ctypes
import math
import os
import sys
import threading
from contextlib import contextmanager
from dataclasses import dataclass

import jsbsim
import numpy as np
from uavplan.aircraft import model_folder
from uavplan.mission.geo import GeoFrame, Origin, as_frame

FT = 0.3048
GROUND_BELOW_M = 2000.0
G = 9.80665
EARTH_RADIUS_M = 6371008.8  # mean: the height correction of the scale is 1e-4 at 600 m

ANCHOR_M = 500.0  # see Sim._local
MAX_OUTPUTS = 16  # output directives a model may declare (c172x has three)

jsbsim.FGJSBBase().debug_lvl = 0  # no banner on stdout

_READ = (
    "position/lat-geod-deg",
    "position/long-gc-deg",
    "position/h-sl-ft",
    "velocities/v-north-fps",
    "velocities/v-east-fps",
    "velocities/v-down-fps",
    "velocities/vt-fps",
    "attitude/phi-rad",
    "attitude/theta-rad",
    "attitude/psi-rad",
    "aero/alpha-rad",
    "velocities/p-rad_sec",
    "velocities/q-rad_sec",
    "velocities/r-rad_sec",
)


@dataclass
class State:
    t: float
    x: float
    y: float
    z: float
    vx: float  # local-frame ground velocity, m/s
    vy: float
    vz: float
    airspeed: float  # true airspeed, m/s
    phi: float
    theta: float
    psi: float
    alpha: float
    p: float
    q: float
    r: float

    @property
    def ground_speed(self) -> float:
        return math.hypot(self.vx, self.vy)

    @property
    def gamma(self) -> float:
        return math.atan2(self.vz, self.ground_speed)


class Sim:
    """A loaded JSBSim model for one profile, with the origin of the local frame."""

    def __init__(self, profile: dict, origin: Origin | GeoFrame):
        self.profile = profile
        self.frame = as_frame(origin)
        self.origin = self.frame.origin
        folder = model_folder(profile)
        self.fdm = jsbsim.FGFDMExec(None)
        if folder is not None:
            self.fdm.set_aircraft_path(str(folder))
        if not self.fdm.load_model(profile["jsbsim_model"]):
            raise RuntimeError(f"JSBSim could not load {profile['jsbsim_model']!r}")
        _no_output_files(self.fdm)
        self.fdm.set_dt(profile["dt_s"])
        self.dt = self.fdm.get_delta_t()
        self._anchor = None

    # -- initial conditions ------------------------------------------------------------------
    def set_ic(self, x, y, z, heading_rad, gamma_rad, airspeed, alpha_deg=None):
        lat, lon = self.frame.to_geodetic(x, y)
        f = self.fdm
        f["ic/lat-geod-deg"] = float(lat)
        f["ic/long-gc-deg"] = float(lon)
        # JSBSim's own ground sits far below: crashes are judged against the scenario's terrain,
        # and a below-sea-level origin must not put the aircraft underground.
        f["ic/terrain-elevation-ft"] = (min(self.origin.alt, 0.0) - GROUND_BELOW_M) / FT
        f["ic/h-sl-ft"] = (self.origin.alt + z) / FT
        f["ic/vt-fps"] = airspeed / FT
        f["ic/psi-true-deg"] = math.degrees(self.frame.true_heading(lat, lon, heading_rad))
        f["ic/gamma-deg"] = math.degrees(gamma_rad)
        if alpha_deg is not None:
            f["ic/alpha-deg"] = alpha_deg
        for name in ("ic/phi-deg", "ic/beta-deg", "ic/p-rad_sec", "ic/q-rad_sec", "ic/r-rad_sec"):
            f[name] = 0.0

    # -- stepping and state ------------------------------------------------------------------
    def run(self, steps: int) -> bool:
        run = self.fdm.run
        for _ in range(steps):
            if not run():
                return False
        return True

    def _local(self, lat: float, lon: float, h_m: float):
        """(x, y) and the scale Jacobian at a position, by a linearisation about an anchor
        re-projected whenever the aircraft is ``ANCHOR_M`` from it: the projection itself costs
        two pyproj calls, ten times a second, a third of a long flight's time.  Over 500 m the
        linearisation is off by about d^2 tan(lat) / 2R: 0.07 m at worst at latitude 60."""
        a = self._anchor
        if a is not None:
            de = math.radians(lon - a[1]) * a[4]
            dn = math.radians(lat - a[0]) * a[3]
        if a is None or abs(de) > ANCHOR_M or abs(dn) > ANCHOR_M:
            x, y = self.frame.to_local(lat, lon)
            m, n = _radii(lat)
            jac = self.frame.local_per_metre(lat, lon)
            self._anchor = a = (
                lat,
                lon,
                (float(x), float(y)),
                m,
                n * math.cos(math.radians(lat)),
                jac,
            )
            de = dn = 0.0
        jac = a[5] * (EARTH_RADIUS_M / (EARTH_RADIUS_M + h_m))
        (exx, exy), (eyx, eyy) = a[5]
        return a[2][0] + exx * de + exy * dn, a[2][1] + eyx * de + eyy * dn, jac

    def state(self) -> State:
        f = self.fdm
        lat, lon, h, vn, ve, vd, vt, phi, theta, psi, alpha, p, q, r = (f[k] for k in _READ)
        h_m = h * FT
        x, y, jac = self._local(lat, lon, h_m)
        (exx, exy), (eyx, eyy) = jac
        ve, vn = ve * FT, vn * FT
        return State(
            f["simulation/sim-time-sec"],
            float(x),
            float(y),
            h_m - self.origin.alt,
            exx * ve + exy * vn,
            eyx * ve + eyy * vn,
            -vd * FT,
            vt * FT,
            phi,
            theta,
            psi,
            alpha,
            p,
            q,
            r,
        )

    def attitude(self) -> tuple[float, ...]:
        """What the inner loops need, cheaply: phi, theta, alpha, beta, p, q, r (rad, rad/s) and
        true airspeed (m/s)."""
        f = self.fdm
        return (
            f["attitude/phi-rad"],
            f["attitude/theta-rad"],
            f["aero/alpha-rad"],
            f["aero/beta-rad"],
            f["velocities/p-rad_sec"],
            f["velocities/q-rad_sec"],
            f["velocities/r-rad_sec"],
            f["velocities/vt-fps"] * FT,
        )

    def controls(self, aileron: float, elevator: float, rudder: float, throttle: float) -> None:
        f = self.fdm
        f["fcs/aileron-cmd-norm"] = aileron
        f["fcs/elevator-cmd-norm"] = elevator
        f["fcs/rudder-cmd-norm"] = rudder
        f["fcs/throttle-cmd-norm"] = throttle

    def read(self, name: str) -> float:
        return self.fdm[name]


def _radii(lat_deg: float) -> tuple[float, float]:
    """(meridional M, prime-vertical N) radii of curvature of WGS84, metres."""
    a, e2 = 6378137.0, 6.69437999014e-3
    w = math.sqrt(1.0 - e2 * math.sin(math.radians(lat_deg)) ** 2)
    return a * (1 - e2) / w**3, a / w


def _no_output_files(fdm) -> None:
    """Turn the model's output directives off before ``run_ic`` opens them: c172x would write a
    194 MiB ``JSBout172B.csv`` into the working folder on every flight.  Disabling alone does not
    stop the file from being created, so file outputs are pointed at the null device as well."""
    for k in range(MAX_OUTPUTS):
        if fdm.get_output_filename(k):
            fdm.set_output_filename(k, os.devnull)
    fdm.disable_output()


_QUIET = {"depth": 0, "active": False, "saved": None, "python": None}
_QUIET_LOCK = threading.Lock()


@contextmanager
def quiet_stdout():
    """JSBSim prints some messages (a failed trim, an engine that will not start) with C++'s
    ``std::cout``, whatever its debug level: stdout is for the report alone, so file descriptor 1
    points at the null device meanwhile.  Nested and concurrent uses (flights in threads of one
    process, as a Dask worker runs them) share one redirection: the last to leave restores."""
    with _QUIET_LOCK:
        if _QUIET["depth"] == 0:
            _QUIET["active"] = _silence()
        _QUIET["depth"] += 1
    try:
        yield
    finally:
        with _QUIET_LOCK:
            _QUIET["depth"] -= 1
            if _QUIET["depth"] == 0 and _QUIET["active"]:
                _restore()


def _silence() -> bool:
    if sys.stdout is not None:
        sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no stdout at all: nothing to protect
        return False
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    os.close(null)
    _QUIET["saved"], _QUIET["python"] = saved, sys.stdout
    sys.stdout = open(os.devnull, "w")  # where the jsbsim module's own prints go
    return True


def _restore() -> None:
    sys.stdout.close()
    sys.stdout = _QUIET["python"]
    _flush_native_stdout()
    os.dup2(_QUIET["saved"], 1)
    os.close(_QUIET["saved"])


def _flush_native_stdout() -> None:
    """Flush C++'s ``std::cout`` (JSBSim writes some lines without ``std::endl``, and they would
    come out later, into the report) and C's stdio buffers."""
    try:
        lib = ctypes.CDLL("libstdc++.so.6")
        cout = ctypes.addressof(ctypes.c_char.in_dll(lib, "_ZSt4cout"))
        lib._ZNSo5flushEv(ctypes.c_void_p(cout))
    except (OSError, ValueError, AttributeError):  # another C++ runtime: stdio's flush must do
        pass
    ctypes.CDLL(None).fflush(None)


def finite_state(state: State) -> bool:
    return bool(np.isfinite([state.x, state.y, state.z, state.airspeed]).all())
