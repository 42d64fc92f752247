"""The takeoff before the plan's start (docs/design.md section 9): its pitch and its climb-out.

``NAV_TAKEOFF`` is written at the start, to the start's height above home.  ArduPlane climbs
from the ground straight ahead on its launch heading, holding at least param1's pitch, until it
reaches that height, and only then turns for the first waypoint: the climb-out flies ground the
plan never looked at, in a direction the file cannot set (the runway's, or the launcher's).

- :func:`takeoff_pitch`: param1, the pitch the aircraft holds at full throttle without losing
  speed.
- :func:`climb_out_notes`: the launch headings, true, whose straight climb-out would enter a
  no-fly zone, meet the terrain or leave the bounds, climbing at the aircraft's full-throttle
  climb angle at cruise speed at the ground's altitude (the envelope's ``max_climb_deg``; the
  least over the shipped profiles with no aircraft named; at the slower takeoff speed the climb
  is steeper, so the reach is the longer one), in ``HEADING_STEP_DEG`` steps.  A note names the
  blocked ones and the clear ones; a mission whose every heading is blocked says so.  On a
  scenario with a 400 m zone 800 m behind a start 150 m up (at 47,8,400 the c172x climbing at
  5.7 degrees reaches that height 1.50 km out), the launch headings 255-285 degrees climb into
  the zone, and nothing said so.
"""

from __future__ import annotations

import math

import numpy as np
from uavplan.aircraft import load_profile, profile_names
from uavplan.aircraft.envelope import TAKEOFF_KEY, envelope_rows, limits_at
from uavplan.planner.errors import UserError

HEADING_STEP_DEG = 5.0
STEP_M = 12.5


def takeoff_pitch(aircraft: str | None, ground_msl_m: float, top_msl_m: float) -> float:
    """``NAV_TAKEOFF``'s param1, the least pitch ArduPlane holds in the climb-out: the pitch at
    which the aircraft, at full throttle, holds its takeoff speed (``takeoff_pitch_deg`` in its
    profile's envelope, probed in JSBSim: ``validator.probe``), the least over the climb's
    altitudes and, with no aircraft named, over every shipped profile, in whole degrees (ArduPlane
    reads param1 as whole degrees, and takes 0 as 4).  A pitch held above it costs speed: at the
    15 degrees written for every aircraft before, the c172x at full throttle slowed to 25.4 m/s,
    under its 33 m/s stall limit; its probed pitch is 9.8 degrees at sea level, 8.3 at 3000 m."""
    least = math.inf
    for name in [aircraft] if aircraft else profile_names():
        profile = load_profile(name)
        inside = [r["altitude_m"] for r in envelope_rows(profile)]
        heights = [ground_msl_m, top_msl_m] + [h for h in inside if ground_msl_m < h < top_msl_m]
        at = limits_at(profile, np.array(heights, dtype=float))
        if TAKEOFF_KEY not in at:
            raise UserError(
                f"aircraft: {name!r} has no probed takeoff pitch; run "
                "python benchmarks/aircraft_probe.py --write"
            )
        least = min(least, float(np.min(at[TAKEOFF_KEY])))
    return float(max(1, math.floor(least)))


def climb_out_notes(checker, pts, scenario, aircraft, frame, ground: float, origin_alt: float):
    """Notes of the launch headings whose climb-out from the start to its height above home
    (``pts[0]``, ``ground`` the terrain under it, local metres) is blocked, and why."""
    height = float(pts[0, 2] - ground)
    gamma = math.radians(_climb_deg(aircraft, origin_alt + ground))
    if height <= 0 or gamma <= 0:
        return []
    reach = height / math.tan(gamma)
    local = np.radians(np.arange(0.0, 360.0, HEADING_STEP_DEG))
    s = np.linspace(0.0, reach, max(2, math.ceil(reach / STEP_M) + 1))
    xy = pts[0, :2] + s[None, :, None] * np.stack([np.sin(local), np.cos(local)], -1)[:, None]
    flat = xy.reshape(-1, 2)
    why = np.full(len(local), "", dtype=object)
    if len(checker.zone_radius):
        gap = np.hypot(*(flat[:, None] - checker.zone_centres[None]).transpose(2, 0, 1))
        hit = (gap < checker.zone_radius).any(axis=1).reshape(len(local), -1).any(axis=1)
        why[hit] = "into a no-fly zone"
    climb = ground + s * math.tan(gamma)
    low = (checker._ground(flat).reshape(len(local), -1) > climb[None] + 1e-6).any(axis=1)
    why[low & (why == "")] = "into the terrain"
    b = scenario.bounds
    lo = np.array([b.x[0], b.y[0]]) * checker.mpu
    hi = np.array([b.x[1], b.y[1]]) * checker.mpu
    out = ((xy < lo - 1e-6) | (xy > hi + 1e-6)).any(axis=(1, 2))
    why[out & (why == "")] = "beyond the bounds"
    if not (why != "").any():
        return []
    lat, lon = frame.to_geodetic(pts[0, 0], pts[0, 1])
    true = [math.degrees(frame.true_heading(lat, lon, h)) for h in local]
    said = "; ".join(f"towards {_arcs(why == w, true)} {w}" for w in dict.fromkeys(why[why != ""]))
    head = (
        f"takeoff: climbing at {math.degrees(gamma):.1f} degrees the vehicle reaches the start's "
        f"height {reach:.0f} m along its launch heading; launched {said}"
    )
    if not (why == "").any():
        return [head + "; no launch heading climbs out clear"]
    return [head + f"; launch towards {_arcs(why == '', true)} (true)"]


def _climb_deg(aircraft, altitude_msl: float) -> float:
    names = [aircraft] if aircraft else profile_names()
    return min(float(limits_at(load_profile(n), altitude_msl)["max_climb_deg"]) for n in names)


def _arcs(mask: np.ndarray, true: list[float]) -> str:
    """The runs of ``mask`` round the circle of headings, as true-heading arcs ("100-160, 350-010
    degrees")."""
    n = len(mask)
    if mask.all():
        return "every heading"
    first = int(np.flatnonzero(~mask)[0])
    order = [(first + 1 + j) % n for j in range(n)]
    runs, start = [], None
    for a, b in zip(order, order[1:] + order[:1], strict=True):
        if mask[a] and start is None:
            start = a
        if mask[a] and not mask[b]:
            runs.append(f"{true[start] % 360:03.0f}-{true[a] % 360:03.0f}")
            start = None
    return ", ".join(runs) + " degrees"
