"""The aircraft's real limits, measured by flight in JSBSim (``uavplan aircraft NAME``).

All three probes fly at ``PROBE_ALTITUDE_M`` above MSL (the climb and dive over a window centred
there), trimmed at cruise, under the validator's own autopilot:

- turn: bank held at the profile's bank limit, altitude and cruise airspeed held; the radius is
  a least-squares circle through one full turn, set against ``V^2 / (g tan(phi))`` for the mean
  airspeed and bank flown;
- climb: full throttle, the elevator holding cruise airspeed; the sustained climb angle is the
  mean flight-path angle once settled;
- dive: idle throttle, the elevator holding the overspeed-protection airspeed (where the
  validator's autopilot stops letting a dive build up speed, inside the airspeed band); the dive
  angle is the mean descent angle once settled;
- takeoff (in the envelope rows only): full throttle, the elevator holding the takeoff speed,
  ``TAKEOFF_SPEED_FACTOR`` times ``airspeed_min_mps``; the pitch attitude flown is the most a
  takeoff may hold at that altitude without losing speed (the exporter writes it, in whole
  degrees, as ``NAV_TAKEOFF``'s minimum pitch).  It used to be 15 degrees for every aircraft:
  held by the c172x at full throttle, its airspeed fell to 25.4 m/s, under its 33 m/s stall
  limit (``tests/validator/test_probe.py``).

These are the figures the profile stores under ``probed`` and :func:`validator.planning_limits`
plans with.
"""

from __future__ import annotations

import math

import jsbsim
import numpy as np
from uavplan.aircraft import load_profile
from uavplan.mission.geo import DEFAULT_ORIGIN
from uavplan.validator.flight import protection_speeds
from uavplan.validator.sim import G
from uavplan.validator.start import start_flight

PROBE_ALTITUDE_M = 300.0
ENVELOPE_ALTITUDES_M = (0.0, 1500.0, 3000.0)
FPM = 196.850394  # ft/min per m/s
SETTLE_S = 40.0
STEADY_S = 40.0
SPEED_TO_GAMMA = (0.02, 0.004)
# the takeoff climb's speed over the stall limit: 1.2 V_s, the usual least climb-out speed
TAKEOFF_SPEED_FACTOR = 1.2  # PI gains, rad per (m/s) and per (m/s * s)


def probe_aircraft(name: str, envelope: bool = False) -> dict:
    """The limits at ``PROBE_ALTITUDE_M``; with ``envelope``, also the table at
    ``ENVELOPE_ALTITUDES_M`` (``envelope``) and, where the profile names a book figure
    (``book_climb``), the full-throttle climb rate at the book's speed and altitude beside it."""
    from uavplan.validator.sim import quiet_stdout

    profile = load_profile(name)
    with quiet_stdout():
        found = _probe_at(profile, PROBE_ALTITUDE_M)
        if envelope:
            found["envelope"] = [envelope_row(profile, h) for h in ENVELOPE_ALTITUDES_M]
            if "book_climb" in profile:
                found["book_climb"] = book_climb(profile)
    return found


def envelope_row(profile: dict, altitude: float) -> dict:
    limits = _probe_at(profile, altitude)
    climb = limits["climb"]
    return {
        "takeoff_pitch_deg": probe_takeoff(profile, altitude)["pitch_deg"],
        "altitude_m": altitude,
        "min_turn_radius_m": limits["min_turn_radius_m"],
        "max_climb_deg": limits["max_climb_deg"],
        "max_dive_deg": limits["max_dive_deg"],
        "climb_rate_fpm": round(
            climb["airspeed_mps"] * math.sin(math.radians(climb["gamma_deg"])) * FPM
        ),
    }


def book_climb(profile: dict) -> dict:
    """Full throttle at the book's best-rate-of-climb airspeed and altitude, against the book."""
    book = profile["book_climb"]
    flown = probe_path_angle(profile, 1.0, book["airspeed_mps"], book["altitude_m"])
    rate = flown["airspeed_mps"] * math.sin(math.radians(flown["gamma_deg"])) * FPM
    return {
        "airspeed_mps": flown["airspeed_mps"],
        "altitude_m": book["altitude_m"],
        "rate_fpm": round(rate),
        "book_rate_fpm": book["rate_fpm"],
        "error_pct": round(100 * (rate - book["rate_fpm"]) / book["rate_fpm"], 1),
    }


def probe_takeoff(profile: dict, altitude: float) -> dict:
    """Full throttle at the takeoff speed: the pitch, climb angle and airspeed flown."""
    speed = TAKEOFF_SPEED_FACTOR * profile["airspeed_min_mps"]
    return probe_path_angle(profile, 1.0, speed, altitude)


def _probe_at(profile: dict, altitude: float) -> dict:
    turn = probe_turn(profile, altitude)
    climb = probe_path_angle(profile, 1.0, profile["cruise_speed_mps"], altitude)
    dive = probe_path_angle(profile, 0.0, protection_speeds(profile)[1], altitude)
    return {
        "min_turn_radius_m": turn["radius_m"],
        "turn": turn,
        "max_climb_deg": round(climb["gamma_deg"], 2),
        "climb": climb,
        "max_dive_deg": round(-dive["gamma_deg"], 2),
        "dive": dive,
        "altitude_m": altitude,
        "jsbsim_version": jsbsim.__version__,
    }


def _fly(sim, ap, seconds: float, each=None):
    every = sim.profile["control_every"]
    per = max(1, sim.profile["guidance_every"] // every)
    for _ in range(int(seconds / (sim.dt * every * per))):
        st = sim.state()
        if each is not None:
            each(st)
        for _ in range(per):
            ap.step(sim)
            sim.run(every)


def probe_turn(profile: dict, altitude: float = PROBE_ALTITUDE_M) -> dict:
    """Steady turn at the bank limit and cruise airspeed."""
    sim, ap = start_flight(profile, DEFAULT_ORIGIN, 0.0, 0.0, altitude, 0.0)
    k = profile["gains"]["altitude_k"]
    v = profile["cruise_speed_mps"]
    ap.bank_cmd = math.radians(profile["bank_limit_deg"])
    samples = []

    def hold_altitude(st):
        dz = altitude - st.z
        ap.gamma_cmd = math.asin(max(-0.5, min(0.5, k * dz / v)))
        samples.append((st.x, st.y, st.airspeed, st.phi, st.t, st.z))

    _fly(sim, ap, SETTLE_S, hold_altitude)
    samples.clear()
    period = 2 * math.pi * v / (G * math.tan(ap.bank_limit))
    _fly(sim, ap, max(period * 1.05, 10.0), hold_altitude)
    x, y, airspeed, phi, _, z = np.array(samples).T
    radius = _circle_radius(x, y)
    v_mean, phi_mean = float(airspeed.mean()), float(phi.mean())
    formula = v_mean**2 / (G * math.tan(phi_mean))
    return {
        "radius_m": round(radius, 1),
        "airspeed_mps": round(v_mean, 2),
        "bank_deg": round(math.degrees(phi_mean), 2),
        "formula_radius_m": round(formula, 1),
        "formula_error_pct": round(100 * (radius - formula) / formula, 2),
        "altitude_spread_m": round(float(z.max() - z.min()), 1),
    }


def probe_path_angle(
    profile: dict, throttle: float, speed: float, altitude: float = PROBE_ALTITUDE_M
) -> dict:
    """Steady flight-path angle at a pinned throttle with the elevator holding ``speed``, measured
    over a window centred on ``altitude``: a first flight finds how far the aircraft climbs or
    sinks before and into the window, the second starts offset by that much."""
    first = _steady_path_angle(profile, throttle, speed, altitude)
    offset = first["altitude_m"] - altitude
    return _steady_path_angle(profile, throttle, speed, altitude - offset)


def _steady_path_angle(profile: dict, throttle: float, speed: float, start_z: float) -> dict:
    sim, ap = start_flight(profile, DEFAULT_ORIGIN, 0.0, 0.0, start_z, 0.0)
    ap.throttle_override = throttle
    ap.bank_cmd = 0.0
    kp, ki = SPEED_TO_GAMMA
    dt = sim.dt * profile["guidance_every"]
    state = {"integral": 0.0}
    samples = []

    def hold_speed(st):
        err = st.airspeed - speed  # too fast: climb more
        state["integral"] += err * dt
        ap.gamma_cmd = max(-0.6, min(0.6, kp * err + ki * state["integral"]))
        samples.append((st.gamma, st.airspeed, st.z, st.theta))

    _fly(sim, ap, SETTLE_S, hold_speed)
    samples.clear()
    _fly(sim, ap, STEADY_S, hold_speed)
    gamma, airspeed, z, theta = np.array(samples).T
    return {
        "gamma_deg": round(math.degrees(float(gamma.mean())), 2),
        "pitch_deg": round(math.degrees(float(theta.mean())), 2),
        "airspeed_mps": round(float(airspeed.mean()), 2),
        "airspeed_spread_mps": round(float(airspeed.max() - airspeed.min()), 2),
        "throttle": throttle,
        "altitude_m": round(float(z.mean()), 1),
    }


def _circle_radius(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares (Kasa) circle through the points."""
    A = np.column_stack([x, y, np.ones_like(x)])
    b = x**2 + y**2
    (cx2, cy2, c), *_ = np.linalg.lstsq(A, b, rcond=None)
    cx, cy = cx2 / 2, cy2 / 2
    return float(math.sqrt(c + cx**2 + cy**2))
