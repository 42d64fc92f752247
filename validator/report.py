"""The flyability report (docs/design.md section 8) from a flight log, judged against the scenario.

What the path asks, against what the aircraft achieves where it flew (``curvature``, ``climb``,
``dive``). The path's demand is read from its own geometry over windows of ``WINDOW_S`` seconds of
flight and longer (``WINDOW_STEPS`` doublings, each read at the lengths ``WINDOW_PHASES``): the
heading change over a window is the turn it asks, the height gained over a window's ground distance
the climb. A shorter window could not matter (within a second of flight the aircraft absorbs a bend
by a few metres of cross-track error); no longer one hides a weave or a kink, whose turn shows at
full strength in the shortest window that spans it. What the aircraft achieves there is its envelope
(:mod:`aircraft.envelope`) at the altitude flown, turned into ground terms with the ground speed
flown there: the tightest ground radius is ``R_min (gs / V_cruise)^2 / (cos(crab) cos(gamma))``.
``R_min`` was probed at the cruise airspeed, so the bank limit's lateral acceleration is
``V_cruise^2 / R_min``; at bank ``phi`` and path angle ``gamma`` the lift turns the air velocity at
``g cos(gamma) tan(phi)``, and the ground track, at ground speed ``gs``, bends at that times
``cos(crab) / gs^2``, the crab the angle between the air and the ground velocity.  So a turn flown
faster is wider: in an 8.2-degree descent the Cessna, at idle, flew 57.4 m/s and a 450 m turn at
558 m, which the limit read with the airspeed flown (``R_min (gs / tas)^2``, 430 m) passed; and
downwind a turn is wider, and a crosswind makes the crab large: in a 35 m/s crosswind at 50 m/s,
without the ``cos(crab)`` of 44 degrees, a weave of 249-267 m turns passed that the Cessna flew no
tighter than 344 m.  The ground speed, not the airspeed, also keeps the limit steady in gusts,
which swing the airspeed by metres a second while the ground track moves on.  The steepest ground
climb is ``atan(tas sin(gamma_max) / gs)``.
A stretch is flagged where the demand exceeds that by more than ``RADIUS_SLACK`` (radius) or
``ANGLE_SLACK_DEG`` (angles); ``asked`` and ``achieved`` are the path's radius (angle) and the
aircraft's limit at the stretch's worst point (where the one exceeds the other most), and
``flown`` what the flight did over it (the
tightest radius of its ground track, its mean flight-path angle). A climb or dive also gives
``limit_airspeed_mps``, the cruise speed its limit was probed at, and ``flown_airspeed_mps``, the
mean airspeed flown over it: an aircraft that slows to its under-speed protection can climb steeper
than its limit (the Aerosonde flew 9.83 deg of a 10-deg climb at 22.5 m/s on average, its protection
speed 22.4, against 8.04 at cruise), and the verdict still flags it, because it does so on the
margin the protection keeps.

What the flight did (``tracking``, ``terrain``, ``clearance``, ``no_fly``, ``stall``, ``goal``,
``fuel`` or ``energy``):

- ``tracking``: cross-track or altitude error beyond the tolerance (:func:`tracking_tolerance`);
  ``asked`` the tolerance, ``achieved`` the worst error (m); ``axis`` says which.
- ``terrain``: contact (height above the scenario's terrain < 0; at a logged row the flight
  ends, between two rows, a ridge narrower than the guidance step, it flies on).
- ``clearance``: flown below the scenario's ``min_clearance``; ``asked`` the clearance asked,
  ``achieved`` the least flown (m).  ``clearance_min`` in the report is the least over the flight.
  Both read the legs between the logged rows too, cell by cell (:func:`_clearance_between_rows`).
- ``no_fly``: the track inside a no-fly zone, at a row or on the leg between two;
  ``zone`` its index, ``achieved`` the depth (m).
- ``bounds``: the path outside the scenario's bounds (judged on the path: a plan laid along the
  ceiling is flown within ``tracking``'s tolerance of it); ``axis`` x, y or z, ``achieved`` how
  far out (m).
- ``stall``: the angle of attack within ``STALL_MARGIN_DEG`` of the stall for ``MIN_STALL_S``, or
  the flight ended stalled (airspeed or angle of attack); ``asked`` the limit, ``achieved`` the
  worst flown (deg, or m/s for an airspeed stall).
- ``goal``: the flight did not end at the goal (a timeout, a divergence, a crash, a stall, empty
  tanks), or ended there missing it in 3D by more than the tolerance; ``reason`` says which.
- ``fuel`` / ``energy``: less than the reserve left at the end (``RESERVE_MIN`` minutes at the
  flight's own mean burn rate at cruise), or the tanks / battery ran out.

Stretches shorter than ``MIN_SATURATION_S`` of flight are not reported for tracking; gaps
shorter than ``BRIDGE_S`` join stretches.  ``x, y, z`` is where the stretch is worst (on the
path for the path's demands, on the track otherwise), in the scenario's unit.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree
from uavplan.aircraft.envelope import limits_at
from uavplan.mission.waypoints import bounds_excursion
from uavplan.planner.problem import TERMS, PathProblem, inside_length
from uavplan.validator.flight import FlightLog
from uavplan.validator.reference import ReferencePath

WINDOW_S = 1.0
COS_CRAB_MIN = 0.1  # a crab beyond 84 degrees: a wind about as fast as the aircraft
WINDOW_STEPS = 3
# each doubling read at four lengths: with lengths of 1, 2 and 4 s only, a porpoise of exactly
# 1 s period gained no height over any window and passed, while one of 2 s, asking half the
# angle, was a climb
WINDOW_PHASES = (1.0, 1.25, 1.5, 1.75)
RADIUS_SLACK = 0.02
ANGLE_SLACK_DEG = 0.25
STALL_MARGIN_DEG = 2.0
MIN_STALL_S = 1.0
MIN_SATURATION_S = 0.0
BRIDGE_S = 2.0
RESERVE_MIN = 30.0
BOUNDS_SLACK_M = 0.01
TRACK_ROWS = 2000
TURN_RATE_WINDOW_S = 1.0

# Tracking tolerance (see tracking_tolerance)
CROSS_RADIUS_FRACTION = 0.1
CROSS_WINGSPANS = 4.0
ALTITUDE_WINGSPANS = 2.0
ALTITUDE_RADIUS_FRACTION = 0.05


def tracking_tolerance(profile: dict, acceptance_radius_m: float = 0.0) -> dict[str, float]:
    """How far from the path a flight may stray and still be flying it.

    Cross-track: the larger of ``CROSS_RADIUS_FRACTION`` of the aircraft's least turn radius
    (an aircraft that turns wide strays wide while it rolls in) and ``CROSS_WINGSPANS``
    wingspans; altitude: the larger of ``ALTITUDE_RADIUS_FRACTION`` of the radius and
    ``ALTITUDE_WINGSPANS`` wingspans.  A mission flown waypoint by waypoint adds an acceptance
    radius to the cross-track tolerance (the largest of a waypoint where a turn follows, not the
    goal's: :mod:`validator.mission`): the autopilot turns for the next leg that far before the
    waypoint.  c172x: 43.8 m and 21.9 m; aerosonde: 11.6 m and 5.8 m.
    """
    radius = limits_at(profile, 0.0)["min_turn_radius_m"]
    span = profile["wingspan_m"]
    cross = max(CROSS_RADIUS_FRACTION * radius, CROSS_WINGSPANS * span) + acceptance_radius_m
    altitude = max(ALTITUDE_RADIUS_FRACTION * radius, ALTITUDE_WINGSPANS * span)
    return {"cross_track_m": _r(cross), "altitude_m": _r(altitude)}


def build_report(
    profile,
    scenario,
    ref: ReferencePath,
    log: FlightLog,
    origin_alt: float,
    conditions,
    acceptance_radius_m: float = 0.0,
    plan_altitude_slack_m: float | None = None,
) -> dict:
    """The report of the flight ``log`` of ``ref``.  A mission's flight (``acceptance_radius_m``
    its turns' largest acceptance radius) is tracked against its legs; with
    ``plan_altitude_slack_m`` it is also judged against the plan's spline
    (:func:`_against_plan`), and the report's ``plan_deviation`` says how far it strayed."""
    d = log.array()
    unit = scenario.metres_per_unit
    d["clearance"] = _clearance_between_rows(d, scenario, unit)
    tol = tracking_tolerance(profile, acceptance_radius_m)
    found = _path_demands(profile, ref, d, origin_alt, unit, conditions.wind_vector_ms)
    found += _tracking(d, ref, tol, unit)
    deviation = None
    if plan_altitude_slack_m is not None:
        against, deviation = _against_plan(d, ref, tol, plan_altitude_slack_m, unit)
        found += against
    found += _clearance(d, scenario, unit)
    found += _no_fly(d, scenario, unit)
    found += _bounds(d, scenario, ref, unit)
    found += _stall(profile, d, log, unit)
    found += _goal(d, ref, log, tol, unit)
    energy, shortfall = _energy(profile, d, log, unit)
    found += shortfall
    found.sort(key=lambda v: (v["t_start_s"], v["limit"]))
    cross, alt = np.abs(d["cross_track"]), np.abs(d["alt_error"])
    flown_alt = float(np.mean(d["z"])) + origin_alt
    report = {
        "aircraft": profile["name"],
        "flyable": not found,
        "end": log.end,
        "duration_s": _r(d["t"][-1]),
        "conditions": conditions.as_dict(),
        "errors": {
            "cross_track_max_m": _r(cross.max()),
            "cross_track_rms_m": _r(math.sqrt(np.mean(cross**2))),
            "altitude_max_m": _r(alt.max()),
            "altitude_rms_m": _r(math.sqrt(np.mean(alt**2))),
        },
        "tolerance": tol,
        "limits": _limits(profile, scenario, ref, flown_alt),
        "exposure": _exposure(d, scenario, unit),
        "clearance_min": _r(float(d["clearance"].min()) / unit, 4 if unit > 1 else 2),
        "violations": found,
        "track": _track(d, unit),
    }
    report.update(energy)
    if deviation is not None:
        report["plan_deviation"] = deviation
    return report


def untrimmed_report(profile, scenario, ref: ReferencePath, origin_alt, conditions, reason) -> dict:
    """The report of a flight that never began: JSBSim found no trim for the aircraft at its
    cruise speed at the start (above its ceiling, say).  Not flyable, with a ``goal`` item at the
    start whose ``achieved`` is the whole path's length left unflown; the flight's own figures
    (errors, exposure, clearance, fuel) are None, as nothing was flown."""
    unit = scenario.metres_per_unit
    start = ref.points[0]
    item = _item("goal", np.zeros(1), 0, 0, start, unit, 0.0, ref.length)
    item["reason"] = reason
    return {
        "aircraft": profile["name"],
        "flyable": False,
        "end": "untrimmed",
        "duration_s": 0.0,
        "conditions": conditions.as_dict(),
        "errors": None,
        "tolerance": tracking_tolerance(profile, 0.0),
        "limits": _limits(profile, scenario, ref, float(start[2]) + origin_alt),
        "exposure": None,
        "clearance_min": None,
        "violations": [item],
        "track": [],
    }


def _limits(profile, scenario, ref: ReferencePath, altitude_msl: float) -> dict:
    """What the scenario allowed, what the path asks, and the aircraft's envelope at
    ``altitude_msl``."""
    unit = scenario.metres_per_unit
    at_alt = limits_at(profile, altitude_msl)
    return {
        "planned": {
            "min_turn_radius_m": _r(unit / scenario.uav.max_curvature),
            "max_climb_deg": scenario.uav.max_climb_deg,
            "max_dive_deg": scenario.uav.max_climb_deg,
        },
        "path": {
            "min_turn_radius_m": _radius(ref.curvature.max()),
            "max_climb_deg": _r(math.degrees(max(ref.gamma.max(), 0.0))),
            "max_dive_deg": _r(math.degrees(max(-ref.gamma.min(), 0.0))),
        },
        "aircraft": {k: _r(v) for k, v in at_alt.items()} | {"altitude_m": _r(altitude_msl)},
    }


def _radius(curvature: float) -> float | None:
    """Turn radius in metres; None for a straight path."""
    return _r(1.0 / curvature) if curvature > 1e-9 else None


def _r(v: float, digits: int = 2) -> float:
    return round(float(v), digits) + 0.0  # no -0.0


# -- what the path asks against what the aircraft achieves ------------------------------------
def _path_demands(profile, ref: ReferencePath, d, origin_alt, unit, wind_en) -> list[dict]:
    """``curvature``, ``climb`` and ``dive`` stretches of the path (see the module docstring);
    ``wind_en`` the mean wind (east, north) in m/s."""
    s = ref.s
    flown_s = np.maximum.accumulate(d["s"])
    cruise = profile["cruise_speed_mps"]
    d = d | {"cos_crab": _cos_crab(d, wind_en)}

    def along(column, default):  # a flight column at each path sample (the unflown part: default)
        values = np.interp(s, flown_s, d[column])
        return np.where(s <= flown_s[-1], values, default)

    gs = np.maximum(along("ground_speed_true", cruise), 1.0)
    tas = np.maximum(along("airspeed", cruise), 1.0)
    limits = limits_at(profile, along("z", ref.points[:, 2]) + origin_alt)  # at the height flown
    cos_crab = np.maximum(along("cos_crab", 1.0), COS_CRAB_MIN)
    # R_min was probed at the cruise airspeed: g tan(bank limit) = cruise^2 / R_min
    tightest = limits["min_turn_radius_m"] * (gs / cruise) ** 2 / (cos_crab * np.cos(ref.gamma))
    radius_ok = tightest * (1 - RADIUS_SLACK)
    climb_ok = np.degrees(np.arctan(tas * np.sin(np.radians(limits["max_climb_deg"])) / gs))
    dive_ok = np.degrees(np.arctan(tas * np.sin(np.radians(limits["max_dive_deg"])) / gs))
    heading = np.unwrap(ref.heading)
    n = len(s)
    turn_flag, climb_flag, dive_flag = (np.zeros(n, bool) for _ in range(3))
    for w in cruise * WINDOW_S * np.outer(2.0 ** np.arange(WINDOW_STEPS), WINDOW_PHASES).ravel():
        j = np.minimum(np.searchsorted(s, s + w), n - 1)
        mid = np.minimum(np.searchsorted(s, s + w / 2), n - 1)  # a window's demand, at its middle
        run = s[j] - s
        ok = run > 0.5 * w  # a window cut short by the goal asks nothing more than its parent
        with np.errstate(divide="ignore", invalid="ignore"):
            r_w = np.where(ok, run / np.abs(heading[j] - heading), np.inf)
            rise = ref.points[j, 2] - ref.points[:, 2]
            angle = np.where(ok, np.degrees(np.arctan2(rise, run)), 0.0)
        turn_flag[mid[r_w < radius_ok[mid]]] = True
        climb_flag[mid[angle > climb_ok[mid] + ANGLE_SLACK_DEG]] = True
        dive_flag[mid[-angle > dive_ok[mid] + ANGLE_SLACK_DEG]] = True
    half = cruise * WINDOW_S / 2  # a stretch reaches half a window out (m)
    point_radius = 1.0 / np.maximum(ref.curvature, 1e-12)
    found = []
    for i0, i1 in _runs(s, turn_flag, half):  # asked and achieved at the same, worst, point
        k = i0 + int(np.argmin(point_radius[i0 : i1 + 1] / tightest[i0 : i1 + 1]))
        flown = _flown_min_radius(d, s[i0], s[i1])
        found.append(
            _path_item(
                "curvature", d, s, i0, i1, ref.points[k], unit, point_radius[k], tightest[k], flown
            )
        )
    for name, flag, ok, sign in (
        ("climb", climb_flag, climb_ok, 1.0),
        ("dive", dive_flag, dive_ok, -1.0),
    ):
        steep = sign * np.degrees(ref.gamma)
        for i0, i1 in _runs(s, flag, half):
            k = i0 + int(np.argmax(steep[i0 : i1 + 1] - ok[i0 : i1 + 1]))
            flown = _flown_mean(d, "gamma_deg", s[i0], s[i1])
            flown = None if flown is None else sign * flown
            item = _path_item(name, d, s, i0, i1, ref.points[k], unit, steep[k], ok[k], flown)
            # the limit is the envelope's at cruise; an aircraft that slows to its under-speed
            # protection climbs steeper, on the margin the protection keeps
            speed = _flown_mean(d, "airspeed", s[i0], s[i1])
            item["limit_airspeed_mps"] = _r(cruise)
            item["flown_airspeed_mps"] = None if speed is None else _r(speed)
            found.append(item)
    return found


def _cos_crab(d, wind_en) -> np.ndarray:
    """The cosine of the angle between the ground and the air velocity (horizontal), each row:
    the air velocity is the ground velocity less the wind."""
    gx, gy = d["ground_speed"] * np.sin(d["course"]), d["ground_speed"] * np.cos(d["course"])
    ax, ay = gx - wind_en[0], gy - wind_en[1]
    norm = np.maximum(np.hypot(gx, gy) * np.hypot(ax, ay), 1e-9)
    return (gx * ax + gy * ay) / norm


def _runs(s: np.ndarray, flag: np.ndarray, reach_m: float) -> list[tuple[int, int]]:
    """Index ranges [i0, i1] where ``flag`` holds, each widened by ``reach_m`` of path either
    side (and runs that then touch joined).  The reach is a distance, not a sample count: a
    path's samples crowd where it bends, and a count taken elsewhere would leave a kink's
    flagged samples in dozens of slivers."""
    hits = np.flatnonzero(flag)
    grown = np.zeros(len(flag) + 1, np.int32)
    np.add.at(grown, np.searchsorted(s, s[hits] - reach_m), 1)
    np.add.at(grown, np.searchsorted(s, s[hits] + reach_m, side="right"), -1)
    edges = np.diff(np.r_[0, (np.cumsum(grown[:-1]) > 0).astype(np.int8), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def _flight_rows(d, s0, s1) -> np.ndarray:
    return np.flatnonzero((d["s"] >= s0) & (d["s"] <= s1))


def _flown_min_radius(d, s0, s1) -> float | None:
    rows = _flight_rows(d, s0, s1)
    return None if len(rows) == 0 else float(np.min(_flown_radius(d)[rows]))


def _flown_mean(d, column, s0, s1) -> float | None:
    rows = _flight_rows(d, s0, s1)
    return None if len(rows) == 0 else float(np.mean(d[column][rows]))


def _path_item(limit, d, s, i0, i1, point, unit, asked, achieved, flown) -> dict:
    """A violation of the path's own geometry, timed by when the flight was there (the goal's
    time beyond the end of a shortened flight)."""
    flown_s = np.maximum.accumulate(d["s"])
    t0, t1 = (float(np.interp(v, flown_s, d["t"])) for v in (s[i0], s[i1]))
    item = {
        "limit": limit,
        "t_start_s": _r(t0),
        "t_end_s": _r(t1),
        "x": _r(point[0] / unit, 4),
        "y": _r(point[1] / unit, 4),
        "z": _r(point[2] / unit, 4),
        "asked": _r(asked),
        "achieved": _r(achieved),
    }
    item["flown"] = None if flown is None or not math.isfinite(flown) else _r(flown)
    return item


# -- what the flight did ----------------------------------------------------------------------
def _tracking(d, ref, tol, unit) -> list[dict]:
    t = d["t"]
    ratio_x = np.abs(d["cross_track"]) / tol["cross_track_m"]
    ratio_z = np.abs(d["alt_error"]) / tol["altitude_m"]
    out = []
    for i0, i1 in _stretches(t, (ratio_x > 1) | (ratio_z > 1), MIN_SATURATION_S):
        span = slice(i0, i1 + 1)
        kx, kz = i0 + int(np.argmax(ratio_x[span])), i0 + int(np.argmax(ratio_z[span]))
        if ratio_x[kx] >= ratio_z[kz]:
            axis, k, limit, worst = (
                "cross_track",
                kx,
                tol["cross_track_m"],
                abs(d["cross_track"][kx]),
            )
        else:
            axis, k, limit, worst = "altitude", kz, tol["altitude_m"], abs(d["alt_error"][kz])
        item = _item("tracking", t, i0, i1, np.array(ref.at(d["s"][k])), unit, limit, worst)
        item["axis"] = axis
        out.append(item)
    return out


def _against_plan(d, ref: ReferencePath, tol, altitude_slack_m, unit):
    """A mission's flight against the plan's spline, not its own legs: a mission whose
    waypoints were moved, or that was flown at another ``--origin`` than it was exported at,
    can track its legs perfectly and still not fly the plan.

    Each flight row is compared with the spline's nearest point across (its horizontal distance)
    and in height; the first row with the plan's start and the last with its goal, so that a
    mission that starts late or ends short is caught too.  Tolerances: the tracking tolerance
    across (which holds the acceptance radius of the turns) and in height plus
    ``altitude_slack_m`` (half the largest acceptance radius, the exporter's default tolerance:
    a leg's chord leaves a climbing spline by that much).  Returns (``tracking`` items with
    ``against: "plan"`` and a ``goal`` item when the flight ends away from the plan's goal, the
    largest deviations {"cross_track_m", "altitude_m"})."""
    track = np.column_stack([d["x"], d["y"], d["z"]])
    across, nearest = cKDTree(ref.points[:, :2]).query(track[:, :2])
    height = track[:, 2] - ref.points[nearest, 2]
    for row, point in ((0, ref.points[0]), (-1, ref.points[-1])):
        across[row] = math.hypot(*(track[row, :2] - point[:2]))
        height[row] = track[row, 2] - point[2]
    limits = {"cross_track": tol["cross_track_m"], "altitude": tol["altitude_m"] + altitude_slack_m}
    errors = {"cross_track": across, "altitude": np.abs(height)}
    ratio = {axis: errors[axis] / limits[axis] for axis in limits}
    t, found = d["t"], []
    for i0, i1 in _stretches(t, (ratio["cross_track"] > 1) | (ratio["altitude"] > 1), 0.0):
        worst = {axis: i0 + int(np.argmax(r[i0 : i1 + 1])) for axis, r in ratio.items()}
        axis = max(worst, key=lambda a: ratio[a][worst[a]])
        k = worst[axis]
        where = ref.points[nearest[k]] if 0 < k < len(t) - 1 else ref.points[0 if k == 0 else -1]
        item = _item("tracking", t, i0, i1, where, unit, limits[axis], errors[axis][k])
        found.append(item | {"axis": axis, "against": "plan"})
    if ratio["cross_track"][-1] > 1 or ratio["altitude"][-1] > 1:
        last = len(t) - 1
        item = _item(
            "goal",
            t,
            last,
            last,
            ref.points[-1],
            unit,
            math.hypot(*limits.values()),
            math.hypot(across[-1], height[-1]),
        )
        item["reason"] = (
            f"the mission ended {across[-1]:.0f} m to the side of the plan's goal and "
            f"{abs(height[-1]):.0f} m {'above' if height[-1] > 0 else 'below'} it"
        )
        found.append(item)
    deviation = {f"{axis}_m": _r(errors[axis].max()) for axis in limits}
    return found, deviation


def _clearance_between_rows(d, scenario, unit) -> np.ndarray:
    """Each row's clearance (m), lowered to the least of the legs to its neighbours where a leg
    dips below the scenario's ``min_clearance``: the rows are a guidance step apart (5 m for the
    Cessna), and a ridge or a mast narrower than that stood between two rows unseen (a wall 4 m
    thick and 150 m tall across a path at 100 m passed with a clearance of 99.3 m).  The legs'
    depth is the planner's own per-leg terrain term, which walks every cell a leg crosses."""
    clearance = d["clearance"]
    if len(clearance) < 2:
        return clearance
    track = np.column_stack([d["x"], d["y"], d["z"]]) / unit
    legs = np.stack([track[:-1], track[1:]], axis=1)
    still = np.zeros_like(legs)  # no speed: no curvature on a lone leg
    depth = PathProblem(scenario).sampled_terms(legs, still, still)[:, TERMS.index("terrain")]
    leg = np.where(depth > 0, (scenario.uav.min_clearance - depth) * unit, np.inf)
    return np.minimum(clearance, np.minimum(np.r_[np.inf, leg], np.r_[leg, np.inf]))


def _zone_depth(d, zone, unit) -> np.ndarray:
    """Each row's depth (m) into ``zone``: its own, or that of the legs to its neighbours where
    they pass nearer the centre (a zone narrower than a guidance step fits between two rows)."""
    cx, cy = zone.x * unit, zone.y * unit
    x, y = d["x"], d["y"]
    depth = zone.radius * unit - np.hypot(x - cx, y - cy)
    if len(x) < 2:
        return depth
    ax, ay, sx, sy = x[:-1], y[:-1], np.diff(x), np.diff(y)
    q = sx * sx + sy * sy
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.clip(np.where(q > 0, ((cx - ax) * sx + (cy - ay) * sy) / q, 0.0), 0.0, 1.0)
    leg = zone.radius * unit - np.hypot(ax + t * sx - cx, ay + t * sy - cy)
    return np.maximum(depth, np.maximum(np.r_[-np.inf, leg], np.r_[leg, -np.inf]))


def _clearance(d, scenario, unit) -> list[dict]:
    t, clearance = d["t"], d["clearance"]
    asked = scenario.uav.min_clearance * unit
    out = []
    for i0, i1 in _stretches(t, clearance < asked, 0.0):
        k = i0 + int(np.argmin(clearance[i0 : i1 + 1]))
        limit = "terrain" if clearance[k] < 0 else "clearance"
        out.append(_item(limit, t, i0, i1, _flown_point(d, k), unit, asked, clearance[k]))
    return out


def _no_fly(d, scenario, unit) -> list[dict]:
    t, out = d["t"], []
    for n, zone in enumerate(scenario.no_fly_zones):
        depth = _zone_depth(d, zone, unit)
        for i0, i1 in _stretches(t, depth > 0, 0.0):
            k = i0 + int(np.argmax(depth[i0 : i1 + 1]))
            item = _item("no_fly", t, i0, i1, _flown_point(d, k), unit, 0.0, depth[k])
            item["zone"] = n
            out.append(item)
    return out


def _bounds(d, scenario, ref: ReferencePath, unit) -> list[dict]:
    """``bounds``: where the path asks to fly outside the scenario's bounds (the airspace the
    planner searched; its top is the ceiling) by more than ``BOUNDS_SLACK_M``; ``axis`` says
    which, ``achieved`` how far out (m), ``flown`` how far out the flight went there.  Judged on
    the path, not the track: a path laid along the ceiling is flown within the tracking
    tolerance of it, which ``tracking`` judges."""
    out_m = bounds_excursion(ref.points / unit, scenario.bounds) * unit
    track = np.column_stack([d["x"], d["y"], d["z"]]) / unit
    flown_m = bounds_excursion(track, scenario.bounds) * unit
    found = []
    for i0, i1 in _runs(ref.s, out_m.max(axis=1) > BOUNDS_SLACK_M, 0.0):
        span = out_m[i0 : i1 + 1]
        k, axis = np.unravel_index(int(np.argmax(span)), span.shape)
        k += i0
        rows = _flight_rows(d, ref.s[i0], ref.s[i1])
        flown = float(flown_m[rows, axis].max()) if len(rows) else None
        item = _path_item(
            "bounds", d, ref.s, i0, i1, ref.points[k], unit, 0.0, out_m[k, axis], flown
        )
        found.append(item | {"axis": "xyz"[axis]})
    return found


def _stall(profile, d, log, unit) -> list[dict]:
    t, alpha = d["t"], d["alpha_deg"]
    stall_alpha = profile.get("stall_alpha_deg")
    out = []
    if stall_alpha is not None:
        near = alpha > stall_alpha - STALL_MARGIN_DEG
        for i0, i1 in _stretches(t, near, MIN_STALL_S):
            k = i0 + int(np.argmax(alpha[i0 : i1 + 1]))
            asked = stall_alpha - STALL_MARGIN_DEG
            out.append(_item("stall", t, i0, i1, _flown_point(d, k), unit, asked, alpha[k]))
    if log.end == "stall" and not out:
        last = len(t) - 1
        i0 = int(np.searchsorted(t, t[last] - 1.0))
        k = i0 + int(np.argmin(d["airspeed"][i0:]))
        item = _item(
            "stall",
            t,
            i0,
            last,
            _flown_point(d, k),
            unit,
            profile["airspeed_min_mps"],
            d["airspeed"][k],
        )
        out.append(item)
    return out


def _goal(d, ref, log, tol, unit) -> list[dict]:
    t = d["t"]
    last = len(t) - 1
    goal = ref.points[-1]
    if log.end != "goal":
        item = _item("goal", t, last, last, goal, unit, 0.0, ref.length - d["s"][last])
        item["reason"] = log.reason or log.end
        return [item]
    dz, cross = d["alt_error"][last], d["cross_track"][last]
    if abs(dz) <= tol["altitude_m"] and abs(cross) <= tol["cross_track_m"]:
        return []
    miss = math.hypot(dz, cross)
    item = _item("goal", t, last, last, goal, unit, math.hypot(*tol.values()), miss)
    where = "below" if dz > 0 else "above"
    item["reason"] = (
        f"reached the goal {abs(dz):.0f} m {where} it and {abs(cross):.0f} m to its side "
        f"(tolerance {tol['altitude_m']:g} m, {tol['cross_track_m']:g} m)"
    )
    return [item]


def _energy(profile, d, log, unit) -> tuple[dict, list[dict]]:
    """The report's ``fuel`` (kg) or ``energy`` (Wh), and a violation when the reserve is gone."""
    t, used = d["t"], d["used"]
    duration = max(float(t[-1]), 1e-9)
    rate_per_min = float(used[-1]) / duration * 60.0
    reserve = RESERVE_MIN * rate_per_min
    electric = "energy" in profile
    start = profile["energy"]["battery_wh"] if electric else log.fuel_start_kg
    remaining = start - float(used[-1])
    u = "wh" if electric else "kg"
    key = "energy" if electric else "fuel"
    figures = {
        key: {
            f"start_{u}": _r(start),
            f"used_{u}": _r(used[-1]),
            f"remaining_{u}": _r(remaining),
            f"reserve_{u}": _r(reserve),
        }
    }
    if remaining >= reserve and log.end != key:
        return figures, []
    last = len(t) - 1
    i0 = int(np.searchsorted(used, start - reserve))
    i0 = min(i0, last)
    return figures, [_item(key, t, i0, last, _flown_point(d, i0), unit, reserve, remaining)]


def _exposure(d, scenario, unit) -> dict[str, float]:
    track = np.column_stack([d["x"], d["y"], d["z"]]) / unit
    out = {}
    for kind, items in (("radar", scenario.radars), ("artillery", scenario.artillery)):
        circles = np.array([[c.x, c.y, c.radius] for c in items], dtype=float).reshape(-1, 3)
        out[kind] = _r(inside_length(track, circles), 4 if unit > 1 else 1)
    return out


def _flown_point(d, k) -> np.ndarray:
    return np.array([d["x"][k], d["y"][k], d["z"][k]])


def _item(limit, t, i0, i1, point, unit, asked, achieved) -> dict:
    return {
        "limit": limit,
        "t_start_s": _r(t[i0]),
        "t_end_s": _r(t[i1]),
        "x": _r(point[0] / unit, 4),
        "y": _r(point[1] / unit, 4),
        "z": _r(point[2] / unit, 4),
        "asked": _r(asked),
        "achieved": _r(achieved),
    }


def _stretches(t: np.ndarray, flag: np.ndarray, min_s: float) -> list[tuple[int, int]]:
    """Index ranges [i0, i1] where ``flag`` holds, gaps under BRIDGE_S joined, runs shorter
    than ``min_s`` dropped."""
    idx = np.flatnonzero(flag)
    if len(idx) == 0:
        return []
    runs, start, prev = [], idx[0], idx[0]
    for i in idx[1:]:
        if t[i] - t[prev] > BRIDGE_S:
            runs.append((start, prev))
            start = i
        prev = i
    runs.append((start, prev))
    return [(int(a), int(b)) for a, b in runs if t[b] - t[a] >= min_s]


def _flown_radius(d) -> np.ndarray:
    """Turn radius flown: ground speed over the rate of the ground track's direction, over a
    TURN_RATE_WINDOW_S window (the body's heading would add the sideslip's swings)."""
    t, psi = d["t"], np.unwrap(d["course"])
    if len(t) < 3:
        return np.full(len(t), np.inf)
    half = max(1, int(round(TURN_RATE_WINDOW_S / 2 / max(np.median(np.diff(t)), 1e-9))))
    lo = np.clip(np.arange(len(t)) - half, 0, len(t) - 1)
    hi = np.clip(np.arange(len(t)) + half, 0, len(t) - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.abs((psi[hi] - psi[lo]) / (t[hi] - t[lo]))
        return np.where(rate > 1e-6, d["ground_speed"] / rate, np.inf)


def _track(d, unit) -> list[list[float]]:
    n = len(d["t"])
    step = max(1, math.ceil(n / TRACK_ROWS))
    keep = np.unique(np.r_[np.arange(0, n, step), n - 1])
    cols = (
        d["t"],
        d["x"] / unit,
        d["y"] / unit,
        d["z"] / unit,
        d["airspeed"],
        d["bank_deg"],
        d["gamma_deg"],
    )
    digits = (2, 4 if unit > 1 else 1, 4 if unit > 1 else 1, 4 if unit > 1 else 1, 2, 2, 2)
    return [[round(float(c[i]), g) for c, g in zip(cols, digits, strict=True)] for i in keep]
