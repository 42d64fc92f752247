"""The flyability validator: flies a plan's B-spline in JSBSim under a simple autopilot and reports,
by segment, what the aircraft could not fly (docs/design.md section 8).

- :func:`validate_plan`: plan document in, report dict out.
- :func:`planning_limits`: the ``uav`` limits a plan for an aircraft should use
  (``uavplan plan --aircraft NAME``), from the limits probed in JSBSim with a margin.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from uavplan.aircraft import load_profile
from uavplan.mission.geo import DEFAULT_ORIGIN, GeoFrame, Origin
from uavplan.planner.errors import UserError
from uavplan.planner.plandoc import parse_plan
from uavplan.validator.conditions import STILL_AIR, Conditions

# How far outside the scenario's bounds a control point may lie, in bounds' extents.
BOUNDS_SLACK = 0.5
MAX_ALTITUDE_M = 20_000.0
# Planning margins on the probed limits (see planning_limits).
TURN_RADIUS_MARGIN = 1.5
CLIMB_MARGIN = 0.6

__all__ = [
    "check_plan",
    "planning_limits",
    "validate_plan",
    "Conditions",
    "TURN_RADIUS_MARGIN",
    "CLIMB_MARGIN",
]


def validate_plan(
    plan,
    aircraft: str = "c172x",
    origin: Origin | None = None,
    progress=None,
    conditions: Conditions | None = None,
    mission=None,
) -> dict:
    """Fly ``plan`` (a :class:`planner.plandoc.PlanDocument`, or its dict or JSON) with
    ``aircraft`` in ``conditions`` (default still air) and return the flyability report.
    ``origin`` places local (0, 0, 0) on the globe (default ``mission.geo.DEFAULT_ORIGIN``), in
    the exporter's frame of the scenario (``mission.geo.GeoFrame.for_scenario``);
    ``progress(sim_seconds_done, sim_seconds_estimated)`` is called about once per simulated
    minute.  A plan that does not belong to its own scenario is refused (UserError); one whose
    start the aircraft cannot be trimmed at (above its ceiling, say) is not flyable
    (:func:`validator.report.untrimmed_report`).

    With ``mission`` (a ``.waypoints`` or ``.plan`` file's path, or its mission items), the
    exported mission is flown instead of the spline, leg by leg as an autopilot flies it
    (:mod:`validator.mission`), and the report's ``mission`` says so."""
    from uavplan.validator.flight import fly
    from uavplan.validator.reference import ReferencePath
    from uavplan.validator.report import build_report, untrimmed_report
    from uavplan.validator.sim import quiet_stdout
    from uavplan.validator.start import CannotTrim

    if isinstance(plan, dict | str | bytes):
        plan = parse_plan(plan)
    profile = load_profile(aircraft)
    origin = origin or DEFAULT_ORIGIN
    conditions = conditions or STILL_AIR
    scenario = plan.scenario
    ctrl = check_plan(plan, origin)
    frame = GeoFrame.for_scenario(origin, scenario)
    unit = scenario.metres_per_unit
    ref = ReferencePath(ctrl * unit)
    if ref.length < 1.0:
        raise UserError("plan: the path is shorter than a metre; nothing to fly")
    clearance_at = _clearance_function(scenario.terrain_map, unit)

    guide, about = ref, None
    if mission is not None:
        from uavplan.validator.mission import MissionGuide, load_mission, mission_route

        items = load_mission(mission) if isinstance(mission, str | Path) else list(mission)
        points, radii, about = mission_route(items, plan, origin)
        guide = MissionGuide(points, radii)
    try:
        with quiet_stdout():
            log = fly(profile, guide, frame, clearance_at, progress, conditions)
    except CannotTrim as err:  # valid input the aircraft cannot fly: a verdict, not an error
        report = untrimmed_report(profile, scenario, ref, origin.alt, conditions, str(err))
        return report if about is None else {**report, "mission": about}
    if about is None:
        return build_report(profile, scenario, ref, log, origin.alt, conditions)
    report = build_report(
        profile,
        scenario,
        ref,
        log,
        origin.alt,
        conditions,
        about["acceptance_radius_turns_m"],
        plan_altitude_slack_m=about["acceptance_radius_m"] / 2,
    )
    return {**report, "mission": about}


def _clearance_function(terrain, unit: float):
    """``clearance_at(x, y, z)`` in metres: :meth:`planner.terrain.TerrainMap.height`'s cell
    lookup, for one point in plain Python (called ten times a simulated second)."""
    heights = terrain.heights.tolist()
    ny, nx = len(heights), len(heights[0])
    x0, y0, cell = terrain.x0, terrain.y0, terrain.cell

    def clearance_at(x, y, z):
        i = min(max(math.floor((x / unit - x0) / cell), 0), nx - 1)
        j = min(max(math.floor((y / unit - y0) / cell), 0), ny - 1)
        return z - heights[j][i] * unit

    return clearance_at


def check_plan(plan, origin: Origin = DEFAULT_ORIGIN) -> np.ndarray:
    """The plan's control points (scenario units), once they are shown to be its scenario's: as
    many as ``scenario.path.control_points`` plus start and goal, starting at the start and
    ending at the goal, all within the scenario's bounds widened by ``BOUNDS_SLACK`` of their
    extent, and none higher than ``MAX_ALTITUDE_M`` above MSL at ``origin`` (a plan in another
    unit, or with absurd coordinates, is refused here)."""
    sc = plan.scenario
    ctrl = np.asarray(plan.control_points, dtype=float)
    want = sc.path.control_points + 2
    if len(ctrl) != want:
        raise UserError(
            f"control_points: the plan has {len(ctrl)}, its scenario {sc.name!r} asks for {want} "
            "(path.control_points plus start and goal); the plan is not this scenario's"
        )
    box = np.array([sc.bounds.x, sc.bounds.y, sc.bounds.z], dtype=float)
    extent = np.maximum(box[:, 1] - box[:, 0], 1e-9)
    scale = float(np.max(np.abs(box)))
    for name, point, k in (("start", sc.start, 0), ("goal", sc.goal, len(ctrl) - 1)):
        expected = np.array([point.x, point.y, point.z])
        if not np.allclose(ctrl[k], expected, rtol=1e-6, atol=1e-6 * scale):
            raise UserError(
                f"control_points[{k}]: {ctrl[k].tolist()} is not the scenario's {name} "
                f"{expected.tolist()} ({sc.unit}); the plan is not this scenario's"
            )
    lo, hi = box[:, 0] - BOUNDS_SLACK * extent, box[:, 1] + BOUNDS_SLACK * extent
    outside = np.flatnonzero(((ctrl < lo) | (ctrl > hi)).any(axis=1))
    if len(outside):
        k = int(outside[0])
        raise UserError(
            f"control_points[{k}]: {ctrl[k].tolist()} lies far outside the scenario's bounds "
            f"({sc.unit}); the plan is not this scenario's"
        )
    top = origin.alt + float(ctrl[:, 2].max()) * sc.metres_per_unit
    if top > MAX_ALTITUDE_M:
        raise UserError(
            f"control_points: the path reaches {top:.0f} m above MSL (origin altitude + z in "
            f"{sc.unit}), above the {MAX_ALTITUDE_M:.0f} m any aircraft here flies; is the "
            "scenario's unit right?"
        )
    return ctrl


def planning_limits(aircraft: str, unit: str, band_m: tuple[float, float] | None = None) -> dict:
    """``{"max_curvature": 1/unit, "max_climb_deg": deg}`` for planning with ``aircraft``.

    From the limits stored in the profile's ``probed`` (measured by flight in JSBSim, see
    :mod:`validator.probe`; ``tests/validator/test_probe.py`` checks they still hold): over the
    altitude band ``band_m`` (metres above MSL) the most demanding of the envelope's limits
    there (:func:`aircraft.envelope.band_limits`), or without a band the limits probed at
    300 m.  The turn radius is that radius times ``TURN_RADIUS_MARGIN``, and the climb angle
    ``CLIMB_MARGIN`` times the smaller of the sustained climb and dive angles (the planner
    applies one angle to climbs and dives alike).  The margins leave room for the autopilot's
    lag in entering turns and climbs, for the spline's curvature between the planner's samples,
    and for the airspeed lost in a climbing turn.
    """
    from uavplan.aircraft.envelope import band_limits

    if unit not in ("m", "km"):
        raise UserError(f"unit: expected 'm' or 'km', got {unit!r}")
    profile = load_profile(aircraft)
    probed = profile.get("probed")
    if not probed:
        raise UserError(
            f"aircraft: {aircraft!r} has no probed limits; run uavplan aircraft {aircraft}"
        )
    limits = band_limits(profile, *band_m) if band_m else probed
    per_unit = 1000.0 if unit == "km" else 1.0
    radius_m = limits["min_turn_radius_m"] * TURN_RADIUS_MARGIN
    climb = CLIMB_MARGIN * min(limits["max_climb_deg"], limits["max_dive_deg"])
    return {"max_curvature": per_unit / radius_m, "max_climb_deg": round(climb, 3)}
