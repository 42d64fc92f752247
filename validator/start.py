"""Putting an aircraft in the air at a point, on a heading, trimmed at its cruise airspeed.

Two ways to trim, chosen by the profile's ``trim``:

- ``"jsbsim"``: JSBSim's own full trim (``simulation/do_simple_trim = 1``) after ``run_ic()`` and
  starting the engine.  A climb the aircraft cannot sustain does not trim; then it is trimmed
  level at the start point and left to the autopilot.
- ``"settle"``: for models whose propulsion JSBSim's trim cannot handle (an electric motor's
  propeller starts at 0 rpm, where its torque is singular and the trim diverges).  The autopilot
  flies the aircraft for ``SETTLE_S`` simulated seconds from the profile's ``trim_guess`` until
  its integrators hold the trim elevator and throttle; then the initial conditions are set again
  at the start point with the settled angle of attack.  ``run_ic()`` resets the aircraft's state
  but keeps the controls and the spinning propeller, so the flight starts trimmed.
"""

from __future__ import annotations

import math

import jsbsim
from uavplan.planner.errors import UserError
from uavplan.validator.autopilot import Autopilot
from uavplan.validator.conditions import STILL_AIR
from uavplan.validator.sim import FT, Sim, quiet_stdout

LB = 0.45359237
SETTLE_S = 40.0
SPIN_UP_S = 4.0


def control_dt(sim: Sim) -> float:
    return sim.dt * sim.profile["control_every"]


def start_flight(
    profile: dict, origin, x, y, z, track, gamma=0.0, conditions=STILL_AIR, burn_fuel=False
) -> tuple[Sim, Autopilot]:
    """A trimmed aircraft at local (x, y, z) metres, its ground track along ``track`` (rad from
    +y towards +x: the heading is crabbed into the wind), climbing at ``gamma`` (rad) when it
    can; returns the sim and its autopilot holding the trim.  Fuel burns when ``burn_fuel``
    (the flights); the probes fly at a fixed weight."""
    speed = profile["cruise_speed_mps"]
    heading = crab_heading(track, speed, conditions.wind_vector_ms)
    with quiet_stdout():
        sim = Sim(profile, origin)
        sim.fdm["propulsion/fuel_freeze"] = 1
        if "fuel_kg" in profile:
            _fill_tanks(sim, profile["fuel_kg"])
        if profile.get("trim", "jsbsim") == "jsbsim":
            throttle, elevator = _jsbsim_trim(sim, x, y, z, heading, gamma, speed)
            ap = Autopilot(profile, control_dt(sim), throttle, elevator)
        else:
            ap = _settle(sim, x, y, z, heading, gamma, speed)
        if conditions != STILL_AIR:
            _into_the_wind(sim, conditions)
    sim.fdm["propulsion/fuel_freeze"] = 0 if burn_fuel else 1
    ap.gamma_cmd = gamma
    return sim, ap


def _fill_tanks(sim: Sim, fuel_kg: float) -> None:
    """Share ``fuel_kg`` (the profile's ``fuel_kg``, when the flight is not to start with the
    model's own load) among the model's tanks in proportion to what they hold."""
    nodes = sim.fdm.get_property_manager()
    tanks = []
    while nodes.hasNode(f"propulsion/tank[{len(tanks)}]/contents-lbs"):
        tanks.append(sim.read(f"propulsion/tank[{len(tanks)}]/contents-lbs"))
    total = sum(tanks) or 1.0
    for k, held in enumerate(tanks):
        sim.fdm[f"propulsion/tank[{k}]/contents-lbs"] = fuel_kg / LB * held / total


def _into_the_wind(sim: Sim, conditions) -> None:
    """JSBSim's trim fails in wind, and its initial conditions mix airspeed and wind
    unpredictably: so the aircraft is trimmed in still air (on the crabbed heading), then started
    again with the same attitude and a ground velocity of its air velocity plus the wind, and
    the air set moving (``run_ic`` keeps the controls and the spinning propeller)."""
    f = sim.fdm
    east, north = conditions.wind_vector_ms
    attitude = {k: f[f"attitude/{k}-deg"] for k in ("phi", "theta", "psi")}
    vn, ve, vd = (f[f"velocities/v-{k}-fps"] for k in ("north", "east", "down"))
    for k, v in attitude.items():
        f[f"ic/{k}-deg" if k != "psi" else "ic/psi-true-deg"] = v
    f["ic/vn-fps"], f["ic/ve-fps"], f["ic/vd-fps"] = vn + north / FT, ve + east / FT, vd
    for name in ("ic/p-rad_sec", "ic/q-rad_sec", "ic/r-rad_sec"):
        f[name] = 0.0
    f.run_ic()
    conditions.apply(f)


def crab_heading(track: float, airspeed: float, wind_en) -> float:
    """The heading whose air velocity plus the wind runs along ``track`` (both rad from +y
    towards +x); a crosswind beyond the airspeed leaves the heading on the track."""
    east, north = wind_en
    cross = east * math.cos(track) - north * math.sin(track)  # wind to the right of the track
    return track + math.asin(max(-1.0, min(1.0, -cross / airspeed)))


class CannotTrim(UserError):
    """No trim at the start: the aircraft cannot fly there (validate_plan reports it not
    flyable)."""


def _jsbsim_trim(sim, x, y, z, heading, gamma, speed) -> tuple[float, float]:
    for g in (gamma, 0.0):
        sim.set_ic(x, y, z, heading, g, speed)
        sim.fdm.run_ic()
        sim.fdm["propulsion/set-running"] = -1
        try:
            sim.fdm["simulation/do_simple_trim"] = 1
        except jsbsim.TrimFailureError:
            continue
        return sim.read("fcs/throttle-cmd-norm"), sim.read("fcs/elevator-cmd-norm")
    altitude = sim.origin.alt + z
    raise CannotTrim(
        f"JSBSim cannot trim {sim.profile['name']} at {speed} m/s at the start, "
        f"{altitude:.0f} m above MSL (origin altitude + start z)"
    )


def _settle(sim, x, y, z, heading, gamma, speed) -> Autopilot:
    guess = sim.profile["trim_guess"]
    sim.set_ic(x, y, z, heading, 0.0, speed, alpha_deg=guess["alpha_deg"])
    sim.fdm.run_ic()
    sim.fdm["propulsion/set-running"] = -1
    ap = Autopilot(sim.profile, control_dt(sim), guess["throttle"], guess["elevator"])
    ap.gamma_cmd = 0.0
    every = sim.profile["control_every"]
    dt = sim.dt * every
    for k in range(int(SETTLE_S / dt)):
        # Spin the propeller up gently: from rest its first step's torque is power / (1 rad/s),
        # whose reaction would roll the airframe over.
        ramp = k * dt / SPIN_UP_S
        ap.throttle_override = guess["throttle"] * ramp**2 if ramp < 1 else None
        ap.step(sim)
        sim.run(every)
    alpha = math.degrees(sim.read("aero/alpha-rad"))
    sim.set_ic(x, y, z, heading, gamma, speed, alpha_deg=alpha)
    sim.fdm.run_ic()
    return ap
