"""Flying an exported mission file as an autopilot flies it (``uavplan validate --mission FILE``).

The file (``.waypoints`` or ``.plan``, read by :func:`mission.mavlink.read_mission_file`) is put
back into the plan's local frame with the exporter's own projection
(:class:`mission.geo.GeoFrame` of the plan's scenario at ``--origin``), its altitudes read as the
autopilot reads them: ``MAV_FRAME_GLOBAL`` above mean sea level, ``MAV_FRAME_GLOBAL_RELATIVE_ALT``
above home (item 0).  Then, as ArduPlane does:

- **Takeoff**: JSBSim's ground is not the scenario's terrain, so no ground roll is flown; the
  aircraft starts where the takeoff ends, at the takeoff's altitude above home, trimmed, heading
  for the first waypoint.
- **Legs**: from one waypoint to the next along the line ArduPlane flies, straight in its
  north/east offsets from the previous waypoint (:func:`autopilot_route`; it bows off the local
  frame's straight line on a long leg), L1 guidance on it (the target ``L1`` ahead of the nearest
  point of the line, which runs on past the waypoint), the altitude wanted sloping along the leg
  from one waypoint's altitude to the next.
- **Acceptance**: the next leg begins when the aircraft comes within the waypoint's own
  acceptance radius (its param2, waypoint by waypoint, truncated to whole metres and capped at
  255 as ArduPlane keeps it; 0, or below 1 m, means the autopilot's default, taken as the
  exporter's 50 m), or passes the line through the waypoint square to the leg, whichever comes
  first; already within the next waypoint's radius, it takes the leg after that at once
  (ArduPlane: at its next navigation update).  ArduPlane (``verify_nav_wp``) flies an explicit
  param2 as it is, as here; only its ``WP_RADIUS`` (param2 = 0) is scaled by EAS2TAS^2, capped
  by L1 and scaled down for turns under 90 degrees.  The exporter's radii also allow for the
  EAS2TAS^2 growth, as a margin (:mod:`mission.waypoints`).
- **End**: the mission is done at its last position item (the goal; a loiter or land item sits
  there too), reached within its radius but no more than ``GOAL_RADIUS_CAP_M`` (5 m) off it, or
  on the line through it square to the last leg: ArduPlane would take the end action as soon as
  it is within the goal's radius, up to 255 m short, but the plan is judged to its end (a
  mission exported with ``--acceptance-radius 300`` used to be done 300 m short and still
  count as at the goal).  The end action itself (loitering, returning, landing) is named in the
  report but not flown: the plan ends at the goal, and so does its judgement.

The report is the spline's (:func:`validator.report.build_report`): the path's demands are read
from the plan's spline, which the legs follow within the exporter's tolerance; the tracking
errors are against the legs, with the largest acceptance radius of a waypoint where a turn
follows (``acceptance_radius_turns_m``; not the goal's, which used to be added) added to the
cross-track tolerance; and the report's ``mission`` says what was flown (``acceptance_radius_m``
the largest radius, ``acceptance_radius_min_m`` the smallest, ``goal_reached_within_m``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from uavplan.mission.geo import GeoFrame, autopilot_leg
from uavplan.mission.waypoints import (
    DEFAULT_ACCEPTANCE_RADIUS_M,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_LOITER_UNLIM,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAX_ACCEPTANCE_RADIUS_M,
)
from uavplan.planner.errors import UserError

END_ACTIONS = {
    MAV_CMD_NAV_LOITER_UNLIM: "loiter",
    MAV_CMD_NAV_RETURN_TO_LAUNCH: "rtl",
    MAV_CMD_NAV_LAND: "land",
}


# The goal is reached within its own acceptance radius but no farther than this, or on the line
# through it square to the last leg (where the spline's flight ends too).  ArduPlane would take
# its end action at the goal's radius (up to 255 m short); the plan's judgement needs its end.
GOAL_RADIUS_CAP_M = 5.0
# How far the file's home may lie from the ground under the plan's start (the files keep
# positions to about 0.1 m): beyond it, the mission was exported at another --origin.
HOME_SLACK_M = 5.0
HOME_ALT_SLACK_M = 1.0
# the most the chords between the points a bowed leg is flown through leave its line
ROUTE_SAG_M = 0.1


class MissionGuide:
    """Leg-by-leg guidance through ``points`` (N, 3) local metres; ``radii`` (N,) the acceptance
    radius of each point."""

    def __init__(self, points: np.ndarray, radii: np.ndarray):
        self.points = np.asarray(points, dtype=float)
        self.radii = np.asarray(radii, dtype=float)
        legs = np.diff(self.points, axis=0)
        self.leg_len = np.maximum(np.hypot(legs[:, 0], legs[:, 1]), 1e-9)
        self.s0 = np.r_[0.0, np.cumsum(self.leg_len)]
        self.length = float(self.s0[-1])
        heading = math.atan2(legs[0, 0], legs[0, 1])
        self.start = (*self.points[0], heading, math.atan2(legs[0, 2], self.leg_len[0]))
        self.leg = 0

    def __call__(self, st, l1: float):
        """(s, cross-track + left, altitude wanted, leg gamma, L1 target (x, y), mission done)"""
        last = len(self.points) - 1
        while True:
            a, b = self.points[self.leg], self.points[self.leg + 1]
            length = self.leg_len[self.leg]
            ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
            rx, ry = st.x - a[0], st.y - a[1]
            along = rx * ux + ry * uy
            radius = self.radii[self.leg + 1]
            if self.leg + 1 == last:  # the plan's end: at most GOAL_RADIUS_CAP_M short of it
                radius = min(radius, GOAL_RADIUS_CAP_M)
            reached = math.hypot(st.x - b[0], st.y - b[1]) <= radius
            if not (reached or along >= length):
                break
            if self.leg + 1 == last:
                return self._reading(a, b, along, ux, uy, rx, ry, l1, done=True)
            self.leg += 1
        return self._reading(a, b, along, ux, uy, rx, ry, l1, done=False)

    def _reading(self, a, b, along, ux, uy, rx, ry, l1, done):
        length = self.leg_len[self.leg]
        cross = ux * ry - uy * rx
        reach = along + math.sqrt(max(l1 * l1 - cross * cross, 0.0))
        target = (a[0] + ux * reach, a[1] + uy * reach)
        f = min(max(along / length, 0.0), 1.0)
        z = a[2] + f * (b[2] - a[2])
        gamma = math.atan2(b[2] - a[2], length)
        s = self.s0[self.leg] + min(max(along, 0.0), length)
        return s, cross, z, gamma, target, done


def mission_route(items, plan, origin) -> tuple[np.ndarray, np.ndarray, dict]:
    """The positions the autopilot flies through (takeoff point first, local metres), their
    acceptance radii, and what the report says of the mission."""
    if not items or items[0].frame != MAV_FRAME_GLOBAL:
        raise UserError("mission: item 0 must be home in MAV_FRAME_GLOBAL (metres above MSL)")
    home = items[0]
    frame = GeoFrame.for_scenario(origin, plan.scenario)
    _check_home(home, plan, origin, frame)
    rows, radii, end = [], [], "none"
    for k, item in enumerate(items[1:], start=1):
        if item.command in (MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_UNLIM):
            rows.append((item.lat, item.lon, _altitude_msl(item, home, k)))
            radius = item.params[1] if item.command == MAV_CMD_NAV_WAYPOINT else 0.0
            radius = min(math.floor(radius), MAX_ACCEPTANCE_RADIUS_M)  # as ArduPlane keeps it
            radii.append(radius if radius > 0 else DEFAULT_ACCEPTANCE_RADIUS_M)
        if item.command in END_ACTIONS:
            end = END_ACTIONS[item.command]
    if not items[1:] or items[1].command != MAV_CMD_NAV_TAKEOFF:
        raise UserError("mission: item 1 must be the takeoff (MAV_CMD_NAV_TAKEOFF)")
    if len(rows) < 2:
        raise UserError("mission: it has no waypoint after the takeoff")
    lat, lon, alt = np.array(rows, dtype=float).T
    x, y = frame.to_local(lat, lon)
    points = np.column_stack([x, y, alt - origin.alt])
    keep = np.r_[True, np.hypot(*np.diff(points[:, :2], axis=0).T) > 0.5]  # a loiter at the goal
    radii = np.asarray(radii)[keep]
    geodetic = np.column_stack([lat, lon])[keep]
    turns = radii[1:-1]  # where a turn follows: the goal's radius makes no corner
    about = {
        "flown": "the mission file's items, leg by leg",
        "waypoints": int(keep.sum()) - 1,
        "acceptance_radius_m": float(radii[1:].max()),  # of the points flown to
        "acceptance_radius_min_m": float(radii[1:].min()),
        "acceptance_radius_turns_m": float(turns.max()) if len(turns) else 0.0,
        "goal_reached_within_m": float(min(radii[-1], GOAL_RADIUS_CAP_M)),
        "end_action": end,
        "end_action_flown": False,
    }
    route, route_radii = autopilot_route(frame, points[keep], geodetic, radii)
    return route, route_radii, about


def autopilot_route(frame, points, geodetic, radii):
    """The waypoints with each leg bent into the line the autopilot flies between them
    (:func:`mission.geo.autopilot_leg`, straight in its north/east offsets, not in the local
    frame): points along it, enough that the chords between them leave it by less than
    ``ROUTE_SAG_M``, passed through with no acceptance radius (0; the guide takes the next piece
    on crossing the line square to this one).  On a 194 km leg at 47 degrees the line bows 807 m
    off the straight leg; flown straight, the mission of such a leg passed 310 m outside a zone
    that the autopilot's line entered by 496 m."""
    out_points, out_radii = [points[:1]], [radii[:1]]
    for k in range(len(points) - 1):
        mid = autopilot_leg(frame, geodetic[k], geodetic[k + 1], 0.5)
        bow = math.hypot(
            mid[0] - (points[k, 0] + points[k + 1, 0]) / 2,
            mid[1] - (points[k, 1] + points[k + 1, 1]) / 2,
        )
        pieces = max(1, math.ceil(math.sqrt(bow / ROUTE_SAG_M)))
        t = np.arange(1, pieces + 1) / pieces
        x, y = autopilot_leg(frame, geodetic[k], geodetic[k + 1], t)
        x, y = np.atleast_1d(x), np.atleast_1d(y)
        x[-1], y[-1] = points[k + 1, 0], points[k + 1, 1]  # the waypoint itself, exactly
        z = points[k, 2] + t * (points[k + 1, 2] - points[k, 2])
        out_points.append(np.column_stack([x, y, z]))
        out_radii.append(np.r_[np.zeros(pieces - 1), radii[k + 1]])
    return np.vstack(out_points), np.concatenate(out_radii)


def _check_home(home, plan, origin, frame) -> None:
    """The exporter puts home on the ground under the plan's start (``ALT + terrain(start)``
    above MSL); a home elsewhere means the file was exported at another ``--origin`` (or is
    another plan's), and flying it here would fly the plan shifted by the difference."""
    sc = plan.scenario
    mpu = sc.metres_per_unit
    x, y = frame.to_local(home.lat, home.lon)
    off = math.hypot(x - sc.start.x * mpu, y - sc.start.y * mpu)
    at = f"--origin {origin.lat:g},{origin.lon:g},{origin.alt:g}"
    if off > HOME_SLACK_M:
        raise UserError(
            f"mission: its home (item 0) lies {off:.0f} m from the plan's start at {at}; give "
            "the --origin it was exported at (or the plan it was exported from)"
        )
    ground = origin.alt + float(sc.terrain_map.height(sc.start.x, sc.start.y)) * mpu
    if abs(home.alt - ground) > HOME_ALT_SLACK_M:
        raise UserError(
            f"mission: its home (item 0) is at {home.alt:.1f} m above MSL, but the ground under "
            f"the plan's start is at {ground:.1f} m at {at} (ALT + terrain); give the --origin "
            "it was exported at"
        )


def _altitude_msl(item, home, k: int) -> float:
    if item.frame == MAV_FRAME_GLOBAL:
        return item.alt
    if item.frame == MAV_FRAME_GLOBAL_RELATIVE_ALT:
        return home.alt + item.alt
    raise UserError(f"mission: item {k} has frame {item.frame}; expected 0 or 3")


def load_mission(path: str | Path):
    from uavplan.mission.mavlink import read_mission_file

    return read_mission_file(path)["mission"]
