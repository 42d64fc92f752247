"""The takeoff before the plan's start (docs/design.md section 9): its pitch and its climb-out.

``NAV_TAKEOFF`` is written at the start, to the start's height above home.  ArduPlane climbs
from the ground straight ahead on its launch heading, holding at least param1's pitch, until it
reaches that height; then it takes the first waypoint from where it is, with no cross-track
(``verify_takeoff`` sets the previous waypoint to the vehicle's position, and ``set_next_WP``
flies the leg after it without cross-tracking): it turns at its bank limit and homes on the
waypoint.  Both fly ground the plan never looked at, from a direction the file cannot set (the
runway's, or the launcher's).

- :func:`takeoff_pitch`: param1, the pitch the aircraft holds at full throttle without losing
  speed.
- :func:`climb_out_notes`: the launch headings, true, whose straight climb-out, or whose turn
  from its end to the first waypoint (:func:`homing_tracks`, each aircraft's L1 turn, held at
  the start's height and ``uav.min_clearance`` as a leg is), would enter a no-fly zone, meet the
  terrain or leave the bounds, climbing at the aircraft's full-throttle climb angle at cruise
  speed at the ground's altitude (the envelope's ``max_climb_deg``; the least over the shipped
  profiles with no aircraft named; at the slower takeoff speed the climb is steeper, so the
  reach is the longer one), in ``HEADING_STEP_DEG`` steps.  A note names the blocked ones and
  the clear ones; a mission whose every heading is blocked says so.  On a scenario with a 400 m
  zone 800 m behind a start 150 m up (at 47,8,400 the c172x climbing at 5.7 degrees reaches that
  height 1.50 km out), the launch headings 255-285 degrees climb into the zone, and nothing said
  so.  The turn after the climb was missed at first (an outside audit read ``verify_takeoff``):
  on the generated ``metres-302`` at 0,30,1200 the note called headings 125-145 clear whose
  turn for the first waypoint crosses a zone; it now blocks 095-240 and 255-265 there.
"""

from __future__ import annotations

import math

import numpy as np
from uavplan.aircraft import load_profile, profile_names
from uavplan.aircraft.envelope import TAKEOFF_KEY, envelope_rows, limits_at
from uavplan.planner.errors import UserError

HEADING_STEP_DEG = 5.0
STEP_M = 12.5
SETTLED_RAD = (
    0.01  # a homing vehicle this close to its line of sight, banked this little, flies straight
)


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


def climb_out_notes(checker, pts, first, scenario, aircraft, frame, ground, origin_alt):
    """Notes of the launch headings whose climb-out from the start to its height above home
    (``pts[0]``, ``ground`` the terrain under it, local metres), or whose turn from there to the
    first waypoint ``first`` (local x, y, z), is blocked, and why."""
    from uavplan.mission.waypoints import turn_models

    height = float(pts[0, 2] - ground)
    gamma = math.radians(_climb_deg(aircraft, origin_alt + ground))
    if height <= 0 or gamma <= 0:
        return []
    reach = height / math.tan(gamma)
    local = np.radians(np.arange(0.0, 360.0, HEADING_STEP_DEG))
    ahead = np.column_stack([np.sin(local), np.cos(local)])
    s = np.linspace(0.0, reach, max(2, math.ceil(reach / STEP_M) + 1))
    climb = pts[0, :2] + s[None, :, None] * ahead[:, None]
    why = _blocked(checker, scenario, climb, ground + s * math.tan(gamma), 0.0)
    for model in turn_models(aircraft):
        turn = homing_tracks(climb[:, -1], ahead, np.asarray(first[:2], dtype=float), model)
        late = _blocked(checker, scenario, turn, min(pts[0, 2], first[2]), checker.h_min)
        why = np.where(why == "", late, why)
    if not (why != "").any():
        return []
    lat, lon = frame.to_geodetic(pts[0, 0], pts[0, 1])
    true = [math.degrees(frame.true_heading(lat, lon, h)) for h in local]
    said = "; ".join(f"towards {_arcs(why == w, true)} {w}" for w in dict.fromkeys(why[why != ""]))
    head = (
        f"takeoff: climbing at {math.degrees(gamma):.1f} degrees the vehicle reaches the start's "
        f"height {reach:.0f} m along its launch heading, then turns straight for the first "
        f"waypoint; launched {said}"
    )
    if not (why == "").any():
        return [head + "; no launch heading is clear"]
    return [head + f"; launch towards {_arcs(why == '', true)} (true)"]


def homing_tracks(p: np.ndarray, heading: np.ndarray, target: np.ndarray, model) -> np.ndarray:
    """(M, S, 2): vehicles at ``p`` (M, 2) flying along the unit ``heading`` (M, 2) that home on
    ``target`` as ArduPlane flies the leg after a takeoff: with no cross-track (the leg starts
    afresh from where the vehicle is at every step, ``auto_state.crosstrack`` false), the L1
    point ``L1`` along the line of sight, lateral acceleration ``2 V^2 sin(eta) / L1`` within the
    bank limit, the bank lagging as in :func:`mission.waypoints.turn_tracks`; every
    ``TURN_STEP_M`` until every vehicle flies straight at the target (then the straight line to
    it) or the way has run the straight distance plus a full circle at the bank limit."""
    from uavplan.mission.waypoints import TURN_STEP_M, G

    v, l1 = model.speed_mps, model.l1_m
    dt = TURN_STEP_M / v
    lag = 1.0 - math.exp(-dt / model.roll_lag_s) if model.roll_lag_s > 0 else 1.0
    a_max = G * math.tan(model.bank_limit_rad)
    p, h = p.astype(float).copy(), heading.astype(float).copy()
    bank = np.zeros(len(p))
    horizon = float(np.hypot(*(target - p).T).max()) + 2 * math.pi * v * v / a_max
    track = [p.copy()]
    for _ in range(int(math.ceil(horizon / TURN_STEP_M))):
        los = target - p
        eta = np.arctan2(h[:, 0] * los[:, 1] - h[:, 1] * los[:, 0], np.einsum("ij,ij->i", h, los))
        if ((np.abs(eta) < SETTLED_RAD) & (np.abs(bank) < SETTLED_RAD)).all():
            break  # every vehicle flies straight at the target: the rest is the line
        wanted = -2 * v * v * np.sin(np.clip(eta, -math.pi / 2, math.pi / 2)) / l1
        bank += lag * (np.arctan(np.clip(wanted, -a_max, a_max) / G) - bank)
        turn = -G * np.tan(bank) / v * dt
        cos, sin = np.cos(turn), np.sin(turn)
        h = np.column_stack([cos * h[:, 0] - sin * h[:, 1], sin * h[:, 0] + cos * h[:, 1]])
        near = np.hypot(*los.T) < TURN_STEP_M
        p = np.where(near[:, None], p, p + h * (v * dt))
        track.append(p.copy())
    rest = np.linspace(0.0, 1.0, int(math.ceil(np.hypot(*(target - p).T).max() / TURN_STEP_M)) + 2)
    straight = p[:, None] + rest[None, :, None] * (target - p)[:, None]
    return np.concatenate([np.stack(track, axis=1), straight], axis=1)


def _blocked(checker, scenario, xy: np.ndarray, height, clearance: float) -> np.ndarray:
    """Per track of ``xy`` (M, S, 2) at ``height`` (scalar or (S,)): why it is blocked, or ""."""
    m = len(xy)
    flat = xy.reshape(-1, 2)
    why = np.full(m, "", dtype=object)
    if len(checker.zone_radius):
        gap = np.hypot(*(flat[:, None] - checker.zone_centres[None]).transpose(2, 0, 1))
        hit = (gap < checker.zone_radius).any(axis=1).reshape(m, -1).any(axis=1)
        why[hit] = "into a no-fly zone"
    above = np.broadcast_to(np.asarray(height, dtype=float), xy.shape[:2])
    low = (checker._ground(flat).reshape(m, -1) + clearance > above + 1e-6).any(axis=1)
    why[low & (why == "")] = "into the terrain"
    b = scenario.bounds
    lo = np.array([b.x[0], b.y[0]]) * checker.mpu
    hi = np.array([b.x[1], b.y[1]]) * checker.mpu
    out = ((xy < lo - 1e-6) | (xy > hi + 1e-6)).any(axis=(1, 2))
    why[out & (why == "")] = "beyond the bounds"
    return why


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
