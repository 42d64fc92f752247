"""A plan turned into a MAVLink mission: waypoint reduction and mission items (docs/design.md
section 9).

Pure logic, no pymavlink: :mod:`mission.mavlink` writes the files and talks to vehicles.

Waypoints.  The plan's clamped cubic B-spline (its ``control_points``) is resampled densely, in
metres, and reduced greedily: from each kept point the next one is the farthest dense sample whose
straight leg stays within ``tolerance_m`` (3D) of every dense sample in between, found by doubling
the reach and then bisecting.  Because the distance to a segment is convex, the deviation between
two dense samples exceeds the largest deviation at the samples by at most the spline's sagitta
over one sample spacing s, s^2 / (8 R) at turn radius R (s <= tolerance / 2, and at most
100 000 samples: 1.5 cm at R = 1 km over the 1100 km of the paper scenario).  A leg is also
refused when it enters a no-fly zone deeper than the spline does anywhere, or passes lower above
the terrain than both ``uav.min_clearance`` and the spline over that stretch: reduction never makes
the mission less safe than the plan.

Defaults.  The acceptance radius is 50 m (``DEFAULT_ACCEPTANCE_RADIUS_M``); the tolerance is half
of it, because a fixed-wing vehicle that may pass a waypoint anywhere within the acceptance radius
already spends that much of its error budget near each waypoint.

Items (seq 0 first):

0. home, **on the ground under the start**, ``MAV_FRAME_GLOBAL``, altitude
   ``origin.alt + terrain(start)`` (metres above MSL): where the vehicle is to be armed;
1. ``MAV_CMD_NAV_TAKEOFF`` at the start, to the start's height above that ground
   (``start z - terrain(start)``, relative to home), param1 the minimum climb pitch of 15 degrees;
2. ``MAV_CMD_NAV_WAYPOINT`` for every kept point after the start, altitude
   ``z - terrain(start)`` relative to home, the acceptance radius in param2; the last one is the
   goal;
3. the end action: ``loiter`` (``NAV_LOITER_UNLIM`` at the goal, radius 0 = the vehicle's default),
   ``rtl`` (``NAV_RETURN_TO_LAUNCH``), ``land`` (``NAV_LAND`` at the goal, at ground level) or
   ``none``.

The altitude frame.  Every altitude after home is ``MAV_FRAME_GLOBAL_RELATIVE_ALT``: metres above
home, with home the ground under the start.  ArduPilot and PX4 overwrite item 0 with the point
where the vehicle arms; armed on that ground, it flies each waypoint at ``origin.alt + z`` above
MSL, the plan's own height.  Relative rather than ``MAV_FRAME_GLOBAL`` because the scenario's
terrain and heights are relative to ``origin.alt`` (the vehicle's barometric height above its
arming point keeps them exact even when ALT or the GPS altitude is metres off), and because the
relative frame is the one every ground station and autopilot handles alike (QGroundControl's
"Relative" altitude mode, ``globalPlanAltitudeMode`` 1).  The price: armed anywhere else, the
whole mission shifts by the difference in ground height, so the vehicle must be armed at the
planned home.

Refusal.  :func:`export_refusal` says in one line why a plan should not be flown: it is
infeasible, its flown spline enters a no-fly zone or passes below the terrain clearance between
samples (its ``flown_check``, :mod:`planner.flown`; checked afresh for a document without one),
or the flyability report given with it says not flyable.  The exporters refuse such a
plan (:class:`ExportRefused`) unless forced, and a forced export notes the reason.

No-fly zones become exclusion circles (``MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION``, radius in metres).
When the reduced mission would exceed ``max_items``, the tolerance is loosened until it fits, and
``Mission.notes`` says so; it also notes an infeasible plan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import BSpline
from uavplan.mission.geo import GeoFrame, Origin
from uavplan.planner.errors import UserError
from uavplan.planner.path import SplineBasis, clamped_knots
from uavplan.planner.plandoc import PlanDocument

# MAVLink numbers (common.xml); kept here so this module needs no pymavlink
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LOITER_UNLIM = 17
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION = 5003
MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION = 5004
MAV_CMD_NAV_RALLY_POINT = 5100

END_ACTIONS = ("loiter", "rtl", "land", "none")
DEFAULT_ACCEPTANCE_RADIUS_M = 50.0
DEFAULT_MAX_ITEMS = 700
TAKEOFF_MIN_PITCH_DEG = 15.0
MAX_DENSE_SAMPLES = 100_000
PATH_MISMATCH_LIMIT_M = 1.0
MIN_TOLERANCE_M = 0.5


class ExportRefused(UserError):
    """The plan is well-formed but not safe to fly: the CLI exits 1, the service answers 409."""


@dataclass(frozen=True)
class MissionItem:
    """One MISSION_ITEM: ``params`` are param1..param4, then x = lat, y = lon, z = alt."""

    command: int
    frame: int
    lat: float = 0.0
    lon: float = 0.0
    alt: float = 0.0
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    autocontinue: bool = True


@dataclass(frozen=True)
class FenceCircle:
    lat: float
    lon: float
    radius_m: float
    inclusion: bool = False

    def item(self) -> MissionItem:
        command = (
            MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
            if self.inclusion
            else (MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)
        )
        return MissionItem(
            command, MAV_FRAME_GLOBAL, self.lat, self.lon, 0.0, (self.radius_m, 0.0, 0.0, 0.0)
        )


@dataclass
class Mission:
    """``items`` start with home (seq 0); ``fence`` holds the no-fly circles."""

    items: list[MissionItem]
    fence: list[FenceCircle]
    waypoints: int
    tolerance_m: float
    acceptance_radius_m: float
    max_deviation_m: float
    notes: list[str] = field(default_factory=list)

    @property
    def home(self) -> MissionItem:
        return self.items[0]


# -- the dense path -------------------------------------------------------------------------


def spline_points_m(
    plan: PlanDocument, spacing_m: float, max_points: int = MAX_DENSE_SAMPLES
) -> np.ndarray:
    """The plan's B-spline in local metres, sampled uniformly in its parameter at most
    ``spacing_m`` apart (or at ``max_points`` points, whichever is fewer); first point = start,
    last = goal."""
    ctrl = np.asarray(plan.control_points, dtype=float)
    mpu = plan.scenario.metres_per_unit
    _check_spline_matches_path(plan, ctrl, mpu)
    degree = min(3, len(ctrl) - 1)  # as planner.path.SplineBasis
    spline = BSpline(clamped_knots(len(ctrl), degree), ctrl * mpu, degree)
    speed = float(np.linalg.norm(spline.derivative()(np.linspace(0, 1, 4001)), axis=1).max())
    n = int(min(max_points, max(2, math.ceil(1.05 * speed / spacing_m) + 1)))
    return spline(np.linspace(0.0, 1.0, n))


def _check_spline_matches_path(plan: PlanDocument, ctrl: np.ndarray, mpu: float) -> None:
    basis = SplineBasis.build(len(ctrl), len(plan.path))
    off = np.linalg.norm(basis.values @ ctrl - np.asarray(plan.path), axis=1).max() * mpu
    if not off <= PATH_MISMATCH_LIMIT_M:
        raise UserError(
            f"control_points: their clamped cubic B-spline misses path by up to {off:.1f} m; "
            "the plan document is inconsistent"
        )


# -- reduction ------------------------------------------------------------------------------


def segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from each of ``points`` (k, d) to the segment a-b (d = 2 or 3)."""
    d = b - a
    dd = float(d @ d)
    rel = points - a
    t = np.zeros(len(points)) if dd == 0 else np.clip(rel @ d / dd, 0.0, 1.0)
    off = rel - t[:, None] * d
    return np.sqrt(np.einsum("ij,ij->i", off, off))


class _LegChecker:
    """Decides whether the straight leg between dense samples i and j is acceptable."""

    def __init__(self, pts: np.ndarray, plan: PlanDocument, tolerance_m: float):
        self.pts = pts
        self.tolerance = tolerance_m
        sc = plan.scenario
        self.mpu = sc.metres_per_unit
        self.terrain = sc.terrain_map
        self.h_min = sc.uav.min_clearance * self.mpu
        self.clearance = pts[:, 2] - self._ground(pts)
        zones = np.array([(z.x, z.y, z.radius) for z in sc.no_fly_zones]).reshape(-1, 3) * self.mpu
        self.zone_centres = zones[:, :2]
        # the closest a leg may come to a zone's centre: the radius, or less where the spline
        # itself already goes deeper
        closest = [np.hypot(*(pts[:, :2] - c).T).min() for c in self.zone_centres]
        self.zone_floor = np.minimum(zones[:, 2], closest) if len(zones) else np.zeros(0)

    def _ground(self, pts: np.ndarray) -> np.ndarray:
        return self.terrain.height(pts[:, 0] / self.mpu, pts[:, 1] / self.mpu) * self.mpu

    def deviation(self, i: int, j: int) -> float:
        inner = self.pts[i + 1 : j]
        if len(inner) == 0:
            return 0.0
        return float(segment_distances(inner, self.pts[i], self.pts[j]).max())

    def ok(self, i: int, j: int) -> bool:
        if self.deviation(i, j) > self.tolerance:
            return False
        a, b = self.pts[i], self.pts[j]
        if len(self.zone_floor):
            near = segment_distances(self.zone_centres, a[:2], b[:2])
            if (near < self.zone_floor - 1e-6).any():
                return False
        leg = a + np.linspace(0.0, 1.0, j - i + 1)[:, None] * (b - a)
        need = min(self.h_min, float(self.clearance[i : j + 1].min()))
        return bool((leg[:, 2] - self._ground(leg)).min() >= need - 1e-6)


def reduce_path(checker: _LegChecker) -> list[int]:
    """Indices of the kept dense samples, first 0 and last the goal."""
    last = len(checker.pts) - 1
    kept = [0]
    while kept[-1] < last:
        kept.append(_farthest_reach(checker, kept[-1], last))
    return kept


def _farthest_reach(checker: _LegChecker, i: int, last: int) -> int:
    good, bad = i + 1, None
    while good < last:
        cand = min(i + 2 * (good - i), last)
        if not checker.ok(i, cand):
            bad = cand
            break
        good = cand
    if bad is None:
        return good
    while bad - good > 1:
        mid = (good + bad) // 2
        good, bad = (mid, bad) if checker.ok(i, mid) else (good, mid)
    return good


def max_deviation_m(checker: _LegChecker, kept: list[int]) -> float:
    return max((checker.deviation(i, j) for i, j in zip(kept, kept[1:], strict=False)), default=0.0)


# -- the mission ----------------------------------------------------------------------------


def build_mission(
    plan: PlanDocument,
    origin: Origin,
    *,
    tolerance_m: float | None = None,
    acceptance_radius_m: float | None = None,
    max_items: int = DEFAULT_MAX_ITEMS,
    end: str = "loiter",
) -> Mission:
    """The mission of ``plan`` about ``origin``; raises UserError for bad options."""
    acceptance = _positive("acceptance_radius", acceptance_radius_m, DEFAULT_ACCEPTANCE_RADIUS_M)
    tolerance = _positive("tolerance", tolerance_m, acceptance / 2)
    if tolerance < MIN_TOLERANCE_M:
        raise UserError(
            f"tolerance: {tolerance:g} m is finer than the {MIN_TOLERANCE_M:g} m the mission "
            "files can express meaningfully (they keep about 0.1 m)"
        )
    if end not in END_ACTIONS:
        raise UserError(f"end: {end!r} is not one of {', '.join(END_ACTIONS)}")
    fixed = 2 + (end != "none")  # home, takeoff, end action
    if max_items < fixed + 1:
        raise UserError(f"max_items: {max_items} leaves no room for the goal (need >= {fixed + 1})")

    pts = spline_points_m(plan, tolerance / 2)
    checker = _LegChecker(pts, plan, tolerance)
    kept, notes = _fit_items(checker, max_items - fixed)
    lat, lon = GeoFrame.for_scenario(origin, plan.scenario).to_geodetic(pts[:, 0], pts[:, 1])
    ground = float(checker._ground(pts[:1])[0])  # home: the ground under the start
    items = [
        MissionItem(MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL, lat[0], lon[0], origin.alt + ground),
        MissionItem(
            MAV_CMD_NAV_TAKEOFF,
            MAV_FRAME_GLOBAL_RELATIVE_ALT,
            lat[0],
            lon[0],
            pts[0, 2] - ground,
            (TAKEOFF_MIN_PITCH_DEG, 0.0, 0.0, 0.0),
        ),
    ]
    items += [
        MissionItem(
            MAV_CMD_NAV_WAYPOINT,
            MAV_FRAME_GLOBAL_RELATIVE_ALT,
            lat[k],
            lon[k],
            pts[k, 2] - ground,
            (0.0, acceptance, 0.0, 0.0),
        )
        for k in kept[1:]
    ]
    items += _end_items(end, lat[-1], lon[-1], pts[-1], ground, checker)
    return Mission(
        items=[_finite(item) for item in items],
        fence=no_fly_fence(plan, origin),
        waypoints=len(kept) - 1,
        tolerance_m=checker.tolerance,
        acceptance_radius_m=acceptance,
        max_deviation_m=max_deviation_m(checker, kept),
        notes=notes,
    )


def export_refusal(plan: PlanDocument, report: dict | None = None) -> str | None:
    """Why ``plan`` (with its flyability ``report``, when given) should not be flown, in one line;
    None when nothing speaks against it."""
    if not plan.feasible:
        broken = [k for k, v in plan.constraints.model_dump().items() if v > 0]
        return (
            f"plan: infeasible (violation {plan.violation:.3g}"
            + (f": {', '.join(broken)}" if broken else "")
            + ")"
        )
    flown = flown_refusal(plan)
    if flown:
        return flown
    if report is not None:
        flyable = report.get("flyable") if isinstance(report, dict) else None
        if not isinstance(flyable, bool):
            raise UserError("report: not a flyability report (it has no true/false 'flyable')")
        _check_report_is_of(plan, report)
        if not flyable:
            limits = sorted({v.get("limit", "?") for v in report.get("violations") or []})
            why = ", ".join(limits) or f"ended by {report.get('end', 'unknown')}"
            return f"report: the {report.get('aircraft', 'aircraft')} cannot fly it ({why})"
    return None


def flown_refusal(plan: PlanDocument) -> str | None:
    """The flown spline's breaches of no-fly or terrain (the plan's ``flown_check``, or a fresh
    dense check for a document written without one), in one line; None when it keeps clear."""
    from uavplan.planner.flown import (  # the cost kernel: only where it is needed
        breaches,
        check_plan,
    )

    check = plan.flown_check.model_dump() if plan.flown_check else check_plan(plan)
    broken = breaches(check, plan.scenario.metres_per_unit, plan.scenario.unit)
    if not broken:
        return None
    return f"plan: its flown spline {' and '.join(broken)} between samples (raise path.samples)"


REPORT_START_SLACK = 0.01  # of the bounds' diagonal: the validator's flight begins at the start


def _check_report_is_of(plan: PlanDocument, report: dict) -> None:
    """A report whose flight began elsewhere than the plan's start is another plan's."""
    track = report.get("track") or []
    try:
        x, y = float(track[0][1]), float(track[0][2])
    except (IndexError, TypeError, ValueError):
        return  # no track to compare: the verdict alone is taken
    sc = plan.scenario
    b = sc.bounds
    slack = REPORT_START_SLACK * math.hypot(b.x[1] - b.x[0], b.y[1] - b.y[0])
    if math.hypot(x - sc.start.x, y - sc.start.y) > slack:
        raise UserError(
            f"report: its flight starts at ({x:g}, {y:g}) {sc.unit}, not at this plan's start "
            f"({sc.start.x:g}, {sc.start.y:g}); it is another plan's report"
        )


def check_exportable(
    plan: PlanDocument, report: dict | None = None, force: bool = False
) -> list[str]:
    """Raise :class:`ExportRefused` when :func:`export_refusal` objects and ``force`` is off;
    otherwise the notes a forced export carries (empty when nothing objected)."""
    reason = export_refusal(plan, report)
    if reason is None:
        return []
    if not force:
        raise ExportRefused(f"{reason}; not exported (force to export anyway)")
    return [f"exported by force although {reason}"]


def _fit_items(checker: _LegChecker, room: int) -> tuple[list[int], list[str]]:
    """Reduce within the checker's tolerance, loosening it when more than ``room`` waypoints
    result: jump up until the mission fits, then bisect (geometrically, to 2 %) back down."""
    asked = checker.tolerance
    kept = reduce_path(checker)
    if len(kept) - 1 <= room:
        return kept, []
    pts = checker.pts
    path_len = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
    lo = hi = asked
    fitted = kept
    while len(fitted) - 1 > room:
        if hi > path_len:
            raise UserError(
                f"max_items: the path needs {len(fitted) + 2} items even with a tolerance of "
                f"{hi:.0f} m (no-fly zones and terrain limit the legs); raise --max-items"
            )
        # on curved stretches the count goes as 1/sqrt(tolerance)
        lo, hi = hi, hi * min(max(((len(fitted) - 1) / room) ** 2, 1.5), 100.0)
        checker.tolerance = hi
        fitted = reduce_path(checker)
    while hi / lo > 1.02:
        checker.tolerance = mid = math.sqrt(lo * hi)
        trial = reduce_path(checker)
        if len(trial) - 1 <= room:
            hi, fitted = mid, trial
        else:
            lo = mid
    checker.tolerance = hi
    note = (
        f"tolerance loosened from {asked:g} m to {hi:.2f} m so that the waypoints fit "
        f"max_items ({len(kept) - 1} waypoints became {len(fitted) - 1})"
    )
    return fitted, [note]


def _end_items(end, lat, lon, goal, home_ground, checker) -> list[MissionItem]:
    """The end action's items; altitudes relative to home, ``home_ground`` metres above z = 0."""
    if end == "loiter":
        return [
            MissionItem(
                MAV_CMD_NAV_LOITER_UNLIM,
                MAV_FRAME_GLOBAL_RELATIVE_ALT,
                lat,
                lon,
                goal[2] - home_ground,
            )
        ]
    if end == "rtl":
        return [MissionItem(MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_FRAME_MISSION)]
    if end == "land":
        ground = float(checker._ground(goal[None, :])[0])
        return [
            MissionItem(
                MAV_CMD_NAV_LAND, MAV_FRAME_GLOBAL_RELATIVE_ALT, lat, lon, ground - home_ground
            )
        ]
    return []


def no_fly_fence(plan: PlanDocument, origin: Origin) -> list[FenceCircle]:
    mpu = plan.scenario.metres_per_unit
    frame = GeoFrame.for_scenario(origin, plan.scenario)
    fence = []
    for zone in plan.scenario.no_fly_zones:
        lat, lon = frame.to_geodetic(zone.x * mpu, zone.y * mpu)
        fence.append(FenceCircle(float(lat), float(lon), zone.radius * mpu))
    return fence


def _positive(name: str, value: float | None, default: float) -> float:
    if value is None:
        return default
    if not (math.isfinite(value) and value > 0):
        raise UserError(f"{name}: must be a positive number of metres, got {value}")
    return float(value)


def _finite(item: MissionItem) -> MissionItem:
    lat, lon, alt = float(item.lat), float(item.lon), float(item.alt)
    if not all(math.isfinite(v) for v in (lat, lon, alt)):
        raise UserError("plan: a waypoint has no finite position")
    if abs(lat) > 90:
        raise UserError(
            f"origin: the path reaches latitude {lat:.2f}, beyond ±90, about this origin"
        )
    lon = (lon + 180.0) % 360.0 - 180.0
    return MissionItem(item.command, item.frame, lat, lon, alt, item.params, item.autocontinue)
