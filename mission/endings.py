"""What a mission's end action flies beyond the plan, checked like the plan (docs/design.md
section 9).

The plan ends at the goal; ``rtl`` and ``land`` send the vehicle on, over ground the planner
never looked at.  An exported end action used to be written blind: ``land`` put
``NAV_LAND`` straight under the goal, 249 m below it on the valley plan, and ArduPlane, whose
glide slope runs from the previous waypoint to the landing point, reads a leg under 1 m as 1 m
long (``AP_Landing_Slope``) and flares at once; ``rtl`` flew straight home from the goal,
through a no-fly zone and, at an RTL altitude of 100 m, into the ridge the plan went round.

- ``land``: a straight-in approach.  The vehicle goes on from the goal along the path's last
  heading, descending at ``LAND_GLIDE_DEG``, and touches down where that glide line meets the
  terrain; ``NAV_LAND`` is written there, and ArduPlane flies the slope from the goal to it.  The
  approach must stay in the scenario's bounds (there is no terrain known beyond them), out of
  every no-fly zone, and above the terrain by ``uav.min_clearance`` or by half its height above
  the touchdown point, whichever is less (so a glide over level ground passes, and one that
  skims a ridge short of the touchdown does not); and the ground must be level to within
  ``LAND_MAX_SLOPE_DEG`` over ``LAND_ROLLOUT_M`` past the touchdown (a glide that meets a
  hillside is not a landing).  Radar and artillery circles it crosses are
  noted.  6 degrees is a choice: ArduPlane's AutoLand puts its final approach point 55 m high
  and 400 m out (7.8 degrees) for a glide from 55 m; from a goal a few hundred metres up a
  shallower glide keeps the airspeed in hand, and 6 degrees keeps the approach within 2.4 km
  for a goal 250 m above the ground.  A curved approach (a loiter down to a low altitude, as
  QGroundControl's landing pattern has) is not built.
- ``rtl``: ``NAV_RETURN_TO_LAUNCH`` is the vehicle's own return, home at its RTL altitude,
  which the file cannot set, along the way ArduPlane flies home from the goal (it homes on the
  bearing to home, :func:`return_line`; it bends off the local chord on a long return).
  That line is checked: if it crosses a no-fly zone the return is refused; otherwise a note
  gives the least RTL altitude above home that keeps ``uav.min_clearance`` over the terrain on
  that line (ArduPlane ``RTL_ALTITUDE``, PX4 ``RTL_RETURN_ALT``), and the radar and artillery
  it flies through.

- ``loiter`` (the default): ``NAV_LOITER_UNLIM`` at the goal with its radius written
  (:func:`mission.waypoints.loiter_radius`, the aircraft's turn at its bank limit plus 10 %).
  The circle is refused if it enters a no-fly zone or passes lower than ``uav.min_clearance``
  above the terrain; leaving the bounds and crossing threat circles are noted.

A refused end action stops the export unless it is forced, as a refused plan does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from uavplan.mission.geo import ardupilot_homing
from uavplan.planner.problem import inside_length

LAND_GLIDE_DEG = 6.0
# the ground beyond the touchdown must be level to within this, over the rollout: a glide that
# meets a hillside is a crash, not a landing
LAND_ROLLOUT_M = 200.0
LAND_MAX_SLOPE_DEG = 3.0
STEP_M = 12.5  # the spacing of the checks along an approach or a return (the dense path's)
MAX_POINTS = 200_000
RTL_STEP_M = 200.0  # the homing return is integrated this far a step, then read every STEP_M


@dataclass
class Ending:
    """The end action's items, its notes, and why it should not be flown (None if nothing)."""

    items: list = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    refusal: str | None = None


def landing(pts, checker, scenario, mpu: float) -> tuple[np.ndarray | None, Ending]:
    """The touchdown point (x, y, z local metres) of the straight-in approach from the goal of
    the dense path ``pts`` (None where there is none), and what is noted or refused of it (no
    items: the caller writes them)."""
    goal = pts[-1]
    heading = _final_heading(pts)
    if heading is None:
        return None, Ending(refusal="end land: the path ends on a vertical leg; no heading to land")
    tan_g = math.tan(math.radians(LAND_GLIDE_DEG))
    lowest = float(scenario.terrain_map.heights.min()) * mpu
    reach = max(goal[2] - lowest, 0.0) / tan_g + STEP_M
    s = np.linspace(0.0, reach, int(min(MAX_POINTS, math.ceil(reach / STEP_M) + 1)))
    xy = goal[:2] + s[:, None] * heading
    line = goal[2] - s * tan_g
    ground = checker._ground(np.column_stack([xy, line]))
    above = line - ground
    down = int(np.argmax(above <= 0)) if (above <= 0).any() else len(s) - 1
    if down == 0:
        return None, Ending(refusal="end land: the goal is not above the terrain ahead of it")
    # the touchdown between the last point above the ground and the first on or under it
    f = above[down - 1] / (above[down - 1] - above[down])
    touch_s = s[down - 1] + f * (s[down] - s[down - 1])
    touch = np.r_[goal[:2] + touch_s * heading, goal[2] - touch_s * tan_g]
    span = f"the {LAND_GLIDE_DEG:g} degree straight-in approach, {_distance(touch_s)} long,"
    at = _at(scenario, mpu)
    rollout = touch[:2] + np.linspace(0.0, LAND_ROLLOUT_M, 17)[:, None] * heading
    outside = _outside_bounds(np.vstack([xy[:down], rollout]), scenario.bounds, mpu)
    if outside is not None:
        why = f"end land: {span} leaves the scenario's bounds at {at(outside)}"
        return touch, Ending(refusal=why)
    zone = _zone_crossed(goal[:2], touch[:2], checker)
    if zone is not None:
        return touch, Ending(refusal=f"end land: {span} crosses no_fly_zones[{zone}]")
    need = np.minimum(checker.h_min, 0.5 * (line[:down] - touch[2]))
    short = np.flatnonzero(above[:down] < need - 1e-6)
    if len(short):
        k = int(short[0])
        return touch, Ending(
            refusal=f"end land: {span} passes {above[k]:.0f} m over the terrain at {at(xy[k])}, "
            f"{_distance(touch_s - s[k])} short of the touchdown (it needs {need[k]:.0f} m)"
        )
    rise = checker._ground(np.column_stack([rollout, np.zeros(17)])) - touch[2]
    slope = math.degrees(math.atan(float(np.abs(rise).max()) / LAND_ROLLOUT_M))
    if slope > LAND_MAX_SLOPE_DEG:
        return touch, Ending(
            refusal=f"end land: {span} touches down at {at(touch[:2])} on ground that rises or "
            f"falls {slope:.1f} degrees within {LAND_ROLLOUT_M:g} m ahead (at most "
            f"{LAND_MAX_SLOPE_DEG:g})"
        )
    notes = [f"end land: {span} touches down at {at(touch[:2])}"]
    notes += _threat_notes("end land: the approach", np.vstack([goal, touch]), scenario, mpu)
    return touch, Ending(notes=notes)


def return_home(pts, checker, scenario, mpu: float, home_ground: float) -> Ending:
    """What the vehicle's own return from the goal of ``pts`` to home (the ground under the
    start) meets on the line it flies (:func:`return_line`): a refusal if it crosses a no-fly
    zone, otherwise notes of the RTL altitude it needs and of the threats on it."""
    line = return_line(pts, checker)
    crossed = _zone_entered(line, checker)
    if crossed:
        return Ending(
            refusal="end rtl: the vehicle returns home from the goal on its own way, and that "
            f"way crosses {crossed}; the return is not planned"
        )
    ground = checker._ground(line)
    need = float((ground + checker.h_min).max() - home_ground)
    notes = [
        f"end rtl: the return home from the goal is not planned; it keeps "
        f"uav.min_clearance over the terrain only at an RTL altitude of at least {need:.0f} m "
        "above home (ArduPlane RTL_ALTITUDE, PX4 RTL_RETURN_ALT)"
    ]
    notes += _threat_notes("end rtl: the return", line, scenario, mpu)
    return Ending(notes=notes)


def return_line(pts, checker) -> np.ndarray:
    """(N, 3) points STEP_M apart or closer along the return from the goal to home, at the
    goal's height: ArduPlane's RTL homes with no cross-track (:func:`mission.geo.ardupilot_homing`,
    read every ``RTL_STEP_M`` and joined straight).  Read on the straight local line, the
    ceiling-1 plan's return at 47,8,600 asked 581 m of RTL altitude; ArduPlane's way, 12 km off
    it, needs 628 m."""
    lat, lon = checker.geodetic
    way = ardupilot_homing((lat[-1], lon[-1]), (lat[0], lon[0]), RTL_STEP_M)
    corners = np.column_stack(checker.frame.to_local(*way))
    legs = np.hypot(*np.diff(corners, axis=0).T)
    along = np.r_[0.0, np.cumsum(legs)]
    s = np.linspace(0.0, along[-1], int(min(MAX_POINTS, math.ceil(along[-1] / STEP_M) + 2)))
    xy = np.column_stack([np.interp(s, along, corners[:, 0]), np.interp(s, along, corners[:, 1])])
    return np.column_stack([xy, np.full(len(s), pts[-1, 2])])


def loiter(pts, checker, scenario, mpu: float, radius: float) -> Ending:
    """What the circle of ``radius`` round the goal, at its height, meets: a refusal if it enters
    a no-fly zone or passes lower than ``uav.min_clearance`` above the terrain, a note if it
    leaves the bounds (no terrain is known beyond them) or crosses threat circles."""
    goal = pts[-1]
    angle = np.linspace(0.0, 2 * np.pi, max(64, math.ceil(2 * np.pi * radius / STEP_M)))
    ring = np.column_stack(
        [
            goal[0] + radius * np.cos(angle),
            goal[1] + radius * np.sin(angle),
            np.full(len(angle), goal[2]),
        ]
    )
    what = f"end loiter: the vehicle circles the goal at {radius:.0f} m"
    crossed = _zone_entered(ring, checker)
    if crossed:
        return Ending(refusal=f"{what}, and that circle crosses {crossed}")
    clearance = float((goal[2] - checker._ground(ring)).min())
    if clearance < checker.h_min - 1e-6:
        return Ending(
            refusal=f"{what}, and that circle's least height above the terrain is "
            f"{clearance:.1f} m, under uav.min_clearance ({checker.h_min:.1f} m)"
        )
    notes = []
    out = _outside_bounds(ring[:, :2], scenario.bounds, mpu)
    if out is not None:
        notes.append(f"{what}, and that circle leaves the bounds at {_at(scenario, mpu)(out)}")
    return Ending(notes=notes + _threat_notes(f"{what}; it", ring, scenario, mpu))


def _final_heading(pts) -> np.ndarray | None:
    """The unit horizontal direction of the path's end, over its last metre or more."""
    goal = pts[-1, :2]
    back = np.hypot(*(goal - pts[:-1, :2]).T)
    far = np.flatnonzero(back >= 1.0)
    if not len(far):
        return None
    d = goal - pts[far[-1], :2]
    return d / np.hypot(*d)


def _zone_entered(line, checker) -> str | None:
    """ "no_fly_zones[k] (L inside)" for the first zone the polyline ``line`` (N, 3) enters."""
    circles = np.column_stack([checker.zone_centres, checker.zone_radius]).reshape(-1, 3)
    for zone in range(len(circles)):
        inside = inside_length(line, circles[zone][None])
        if inside > 0:
            return f"no_fly_zones[{zone}] ({_distance(inside)} inside)"
    return None


def _zone(checker, k: int) -> np.ndarray:
    return np.r_[checker.zone_centres[k], checker.zone_radius[k]]


def _zone_crossed(a, b, checker) -> int | None:
    """The first no-fly zone the horizontal segment a-b enters, or None."""
    from uavplan.mission.waypoints import segment_distances

    if not len(checker.zone_radius):
        return None
    hit = np.flatnonzero(segment_distances(checker.zone_centres, a, b) < checker.zone_radius)
    return int(hit[0]) if len(hit) else None


def _outside_bounds(xy, bounds, mpu: float):
    """The first of ``xy`` (local metres) outside the bounds' x and y, or None."""
    lo = np.array([bounds.x[0], bounds.y[0]]) * mpu
    hi = np.array([bounds.x[1], bounds.y[1]]) * mpu
    out = np.flatnonzero(((xy < lo - 1e-6) | (xy > hi + 1e-6)).any(axis=1))
    return xy[out[0]] if len(out) else None


def _threat_notes(what: str, line, scenario, mpu: float) -> list[str]:
    """A note for each kind of threat circle the straight ``line`` (2, 3) flies inside."""
    notes = []
    for kind, threats in (("radar", scenario.radars), ("artillery", scenario.artillery)):
        circles = np.array([(t.x, t.y, t.radius) for t in threats], dtype=float).reshape(-1, 3)
        inside = inside_length(line, circles * mpu)
        if inside > 0:
            notes.append(f"{what} flies {_distance(inside)} inside {kind} circles")
    return notes


def _distance(metres: float) -> str:
    return f"{metres / 1000:.1f} km" if metres >= 10_000 else f"{metres:.0f} m"


def _at(scenario, mpu: float):
    def text(xy) -> str:
        return f"({xy[0] / mpu:.6g}, {xy[1] / mpu:.6g}) {scenario.unit}"

    return text
