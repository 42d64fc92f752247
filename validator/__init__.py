"""The flyability validator: flies a plan's B-spline in JSBSim under a simple autopilot and reports,
by segment, what the aircraft could not fly (DESIGN.md section 8).

- :func:`validate_plan`: plan document in, report dict out.
- :func:`planning_limits`: the ``uav`` limits a plan for an aircraft should use
  (``uavplan plan --aircraft NAME``), from the limits probed in JSBSim with a margin.
"""

from __future__ import annotations

import numpy as np

from aircraft import load_profile
from planner.errors import UserError
from planner.geo import DEFAULT_ORIGIN, GeoFrame, Origin
from planner.plandoc import parse_plan

# Planning margins on the probed limits (see planning_limits).
TURN_RADIUS_MARGIN = 1.5
CLIMB_MARGIN = 0.6

__all__ = ["planning_limits", "validate_plan", "TURN_RADIUS_MARGIN", "CLIMB_MARGIN"]


def validate_plan(
    plan, aircraft: str = "c172x", origin: Origin | None = None, progress=None
) -> dict:
    """Fly ``plan`` (a :class:`planner.plandoc.PlanDocument`, or its dict or JSON) with
    ``aircraft`` and return the flyability report.  ``origin`` places local (0, 0, 0) on the
    globe (default ``planner.geo.DEFAULT_ORIGIN``), in the exporter's frame of the scenario
    (``planner.geo.GeoFrame.for_scenario``); ``progress(sim_seconds_done,
    sim_seconds_estimated)`` is called about once per simulated minute."""
    from validator.flight import fly
    from validator.reference import ReferencePath
    from validator.report import build_report

    if isinstance(plan, dict | str | bytes):
        plan = parse_plan(plan)
    profile = load_profile(aircraft)
    scenario = plan.scenario
    frame = GeoFrame.for_scenario(origin or DEFAULT_ORIGIN, scenario)
    unit = scenario.metres_per_unit
    ref = ReferencePath(np.asarray(plan.control_points, dtype=float) * unit)
    if ref.length < 1.0:
        raise UserError("plan: the path is shorter than a metre; nothing to fly")
    terrain = scenario.terrain_map

    def clearance_at(x, y, z):
        return z - float(terrain.height(x / unit, y / unit)) * unit

    log = fly(profile, ref, frame, clearance_at, progress)
    return build_report(profile, scenario, ref, log)


def planning_limits(aircraft: str, unit: str) -> dict:
    """``{"max_curvature": 1/unit, "max_climb_deg": deg}`` for planning with ``aircraft``.

    From the limits stored in the profile's ``probed`` (measured by flight in JSBSim, see
    :mod:`validator.probe`; ``tests/validator/test_probe.py`` checks they still hold):
    the turn radius is the probed minimum times ``TURN_RADIUS_MARGIN``, and the climb angle is
    ``CLIMB_MARGIN`` times the smaller of the probed sustained climb and dive angles (the planner
    applies one angle to climbs and dives alike).  The margins leave room for the autopilot's
    lag in entering turns and climbs, for the spline's curvature between the planner's samples,
    and for the airspeed lost in a climbing turn.
    """
    if unit not in ("m", "km"):
        raise UserError(f"unit: expected 'm' or 'km', got {unit!r}")
    probed = load_profile(aircraft).get("probed")
    if not probed:
        raise UserError(
            f"aircraft: {aircraft!r} has no probed limits; run uavplan aircraft {aircraft}"
        )
    per_unit = 1000.0 if unit == "km" else 1.0
    radius_m = probed["min_turn_radius_m"] * TURN_RADIUS_MARGIN
    climb = CLIMB_MARGIN * min(probed["max_climb_deg"], probed["max_dive_deg"])
    return {"max_curvature": per_unit / radius_m, "max_climb_deg": round(climb, 3)}
