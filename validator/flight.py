"""Flying the reference path: guidance at ``guidance_every`` JSBSim steps, monitoring, the log.

Guidance (every guidance step, about 10 Hz):

- Lateral, L1 (Park, Deyst and How, 2004): the target is the point on the path ``L1`` ahead of
  the aircraft, ``L1 = damping * period * V / pi``; the lateral acceleration
  ``2 V^2 sin(eta) / L1`` becomes the bank command ``atan(a / g)``, clipped to the bank limit by
  the autopilot.  The unclipped command is logged: beyond the limit the bank is saturated.
- Vertical: the path's flight-path angle at the nearest point plus ``asin(k * dz / V)`` for the
  altitude error dz, within ``gamma_max_deg``.  Underspeed and overspeed protection
  (:class:`EnvelopeGuard`) trade the path for airspeed, as a TECS would: below ``protect_low``
  the climb command is cut back, above ``protect_high`` the dive command is flattened, so a
  climb the aircraft cannot sustain shows as
  a saturated throttle and a growing altitude error rather than a stall.
- Airspeed: the cruise speed, on the throttle.

Monitoring stops the flight at the goal (along-track position reaches the end of the path; the
report then judges the miss in 3D), on a crash (height above the scenario's terrain < 0), a
stall (airspeed below ``airspeed_min_mps``, or angle of attack beyond the profile's
``stall_alpha_deg``, for ``STALL_S``), empty tanks (or a flat battery), a timeout
(``TIMEOUT_FACTOR`` times the cruise time plus ``TIMEOUT_EXTRA_S``) or a diverged simulation.
``FlightLog.reason`` says in words why a flight ended anywhere but at the goal.

Fuel is read from JSBSim's tanks (``propulsion/total-fuel-lbs``); an electric aircraft's energy
is the motor's shaft power (``propulsion/engine/power-hp``) over ``motor_efficiency`` (the
profile's ``energy``), integrated over each guidance step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from uavplan.validator.conditions import STILL_AIR
from uavplan.validator.reference import ReferencePath
from uavplan.validator.sim import FT, G, finite_state
from uavplan.validator.start import start_flight

STALL_S = 1.0
TIMEOUT_FACTOR = 2.0
TIMEOUT_EXTRA_S = 120.0
PROGRESS_EVERY_S = 60.0

LOG_COLUMNS = (
    "t",
    "x",
    "y",
    "z",
    "airspeed",
    "bank_deg",
    "gamma_deg",
    "s",
    "cross_track",
    "alt_error",
    "bank_cmd_deg",
    "throttle",
    "gamma_ref_deg",
    "clearance",
    "course",  # direction of the ground velocity in the local frame, rad from +y towards +x
    "ground_speed",
    "ground_speed_true",  # JSBSim's own, in metres on the Earth: free of the projection's scale
    "alpha_deg",
    "used",  # fuel burnt (kg) or energy drawn (Wh) since the start
)
LB = 0.45359237
HP = 745.69987


@dataclass
class FlightLog:
    rows: list = field(default_factory=list)
    end: str = "running"
    reason: str = ""
    fuel_start_kg: float = 0.0

    def array(self) -> dict[str, np.ndarray]:
        data = np.array(self.rows, dtype=float).reshape(-1, len(LOG_COLUMNS))
        return {name: data[:, k] for k, name in enumerate(LOG_COLUMNS)}


def protection_speeds(profile: dict) -> tuple[float, float]:
    """Airspeeds where under- and overspeed protection begin: halfway from cruise to the band's
    ends."""
    v = profile["cruise_speed_mps"]
    return (v + profile["airspeed_min_mps"]) / 2, (v + profile["airspeed_max_mps"]) / 2


class EnvelopeGuard:
    """Under- and overspeed protection: a PI on how far the airspeed has left
    [protect_low, protect_high], as an offset to the flight-path-angle command (negative when
    slow).  Inside the band the integral relaxes with time constant ``RELAX_S``."""

    KP = 0.05  # rad per m/s
    KI = 0.015  # rad per (m/s * s)
    RELAX_S = 5.0

    def __init__(self, profile: dict, dt: float):
        self.v_low, self.v_high = protection_speeds(profile)
        self.dt = dt
        self.integral = 0.0

    def __call__(self, airspeed: float) -> float:
        if airspeed < self.v_low:
            error = airspeed - self.v_low
        elif airspeed > self.v_high:
            error = airspeed - self.v_high
        else:
            error = 0.0
            self.integral *= math.exp(-self.dt / self.RELAX_S)
        self.integral += error * self.dt
        return self.KP * error + self.KI * self.integral


def l1_distance(profile: dict, speed: float) -> float:
    g = profile["gains"]
    return g["l1_damping"] * g["l1_period_s"] * speed / math.pi


class SplineGuide:
    """Guidance along the plan's spline: the nearest point, searched forward from the last one,
    and the L1 target ``l1`` further along the curve."""

    def __init__(self, ref: ReferencePath, profile: dict, step_s: float):
        self.ref = ref
        self.length = ref.length
        self.start = (*ref.points[0], ref.heading[0], ref.gamma[0])
        cruise = profile["cruise_speed_mps"]
        self.ahead = 4 * cruise * step_s + 4 * l1_distance(profile, cruise)
        self.hint = 0

    def __call__(self, st, l1: float):
        """(s, cross-track + left, altitude wanted, path gamma, L1 target (x, y), at the goal)"""
        ref = self.ref
        self.hint, s, cross = ref.closest(st.x, st.y, self.hint, self.ahead)
        tx, ty, _ = ref.at(s + math.sqrt(max(l1 * l1 - cross * cross, 0.0)))
        done = s >= ref.length - 0.5
        return s, cross, ref.points[self.hint, 2], ref.gamma[self.hint], (tx, ty), done


def fly(
    profile: dict,
    guide,
    origin,
    clearance_at,
    progress=None,
    conditions=STILL_AIR,
) -> FlightLog:
    """Fly ``guide`` (a :class:`SplineGuide`, a :class:`validator.mission.MissionGuide`, or a
    :class:`ReferencePath` for the spline) from its start; ``clearance_at(x, y, z)`` gives the
    height above terrain (m)."""
    step_s = profile["dt_s"] * profile["guidance_every"]
    if isinstance(guide, ReferencePath):
        guide = SplineGuide(guide, profile, step_s)
    x0, y0, z0, track0, gamma0 = guide.start
    sim, ap = start_flight(profile, origin, x0, y0, z0, track0, gamma0, conditions, burn_fuel=True)
    meter = EnergyMeter(profile, sim)
    t0 = sim.read("simulation/sim-time-sec")
    gains = profile["gains"]
    cruise = profile["cruise_speed_mps"]
    step_s = sim.dt * profile["guidance_every"]
    guard = EnvelopeGuard(profile, step_s)
    gamma_max = math.radians(gains["gamma_max_deg"])
    expected = guide.length / cruise
    timeout = TIMEOUT_FACTOR * expected + TIMEOUT_EXTRA_S
    every, per = profile["control_every"], profile["guidance_every"] // profile["control_every"]
    log = FlightLog(fuel_start_kg=meter.fuel_start_kg)
    next_progress = PROGRESS_EVERY_S
    stall = StallWatch(profile)
    while True:
        st = sim.state()
        t = st.t - t0
        if not finite_state(st):
            log.end = "diverged"
            log.reason = f"the simulation diverged (a non-finite state) at t = {t:.1f} s"
            break
        v = max(st.ground_speed, 1.0)
        l1 = l1_distance(profile, v)
        s, cross, zr, gamma_ref, target, done = guide(st, l1)
        clearance = clearance_at(st.x, st.y, st.z)
        bank_raw = _l1_bank(st, target, v, l1)
        ap.bank_cmd = bank_raw
        climb = gamma_ref + math.asin(
            max(-1.0, min(1.0, gains["altitude_k"] * (zr - st.z) / cruise))
        )
        climb += guard(st.airspeed)
        ap.gamma_cmd = max(-gamma_max, min(gamma_max, climb))
        log.rows.append(
            (
                t,
                st.x,
                st.y,
                st.z,
                st.airspeed,
                math.degrees(st.phi),
                math.degrees(st.gamma),
                s,
                cross,
                zr - st.z,
                math.degrees(bank_raw),
                ap.throttle,
                math.degrees(gamma_ref),
                clearance,
                math.atan2(st.vx, st.vy),
                st.ground_speed,
                sim.read("velocities/vg-fps") * FT,
                math.degrees(st.alpha),
                meter.used,
            )
        )
        if done:
            log.end = "goal"
            break
        if clearance < 0:
            log.end = "terrain"
            log.reason = f"hit the terrain at t = {t:.1f} s"
            break
        if stall(t, st):
            log.end = "stall"
            log.reason = stall.reason
            break
        if meter.empty:
            log.end = meter.kind
            log.reason = f"{meter.what} ran out at t = {t:.1f} s"
            break
        if t > timeout:
            log.end = "timeout"
            log.reason = (
                f"timed out at t = {t:.0f} s ({TIMEOUT_FACTOR:g} x the {expected:.0f} s cruise "
                f"time + {TIMEOUT_EXTRA_S:g} s), {s:.0f} m of {guide.length:.0f} m along the path"
            )
            break
        if progress is not None and t >= next_progress:
            progress(t, expected)
            next_progress += PROGRESS_EVERY_S
        for _ in range(per):
            ap.step(sim)
            sim.run(every)
        meter.update(step_s)
    if progress is not None:
        progress(log.rows[-1][0], log.rows[-1][0])
    return log


class StallWatch:
    """A stall: airspeed below ``airspeed_min_mps``, or angle of attack beyond the profile's
    ``stall_alpha_deg``, held for ``STALL_S`` (a gust's spike is not a stall)."""

    def __init__(self, profile: dict):
        self.v_min = profile["airspeed_min_mps"]
        self.alpha_max = math.radians(profile.get("stall_alpha_deg", 90.0))
        self.since: float | None = None
        self.reason = ""

    def __call__(self, t: float, st) -> bool:
        if st.airspeed >= self.v_min and st.alpha <= self.alpha_max:
            self.since = None
            return False
        self.since = t if self.since is None else self.since
        if t - self.since < STALL_S:
            return False
        self.reason = (
            f"stalled at t = {t:.1f} s: airspeed {st.airspeed:.1f} m/s (minimum "
            f"{self.v_min:g}), angle of attack {math.degrees(st.alpha):.1f} deg (stall "
            f"{math.degrees(self.alpha_max):g})"
        )
        return True


class EnergyMeter:
    """Fuel burnt from JSBSim's tanks, or for an electric aircraft (profile ``energy``) the energy
    drawn from the battery: shaft power over the motor's efficiency, summed per guidance step."""

    def __init__(self, profile: dict, sim):
        self.sim = sim
        self.energy = profile.get("energy")
        self.kind = "energy" if self.energy else "fuel"
        self.what = "the battery" if self.energy else "the fuel"
        self.fuel_start_kg = 0.0 if self.energy else sim.read("propulsion/total-fuel-lbs") * LB
        self.used = 0.0

    def update(self, dt: float) -> None:
        if self.energy:
            power_w = max(self.sim.read("propulsion/engine/power-hp"), 0.0) * HP
            self.used += power_w / self.energy["motor_efficiency"] * dt / 3600.0
        else:
            self.used = self.fuel_start_kg - self.sim.read("propulsion/total-fuel-lbs") * LB

    @property
    def empty(self) -> bool:
        if self.energy:
            return self.used >= self.energy["battery_wh"]
        return self.used >= self.fuel_start_kg - 1e-6


def _l1_bank(st, target, v: float, l1: float) -> float:
    """Unclipped L1 bank command (rad, + right) towards ``target`` (x, y)."""
    dx, dy = target[0] - st.x, target[1] - st.y
    # eta: from the velocity to the line of sight, positive when the target is to the right
    eta = -math.atan2(st.vx * dy - st.vy * dx, st.vx * dx + st.vy * dy)
    eta = max(-math.pi / 2, min(math.pi / 2, eta))
    return math.atan(2 * v * v * math.sin(eta) / (l1 * G))
