"""A plan turned into a MAVLink mission: waypoint reduction and mission items (docs/design.md
section 9).

Pure logic, no pymavlink: :mod:`mission.mavlink` writes the files and talks to vehicles.

Waypoints.  The plan's clamped cubic B-spline (its ``control_points``) is resampled densely, in
metres, and reduced greedily: from each kept point the next one is the farthest dense sample whose
straight leg stays within ``tolerance_m`` (3D) of every dense sample in between, found by doubling
the reach and then bisecting.  Because the distance to a segment is convex, the deviation between
two dense samples exceeds the largest deviation at the samples by at most the spline's sagitta over
one sample spacing s, s^2 / (8 R) at turn radius R (s <= tolerance / 2 and s <= 12.5 m, and at
most 100 000 samples: 1.5 cm at R = 1 km over the 1100 km of the paper scenario).  The spacing
never grows with a coarse tolerance (``DENSE_SPACING_M``): a leg between neighbouring samples is
taken unchecked, and with ``--tolerance 1e7`` the paper plan used to be sampled at its start and
goal only, giving one leg 47 km deep through a no-fly zone, exported with a "max deviation" of
0 m.  A leg is also refused when it comes
nearer a no-fly zone than half the spline's own margin from it (half of ``min(margin, tolerance)``;
where the spline enters the zone, deeper than the spline does), or passes lower above the terrain
than ``uav.min_clearance`` plus half the spline's margin above it over that stretch (half of
``min(margin, tolerance)``; where the spline is lower, lower than the spline), or goes deeper into a
radar or artillery circle than the spline does (0 where the spline keeps out) by more than
``THREAT_DEPTH_SLACK`` of the tolerance (0.25 m at the default).  A leg used to be allowed to touch
a zone the spline skirts, and to cut into threat circles: on the valley plan (seed 1, seeded routes,
Aerosonde limits, as planned before the route stage's 5b7cf4f; kept as
``tests/validator/data/valley_seed1_hugging.json``) legs ran 1 mm to 9 cm outside a zone the spline
cleared by 1.44 m, and the JSBSim flight of the mission, off its legs by centimetres, entered it;
its mission also flew 626.5 m inside a radar circle the spline avoided.  The two rules cost that
plan two waypoints (18 became 20).

Legs as flown.  ArduPlane does not fly a leg straight in the local frame: its L1 guidance tracks
the line that is straight in the flat-earth north/east offsets from the previous waypoint
(:func:`mission.geo.autopilot_leg`), which bows off the local chord, by about
``L^2 tan(lat) / (8 R)`` on a leg running east or west.  So every rule above is read on that line:
the deviation from the spline against the line through ``BOW_POINTS`` points of it (plus what
those chords may miss of its parabola, the bow over 64), the zone and threat distances less the
bow's greatest reach, and the terrain along the bowed leg.  Judged straight, a corridor plan at
47 degrees (``tests/validator/data/corridor47_plan.json``) had one 194 km leg east past a 5 km
zone: its chord kept 310 m out, the autopilot's line, 807 m off it, entered the zone by 496 m
(flown in JSBSim).  Now it gets 9 waypoints, legs up to 34.6 km, whose ArduPlane lines stay
within 25.5 m of the chords and 328 m outside the zone.  PX4 (straight legs in an azimuthal
equidistant about home) is not modelled; its lines lie within 0.08 m of the chords on that plan.

Acceptance radii (param2 of each ``MAV_CMD_NAV_WAYPOINT``).  A fixed-wing autopilot takes the
next leg as soon as it is within the waypoint's acceptance radius, then turns under L1 guidance
onto the next leg: it cuts the corner, inside the angle of the two legs, by more the earlier it
switches, and swings out beyond the next leg, outside the corner, by more the later it does.
ArduPlane (``commands_logic.cpp``, ``verify_nav_wp``) takes an explicit param2 as it is; only for
param2 = 0 does it use ``WP_RADIUS``, scaled by EAS2TAS^2 with height, capped by L1 and scaled
down for turns under 90 degrees (``AP_L1_Control::turn_distance``).  So each waypoint gets its
own radius (:func:`acceptance_radii`): the default, unless

- a vehicle switching on its incoming leg at the radius, then flying the validator's L1 law
  within the bank limit at cruise speed, rolling in with a lag (:func:`turn_tracks`, a kinematic
  model calibrated against JSBSim), would come nearer a no-fly zone or the terrain than a leg
  may, inside the corner or outside it.  The inside is checked with the radius grown by EAS2TAS^2
  at the waypoint's height above MSL, a deliberate safety margin (what ArduPlane does to
  ``WP_RADIUS``, not to param2; 6.0 % at 600 m MSL), the outside with the radius as written; or
- the radius exceeds half of either adjacent leg: then a vehicle taking one waypoint would already
  be inside the next one's circle and skip it (both autopilots take the next leg at once).

Such a waypoint gets the largest whole metre (ArduPlane truncates param2 to whole metres and
takes at most 255: the asked radius is written that way too, with a note, :func:`written_radius`)
down to 1 m that satisfies both; the exporter's notes list every radius below the default, item
by item.  Where no radius keeps the turn as far off as a leg must (a zone on each side of the
corner), it gets the radius whose turn comes least close (the asked one unless a smaller one
does better), and a note says so and by how much.  The turn is modelled for the aircraft given
(``aircraft``, ``--aircraft``), or for every shipped profile, the smallest radius winning, when
none is given.  Not modelled: the vehicle off
its leg when it switches, wind, and a turn still under way when the next waypoint's circle is
reached (the half-leg cap keeps that rare).  Shrinking the radius was preferred to adding
waypoints: it keeps the legs (and the tolerance's proof above) as they are, and costs nothing
where no zone or hill is near.  Measured on the valley plan above (Aerosonde, origin 46.5, 7.9,
600): its 20 waypoints keep 50 m; flown in JSBSim the mission is flyable, passes 0.71 m outside
the zone, radar exposure 58.7 (the old 18-waypoint export with 50 m everywhere, flown by today's
validator: its track 0.043 m inside the zone, reported 0.03 m deep, not flyable).  There the legs'
margin is what keeps the flight out.  On a hand-made path 1.5 m round a zone
(``tests/mission/corner.py``, ``corner_plan``) the same waypoints with 50 m everywhere fly 0.24 m
into it, with the fitted radii (17-22 m, set there by the half-leg cap) 0.69 m outside.  Where
the turn model alone decides (``sharp_corner_plan``: a 70-degree corner, a 10 m zone inside it),
50 m flies 1.52 m into the zone and the fitted 25 m 3.74 m outside; with a 200 m zone outside the
turn as well, no radius keeps the model's full leg margin on both sides and the one coming least
close, 38 m, flies 1.82 m and 19.04 m outside the two (17 m, which the instant-bank model chose,
flew into the outer one).

Defaults.  The acceptance radius is 50 m (``DEFAULT_ACCEPTANCE_RADIUS_M``); the tolerance is half
of it, because a fixed-wing vehicle that may pass a waypoint anywhere within the acceptance radius
already spends that much of its error budget near each waypoint.

Items (seq 0 first):

0. home, **on the ground under the start**, ``MAV_FRAME_GLOBAL``, altitude
   ``origin.alt + terrain(start)`` (metres above MSL): where the vehicle is to be armed;
1. ``MAV_CMD_NAV_TAKEOFF`` at the start, to the start's height above that ground
   (``start z - terrain(start)``, relative to home), param1 the minimum climb pitch the aircraft
   holds at full throttle without losing speed (:func:`mission.takeoff.takeoff_pitch`);
2. ``MAV_CMD_NAV_WAYPOINT`` for every kept point after the start, altitude
   ``z - terrain(start)`` relative to home, its acceptance radius in param2; the last one is the
   goal;
3. the end action: ``loiter`` (``NAV_LOITER_UNLIM`` at the goal, radius 0 = the vehicle's default),
   ``rtl`` (``NAV_RETURN_TO_LAUNCH``), ``land`` (``NAV_LAND`` where a straight-in glide from the
   goal meets the ground) or ``none``; ``rtl`` and ``land`` are checked by :mod:`mission.endings`
   and refused, unless forced, where they would fly through a zone or into the ground.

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

Refusal.  :func:`export_refusal` says in one line why a plan should not be flown: its control
points break one of the paper's constraints on its samples, its flown spline enters a no-fly zone
or passes below the terrain clearance between samples (:mod:`planner.flown`) or leaves the
scenario's bounds, or the flyability report given with it says not flyable.  Each is
evaluated afresh from the control points: the document's own ``feasible``, ``constraints`` and
``flown_check`` are what it says of itself, and an edited document could say anything.  The
exporters refuse such a plan (:class:`ExportRefused`) unless forced, and a forced export notes
the reason.

No-fly zones become exclusion circles (``MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION``, radius in whole
metres), each as large as every autopilot's reading of it keeps inside the zone
(:func:`no_fly_fence`): far from home that is smaller than the zone, and a note says by how much.
When the reduced mission would exceed ``max_items``, the tolerance is loosened until it fits, and
``Mission.notes`` says so; it also notes an infeasible plan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import BSpline
from uavplan.mission import takeoff
from uavplan.mission.geo import (
    WGS84,
    GeoFrame,
    Origin,
    ardupilot_distance_m,
    autopilot_leg,
    haversine_m,
)
from uavplan.planner.errors import UserError
from uavplan.planner.path import SplineBasis, clamped_knots
from uavplan.planner.plandoc import PlanDocument
from uavplan.planner.problem import TERMS, PathProblem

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
MAX_DENSE_SAMPLES = 100_000
DENSE_SPACING_M = 12.5  # the widest the dense samples lie, whatever the tolerance (the default's)
PATH_MISMATCH_LIMIT_M = 1.0
MIN_TOLERANCE_M = 0.5
MIN_ACCEPTANCE_RADIUS_M = 1.0
MAX_ACCEPTANCE_RADIUS_M = 255.0  # ArduPlane: MIN(0xFF, param2)
ZONE_MARGIN_KEPT = 0.5  # of the spline's margin from a no-fly zone, by every leg and turn
# of the spline's margin above uav.min_clearance, by every leg and turn: legs at the clearance
# itself were flown 1 cm below it by the Aerosonde (the valley plan's mission, seed 1, after the
# route stage's warps), where the spline kept 4.3 m above it
TERRAIN_MARGIN_KEPT = 0.5
THREAT_DEPTH_SLACK = 0.01  # of the tolerance: how much deeper than the spline a leg may go
TURN_STEP_M = 2.0
TURN_HORIZON_L1 = 5.0
TURN_SLACK_M = 1e-3  # the turn model's integration noise
G = 9.80665
FENCE_BOUNDARY_POINTS = 720
LOITER_MARGIN = 0.1  # the loiter circle's radius over the aircraft's turn at its bank limit
FENCE_NOTE_M = 1.0  # a fence circle written this much smaller than its zone is noted
BOW_POINTS = 9  # where the autopilot's line is read along a leg (it bows as a parabola)
ROLL_LAG_S = 0.6  # the bank's first-order lag: see turn_tracks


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
    acceptance_radii_m: list[float] = field(default_factory=list)  # per waypoint after the start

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
    by_arc = plan.scenario.path.spacing == "arc"
    samples = basis.evaluate(ctrl[None], by_arc)[0][0]
    off = np.linalg.norm(samples - np.asarray(plan.path), axis=1).max() * mpu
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
    """Decides whether the leg between dense samples i and j is acceptable: the straight leg,
    moved by the bow of the line the autopilot flies between the two waypoints
    (:func:`mission.geo.autopilot_leg`, in ``frame``)."""

    def __init__(self, pts: np.ndarray, plan: PlanDocument, tolerance_m: float, frame: GeoFrame):
        self.pts = pts
        self.tolerance = tolerance_m
        self.frame = frame
        self.geodetic = frame.to_geodetic(pts[:, 0], pts[:, 1])
        self._bows: dict[tuple[int, int], np.ndarray] = {}
        sc = plan.scenario
        self.mpu = sc.metres_per_unit
        self.terrain = sc.terrain_map
        self.problem = PathProblem(sc)  # its per-leg terrain kernel walks every cell a leg crosses
        self.h_min = sc.uav.min_clearance * self.mpu
        self.clearance = pts[:, 2] - self._ground(pts)
        zones = np.array([(z.x, z.y, z.radius) for z in sc.no_fly_zones]).reshape(-1, 3) * self.mpu
        self.zone_centres = zones[:, :2]
        # the closest a leg (or a turn cut short, :func:`acceptance_radii`) may come to a zone's
        # centre: outside the zone by half the spline's own margin (half the tolerance where the
        # spline keeps farther off than the tolerance); where the spline itself enters the zone,
        # no deeper than it does
        closest = np.array([np.hypot(*(pts[:, :2] - c).T).min() for c in self.zone_centres])
        self.zone_radius = zones[:, 2]
        margin = closest - self.zone_radius
        keep = np.minimum(margin, tolerance_m) * ZONE_MARGIN_KEPT
        self.zone_floor = np.where(margin >= 0, self.zone_radius + keep, closest)
        # radar and artillery circles: a leg goes no deeper into one than the spline does (0 where
        # the spline keeps out) plus THREAT_DEPTH_SLACK of the tolerance: exposure is a cost, and
        # without slack the legs where the spline grazes a circle would have to be metres long
        threats = [(t.x, t.y, t.radius) for t in (*sc.radars, *sc.artillery)]
        threats = np.array(threats, dtype=float).reshape(-1, 3) * self.mpu
        self.threat_centres = threats[:, :2]
        near = np.array([np.hypot(*(pts[:, :2] - c).T).min() for c in self.threat_centres])
        slack = THREAT_DEPTH_SLACK * tolerance_m
        self.threat_floor = np.minimum(threats[:, 2], near) - slack if len(threats) else near

    def _ground(self, pts: np.ndarray) -> np.ndarray:
        return self.terrain.height(pts[:, 0] / self.mpu, pts[:, 1] / self.mpu) * self.mpu

    def bow(self, i: int, j: int) -> np.ndarray:
        """(BOW_POINTS, 2): the autopilot's line from sample i to j less the straight leg, at
        even fractions of it."""
        if (i, j) not in self._bows:
            self._bows[i, j] = self._bow(i, j)
        return self._bows[i, j]

    def _bow(self, i: int, j: int) -> np.ndarray:
        lat, lon = self.geodetic
        t = np.linspace(0.0, 1.0, BOW_POINTS)
        x, y = autopilot_leg(self.frame, (lat[i], lon[i]), (lat[j], lon[j]), t)
        a, b = self.pts[i, :2], self.pts[j, :2]
        return np.column_stack([x, y]) - (a + t[:, None] * (b - a))

    def flown(self, i: int, j: int) -> np.ndarray:
        """(BOW_POINTS, 3): the leg from sample i to j as the autopilot flies it, its height
        sloping evenly."""
        t = np.linspace(0.0, 1.0, BOW_POINTS)[:, None]
        line = self.pts[i] + t * (self.pts[j] - self.pts[i])
        line[:, :2] += self.bow(i, j)
        return line

    def deviation(self, i: int, j: int) -> float:
        """How far the leg flown strays from the spline's samples between i and j: their
        distance to the autopilot's line through its BOW_POINTS points, plus what those chords
        may miss of the line's parabola (its bow over (BOW_POINTS - 1)^2)."""
        inner = self.pts[i + 1 : j]
        if len(inner) == 0:
            return 0.0
        line = self.flown(i, j)
        near = np.min(
            [segment_distances(inner, a, b) for a, b in zip(line, line[1:], strict=False)], axis=0
        )
        sag = float(np.hypot(*self.bow(i, j).T).max()) / (BOW_POINTS - 1) ** 2
        return float(near.max()) + sag

    def ok(self, i: int, j: int) -> bool:
        if self.deviation(i, j) > self.tolerance:
            return False
        a, b = self.pts[i], self.pts[j]
        bow = self.bow(i, j)
        reach = float(np.hypot(*bow.T).max())
        for centres, floor in (
            (self.zone_centres, self.zone_floor),
            (self.threat_centres, self.threat_floor),
        ):
            near = segment_distances(centres, a[:2], b[:2]) - reach
            if len(floor) and (near < floor - 1e-6).any():
                return False
        s = np.linspace(0.0, 1.0, j - i + 1)
        leg = a + s[:, None] * (b - a)
        t = np.linspace(0.0, 1.0, BOW_POINTS)
        leg[:, 0] += np.interp(s, t, bow[:, 0])
        leg[:, 1] += np.interp(s, t, bow[:, 1])
        need = self.clearance_floor(self.clearance[i : j + 1].min())
        if (leg[:, 2] - self._ground(leg)).min() < need - 1e-6:
            return False
        return self._clear_between_samples(i, j, need)

    def _clear_between_samples(self, i: int, j: int, need: float) -> bool:
        """Whether the flown leg keeps ``need`` above every map cell it crosses, not only at the
        dense samples: a leg across a cell's corner between two samples used to pass unread
        (the generated ``ceiling-301`` at 0,30,1200, audited: 19.69 m above a cell for 1.8 m of
        a leg whose rule asked 21.05 m).  The planner's per-leg terrain kernel reads the leg's
        ``BOW_POINTS - 1`` pieces, lowered by what ``need`` asks over ``uav.min_clearance``."""
        line = self.flown(i, j)
        line[:, 2] -= need - self.h_min
        legs = np.stack([line[:-1], line[1:]], axis=1) / self.mpu
        still = np.zeros_like(legs)
        depth = self.problem.sampled_terms(legs, still, still)[:, TERMS.index("terrain")]
        return bool((depth * self.mpu <= 1e-6).all())

    def clearance_floor(self, low):
        """The least height above the terrain a leg or a cut turn may fly over a stretch where
        the spline keeps ``low``: ``uav.min_clearance`` plus ``TERRAIN_MARGIN_KEPT`` of the
        spline's margin above it (of the tolerance where the margin exceeds it); where the
        spline itself is lower than the clearance, no lower than the spline."""
        margin = np.asarray(low, dtype=float) - self.h_min
        keep = np.minimum(margin, self.tolerance) * TERRAIN_MARGIN_KEPT
        return np.where(margin >= 0, self.h_min + keep, low)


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


# -- acceptance radii: the turn cut short ---------------------------------------------------


@dataclass(frozen=True)
class TurnModel:
    """How an aircraft turns onto the next leg: its cruise speed, its L1 distance (ArduPlane's
    and the validator's ``damping * period * V / pi``) and its bank limit."""

    aircraft: str
    speed_mps: float
    l1_m: float
    bank_limit_rad: float
    roll_lag_s: float = 0.0

    @classmethod
    def of(cls, name: str) -> TurnModel:
        from uavplan.aircraft import load_profile

        profile = load_profile(name)
        v = float(profile["cruise_speed_mps"])
        gains = profile["gains"]
        l1 = gains["l1_damping"] * gains["l1_period_s"] * v / math.pi
        bank = math.radians(profile["bank_limit_deg"])
        return cls(name, v, float(l1), bank, ROLL_LAG_S)


def loiter_radius(aircraft: str | None) -> float:
    """The radius written for the loiter at the goal: the aircraft's turn at cruise speed and its
    bank limit, ``V^2 / (g tan(bank))``, plus ``LOITER_MARGIN``, in whole metres; the largest of
    the shipped profiles' with no aircraft named.  Written as 0 (the vehicle's default,
    ArduPlane's ``WP_LOITER_RAD`` of 60 m) it asked the c172x, which turns no tighter than
    441 m at 30 degrees of bank, for a circle it flies wider, over ground nobody checked: on the
    generated ``metres-302`` (audit) its 438 m circle passed 16.3 m above a ridge, under the
    plan's 50 m clearance."""
    radii = [m.speed_mps**2 / (G * math.tan(m.bank_limit_rad)) for m in turn_models(aircraft)]
    return float(math.ceil(max(radii) * (1 + LOITER_MARGIN)))


def turn_models(aircraft: str | None) -> list[TurnModel]:
    """The named aircraft's turn, or, when none is named, every shipped profile's."""
    from uavplan.aircraft import profile_names

    return [TurnModel.of(name) for name in ([aircraft] if aircraft else profile_names())]


def eas2tas_squared(alt_msl_m: np.ndarray) -> np.ndarray:
    """rho0 / rho in the ISA troposphere: ArduPlane scales WP_RADIUS (param2 = 0) by this; an
    explicit param2 it flies as written."""
    h = np.clip(np.asarray(alt_msl_m, dtype=float), -500.0, 11_000.0)
    return (1.0 - 2.25577e-5 * h) ** -4.2559


def turn_tracks(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, switch_m: np.ndarray, model: TurnModel
) -> tuple[np.ndarray, np.ndarray]:
    """The horizontal track (M, S, 2) of a vehicle that flies leg a-b (M corners, (M, 2) each),
    turns onto leg b-c ``switch_m`` (M,) before b, on the line, and then follows b-c under L1
    guidance (the validator's law: the target ``L1`` ahead of the nearest point of the line,
    lateral acceleration ``2 V^2 sin(eta) / L1`` within the bank limit), every ``TURN_STEP_M``
    for ``TURN_HORIZON_L1`` L1 distances and half a circle at the bank limit past the switch (a
    sharp corner overshoots by up to the turn radius); and the along-leg position (M, S) on b-c
    of each point.

    The bank follows the one the law asks for with a first-order lag of ``model.roll_lag_s``
    (``ROLL_LAG_S``, 0.6 s), wings level at the switch.  Taken at once (the model before), the
    bank turned the vehicle sooner than it flies: too cautious inside the corner and short of
    the overshoot outside it, so a radius shrunk for a zone inside could fly into one outside.
    Calibrated on a 70-degree corner (``tests/mission/corner.py``, ``sharp_corner_plan``) flown
    by the Aerosonde in JSBSim with 17, 30 and 50 m at every waypoint: overshoot outside the
    outgoing leg 55.1, 42.1 and 23.5 m flown; 42.4, 30.2 and 11.7 m with the bank at once;
    54.1, 41.9 and 23.3 m with a 0.5 s lag.  0.6 s is kept as a margin over that fit.  The same
    corner flown by the c172x at 17 and 50 m overshot 233.0 and 210.9 m, the model (0.5 s)
    294.7 and 263.7 m: conservative there."""
    u_in = _unit(b - a)
    u_out = _unit(c - b)
    s = np.minimum(switch_m, np.hypot(*(b - a).T))
    p = b - s[:, None] * u_in
    h = u_in.copy()
    v, l1 = model.speed_mps, model.l1_m
    dt = TURN_STEP_M / v
    lag = 1.0 - math.exp(-dt / model.roll_lag_s) if model.roll_lag_s > 0 else 1.0
    bank = np.zeros(len(a))  # wings level on the incoming leg
    a_max = G * math.tan(model.bank_limit_rad)
    turn_radius = v * v / a_max
    horizon = float(s.max(initial=0.0)) + TURN_HORIZON_L1 * l1 + math.pi * turn_radius
    steps = int(math.ceil(horizon / TURN_STEP_M))
    track = np.empty((len(a), steps + 1, 2))
    along = np.empty((len(a), steps + 1))
    for k in range(steps + 1):
        rel = p - b
        track[:, k], along[:, k] = p, np.einsum("ij,ij->i", rel, u_out)
        cross = u_out[:, 0] * rel[:, 1] - u_out[:, 1] * rel[:, 0]
        reach = along[:, k] + np.sqrt(np.maximum(l1 * l1 - cross * cross, 0.0))
        los = b + reach[:, None] * u_out - p
        eta = -np.arctan2(h[:, 0] * los[:, 1] - h[:, 1] * los[:, 0], np.einsum("ij,ij->i", h, los))
        eta = np.clip(eta, -math.pi / 2, math.pi / 2)
        wanted = np.clip(2 * v * v * np.sin(eta) / l1, -a_max, a_max)  # + right
        bank += lag * (np.arctan(wanted / G) - bank)
        turn = -G * np.tan(bank) / v * dt  # a right turn is clockwise
        cos, sin = np.cos(turn), np.sin(turn)
        h = np.column_stack([cos * h[:, 0] - sin * h[:, 1], sin * h[:, 0] + cos * h[:, 1]])
        p = p + h * (v * dt)
    return track, along


def _unit(d: np.ndarray) -> np.ndarray:
    return d / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)[:, None]


def turn_margins(
    checker: _LegChecker,
    kept: list[int],
    corners: np.ndarray,
    radii: np.ndarray,
    model: TurnModel,
    alt_msl_m: float,
) -> np.ndarray:
    """For each corner (indices into ``kept[1:-1]``'s waypoints, 1-based into ``kept``) flown with
    its acceptance radius ``radii``: the least margin (m) the cut turn keeps over what a leg must
    keep: the zone floor of each no-fly zone, and the terrain clearance of the stretch (the
    :meth:`_LegChecker.clearance_floor` of the spline's between the neighbouring waypoints).
    Returned as (M, 2): the no-fly margin, the terrain margin.  Negative: the turn comes closer
    than a leg may.  ``alt_msl_m`` is the origin's height above MSL."""
    b = checker.pts[np.asarray(kept)[corners]]
    # ArduPlane flies param2 as written; grown by EAS2TAS^2 (what it does to WP_RADIUS only) it
    # is a margin on the inside of the corner: both switches are flown, the worse one counts
    grown = radii * eas2tas_squared(alt_msl_m + b[:, 2])
    return np.minimum(
        _turn_margins(checker, kept, corners, grown, model),
        _turn_margins(checker, kept, corners, np.asarray(radii, dtype=float), model),
    )


def _turn_margins(checker, kept, corners, switch, model) -> np.ndarray:
    pts, idx = checker.pts, np.asarray(kept)
    ia, ib, ic = idx[corners - 1], idx[corners], idx[corners + 1]
    a, b, c = pts[ia], pts[ib], pts[ic]
    track, along = turn_tracks(a[:, :2], b[:, :2], c[:, :2], switch, model)
    len_out = np.hypot(*(c - b)[:, :2].T)
    past = along > len_out[:, None]  # beyond c the next turn's model takes over
    margin = np.full(len(corners), np.inf)
    for centre, floor in zip(checker.zone_centres, checker.zone_floor, strict=True):
        gap = np.hypot(track[..., 0] - centre[0], track[..., 1] - centre[1]) - floor
        margin = np.minimum(margin, np.where(past, np.inf, gap).min(axis=1))
    f = np.clip(along / np.maximum(len_out, 1e-9)[:, None], 0.0, 1.0)
    z = b[:, 2, None] + f * (c[:, 2] - b[:, 2])[:, None]  # the altitude the autopilot wants
    ground = checker._ground(np.column_stack([track.reshape(-1, 2), np.zeros(track[..., 0].size)]))
    clearance = z - ground.reshape(z.shape)
    low = np.array([checker.clearance[i : j + 1].min() for i, j in zip(ia, ic, strict=True)])
    need = checker.clearance_floor(low)
    return np.stack([margin, np.where(past, np.inf, clearance - need[:, None]).min(axis=1)], 1)


def acceptance_radii(
    checker: _LegChecker,
    kept: list[int],
    default: float,
    models: list[TurnModel],
    alt_msl_m: float,
) -> tuple[np.ndarray, list[str]]:
    """The acceptance radius of each waypoint after the start (``kept[1:]``) and what to note.

    A waypoint keeps ``default`` unless

    - its circle would overlap a neighbour's: no radius exceeds half of either adjacent leg
      (horizontal), so a vehicle that takes one waypoint is never already inside the next one's
      circle and skips it (ArduPlane and the validator would both take the next leg at once);
    - a vehicle that turns for the next leg at it (and, as a margin inside the corner, at it
      grown by EAS2TAS^2, which ArduPlane applies to WP_RADIUS only) would, on its L1 turn
      (:func:`turn_tracks`, for each of ``models``), come closer to a no-fly zone or the terrain
      than a leg may (:func:`turn_margins`).

    Then it gets the largest whole metre, on a ladder down to 1 m, that satisfies both (ArduPlane
    keeps param2 as whole metres; 0 would mean its WP_RADIUS).  The goal's radius is only capped
    by its leg: no turn follows it."""
    n = len(kept) - 1
    radii = np.full(n, float(default))
    if n == 0 or default <= MIN_ACCEPTANCE_RADIUS_M:
        return radii, []
    xy = checker.pts[np.asarray(kept), :2]
    legs = np.hypot(*np.diff(xy, axis=0).T)  # legs[j - 1] ends at waypoint j
    half = np.minimum(legs, np.r_[legs[1:], np.inf]) / 2
    cap = np.maximum(np.floor(half), MIN_ACCEPTANCE_RADIUS_M)
    capped = cap < default
    radii[capped] = cap[capped]
    corners = np.arange(1, n)

    def margins(which, r):  # (M, 2): no-fly, terrain; the worst of the models
        return np.min([turn_margins(checker, kept, which, r, m, alt_msl_m) for m in models], 0)

    first = margins(corners, radii[corners - 1]) if len(corners) else np.zeros((0, 2))
    bad = corners[first.min(axis=1) < -TURN_SLACK_M]
    cause = np.where(first[bad - 1, 0] <= first[bad - 1, 1], "no-fly zone", "terrain")
    ladder = np.unique(np.floor(np.geomspace(MIN_ACCEPTANCE_RADIUS_M, default, 16)))[::-1]
    # with no radius clear, the one whose turn comes least close; the asked one unless beaten
    best = first.min(axis=1)[bad - 1]
    chosen = radii[bad - 1].copy()
    undecided = np.ones(len(bad), bool)
    failed = radii[bad - 1].copy()  # the least radius known to cut too close
    for r in ladder:
        rows = np.flatnonzero(undecided & (r < radii[bad - 1]))
        if not len(rows):
            continue
        m = margins(bad[rows], np.full(len(rows), r)).min(axis=1)
        better = m > best[rows]
        chosen[rows[better]], best[rows[better]] = r, m[better]
        ok = m >= -TURN_SLACK_M
        undecided[rows[ok]] = False
        failed[rows[~ok]] = r
    # between the rung that keeps clear and the one above it that did not: whole metres, bisected
    lo, hi = chosen.copy(), failed
    while True:
        rows = np.flatnonzero(~undecided & (hi - lo > 1))
        if not len(rows):
            break
        mid = np.floor((lo[rows] + hi[rows]) / 2)
        ok = margins(bad[rows], mid).min(axis=1) >= -TURN_SLACK_M
        lo[rows[ok]], hi[rows[~ok]] = mid[ok], mid[~ok]
    chosen[~undecided] = lo[~undecided]
    radii[bad - 1] = chosen
    notes = []
    short = np.flatnonzero(capped & ~np.isin(np.arange(1, n + 1), bad))
    if len(short):
        listed = ", ".join(f"item {j + 2}: {radii[j]:g} m" for j in short)
        notes.append(
            f"acceptance radius below {default:g} m at {len(short)} of {n} waypoints, half the "
            f"shorter adjacent leg, so that no waypoint is skipped: {listed}"
        )
    if len(bad):
        who = " and ".join(f"{m.aircraft}'s" for m in models) + " L1 turn" + "s" * (len(models) > 1)
        listed = ", ".join(
            f"item {k + 1}: {radii[k - 1]:g} m ({why})" for k, why in zip(bad, cause, strict=True)
        )
        notes.append(
            f"acceptance radius below {default:g} m at {len(bad)} of {n} waypoints, where "
            f"turning early ({who}) would cut towards a no-fly zone or the terrain: "
            f"{listed}"
        )
    if undecided.any():
        left = zip(bad[undecided], best[undecided], strict=True)
        worst = ", ".join(f"item {k + 1}: {radii[k - 1]:g} m ({-m:.2f} m)" for k, m in left)
        notes.append(
            "no acceptance radius keeps the turn as far from a no-fly zone or the terrain as a "
            "leg must; kept the radius whose turn comes least close (the asked one unless a "
            f"smaller one does better), and how much closer than a leg it comes: {worst}"
        )
    return radii, notes


# -- the mission ----------------------------------------------------------------------------


def build_mission(
    plan: PlanDocument,
    origin: Origin,
    *,
    tolerance_m: float | None = None,
    acceptance_radius_m: float | None = None,
    max_items: int = DEFAULT_MAX_ITEMS,
    end: str = "loiter",
    aircraft: str | None = None,
    force: bool = False,
) -> Mission:
    """The mission of ``plan`` about ``origin``; ``aircraft`` is whose turn the acceptance radii
    are fitted to (every shipped profile's when None); raises UserError for bad options, and
    :class:`ExportRefused` for an end action that should not be flown (:mod:`mission.endings`)
    unless ``force``."""
    asked = _positive("acceptance_radius", acceptance_radius_m, DEFAULT_ACCEPTANCE_RADIUS_M)
    acceptance, asked_note = written_radius(asked)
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

    pts = spline_points_m(plan, min(tolerance / 2, DENSE_SPACING_M))
    frame = GeoFrame.for_scenario(origin, plan.scenario)
    checker = _LegChecker(pts, plan, tolerance, frame)
    kept, notes = _fit_items(checker, max_items - fixed)
    notes = asked_note + notes
    radii, radius_notes = acceptance_radii(
        checker, kept, acceptance, turn_models(aircraft), origin.alt
    )
    notes += radius_notes
    lat, lon = checker.geodetic
    ground = float(checker._ground(pts[:1])[0])  # home: the ground under the start
    items = [
        MissionItem(MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL, lat[0], lon[0], origin.alt + ground),
        MissionItem(
            MAV_CMD_NAV_TAKEOFF,
            MAV_FRAME_GLOBAL_RELATIVE_ALT,
            lat[0],
            lon[0],
            pts[0, 2] - ground,
            (
                takeoff.takeoff_pitch(aircraft, origin.alt + ground, origin.alt + pts[0, 2]),
                0.0,
                0.0,
                0.0,
            ),
        ),
    ]
    items += [
        MissionItem(
            MAV_CMD_NAV_WAYPOINT,
            MAV_FRAME_GLOBAL_RELATIVE_ALT,
            lat[k],
            lon[k],
            pts[k, 2] - ground,
            (0.0, float(r), 0.0, 0.0),
        )
        for k, r in zip(kept[1:], radii, strict=True)
    ]
    ending = _end_items(end, pts, checker, plan.scenario, ground, origin, aircraft)
    if ending.refusal and not force:
        raise ExportRefused(f"{ending.refusal}; not exported (force to export anyway)")
    if ending.refusal:
        notes.append(f"exported by force although {ending.refusal}")
    notes += ending.notes
    items += ending.items
    notes += takeoff.climb_out_notes(
        checker, pts, pts[kept[1]], plan.scenario, aircraft, frame, ground, origin.alt
    )
    fence, fence_notes = no_fly_fence(plan, origin)
    return Mission(
        items=[_finite(item) for item in items],
        fence=fence,
        waypoints=len(kept) - 1,
        tolerance_m=checker.tolerance,
        acceptance_radius_m=acceptance,
        acceptance_radii_m=[float(r) for r in radii],
        max_deviation_m=max_deviation_m(checker, kept),
        notes=notes + fence_notes,
    )


def written_radius(asked: float) -> tuple[float, list[str]]:
    """The acceptance radius ArduPlane flies for ``asked`` metres, and a note when they differ: it
    keeps param2 as whole metres (truncated) and takes at most 255 (``MIN(0xFF, acp)``); at least
    ``MIN_ACCEPTANCE_RADIUS_M``, as 0 would mean its WP_RADIUS.  The file gets what is flown, so
    the validator flies what the vehicle does."""
    r = float(min(max(math.floor(asked), MIN_ACCEPTANCE_RADIUS_M), MAX_ACCEPTANCE_RADIUS_M))
    if r == asked:
        return r, []
    why = (
        f"caps param2 at {MAX_ACCEPTANCE_RADIUS_M:g} m"
        if asked > MAX_ACCEPTANCE_RADIUS_M
        else f"flies param2 in whole metres, truncated (at least {MIN_ACCEPTANCE_RADIUS_M:g} m)"
    )
    return r, [f"acceptance radius {asked:g} m written as {r:g} m: ArduPlane {why}"]


def export_refusal(plan: PlanDocument, report: dict | None = None) -> str | None:
    """Why ``plan`` (with its flyability ``report``, when given) should not be flown, in one line;
    None when nothing speaks against it."""
    for reason in (constraint_refusal(plan), flown_refusal(plan), bounds_refusal(plan)):
        if reason:
            return reason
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


def constraint_refusal(plan: PlanDocument) -> str | None:
    """The paper's constraints the plan's control points break, evaluated afresh by the model
    (the document's own ``feasible``, ``violation`` and ``constraints`` are not trusted: an
    edited document that calls a weave feasible is still refused), in one line; None when none
    is broken."""
    from uavplan.planner.problem import CONSTRAINT_TERMS, TERMS, PathProblem

    problem = PathProblem(plan.scenario)
    ctrl = np.asarray(plan.control_points, dtype=float)[None]
    if ctrl.shape[1] != problem.n_free + 2:
        raise UserError(
            f"control_points: the plan has {ctrl.shape[1]}, its scenario asks for "
            f"{problem.n_free + 2} (path.control_points plus start and goal)"
        )
    terms = dict(zip(TERMS, problem.control_point_terms(ctrl)[0], strict=True))
    broken = [k for k in CONSTRAINT_TERMS if terms[k] > 0]
    if not broken:
        return None
    violation = sum(terms[k] for k in CONSTRAINT_TERMS)
    said = "; the document says feasible" if plan.feasible else ""
    return f"plan: infeasible (violation {violation:.3g}: {', '.join(broken)}{said})"


def flown_refusal(plan: PlanDocument) -> str | None:
    """The flown spline's breaches of no-fly or terrain, by a fresh dense check
    (:mod:`planner.flown`; the document's own ``flown_check`` is not trusted), in one line;
    None when it keeps clear."""
    from uavplan.planner.flown import (  # the cost kernel: only where it is needed
        breaches,
        check_plan,
    )

    check = check_plan(plan)
    broken = breaches(check, plan.scenario.metres_per_unit, plan.scenario.unit)
    if not broken:
        return None
    return f"plan: its flown spline {' and '.join(broken)} between samples (raise path.samples)"


def bounds_refusal(plan: PlanDocument) -> str | None:
    """Where the flown spline leaves the scenario's bounds (the box the planner searches, whose
    top is the ceiling) by more than ``planner.flown.TOLERANCE_M``, in one line; None when it
    stays inside.  A planned path cannot (the B-spline lies in the hull of control points
    clipped to the bounds); a hand-laid or edited one can."""
    from uavplan.planner.flown import TOLERANCE_M

    sc = plan.scenario
    mpu = sc.metres_per_unit
    pts = spline_points_m(plan, BOUNDS_SPACING_M) / mpu
    out = bounds_excursion(pts, sc.bounds)
    k, axis = np.unravel_index(int(np.argmax(out)), out.shape)
    if out[k, axis] * mpu <= TOLERANCE_M:
        return None
    name = "xyz"[axis]
    x, y, z = pts[k]
    return (
        f"plan: its flown spline leaves the scenario's bounds by {out[k, axis]:.3g} {sc.unit} in "
        f"{name} at ({x:.6g}, {y:.6g}, z {z:.4g}) (bounds.{name} {list(getattr(sc.bounds, name))})"
    )


def bounds_excursion(points: np.ndarray, bounds) -> np.ndarray:
    """(n, 3): how far each of ``points`` (n, 3) lies outside ``bounds`` on each axis (0
    inside), in the points' unit."""
    box = np.array([bounds.x, bounds.y, bounds.z], dtype=float)
    return np.maximum(np.maximum(box[:, 0] - points, points - box[:, 1]), 0.0)


BOUNDS_SPACING_M = 5.0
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


def _end_items(end, pts, checker, scenario, home_ground, origin, aircraft=None):
    """The end action's items (altitudes relative to home, ``home_ground`` metres above z = 0),
    notes and refusal, as :class:`mission.endings.Ending`."""
    from uavplan.mission import endings

    frame = GeoFrame.for_scenario(origin, scenario)
    mpu = scenario.metres_per_unit
    lat, lon = (float(v) for v in frame.to_geodetic(pts[-1, 0], pts[-1, 1]))
    if end == "loiter":
        radius = loiter_radius(aircraft)
        ending = endings.loiter(pts, checker, scenario, mpu, radius)
        alt = pts[-1, 2] - home_ground
        params = (0.0, 0.0, radius, 0.0)  # param3: the radius, clockwise
        ending.items = [
            MissionItem(
                MAV_CMD_NAV_LOITER_UNLIM, MAV_FRAME_GLOBAL_RELATIVE_ALT, lat, lon, alt, params
            )
        ]
        return ending
    if end == "rtl":
        ending = endings.return_home(pts, checker, scenario, mpu, home_ground)
        ending.items = [MissionItem(MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_FRAME_MISSION)]
        return ending
    if end == "land":
        touch, ending = endings.landing(pts, checker, scenario, mpu)
        if touch is None:  # no approach at all: under the goal, written only when forced
            touch = np.r_[pts[-1, :2], float(checker._ground(pts[-1:])[0])]
        lat, lon = (float(v) for v in frame.to_geodetic(touch[0], touch[1]))
        ending.items = [
            MissionItem(
                MAV_CMD_NAV_LAND, MAV_FRAME_GLOBAL_RELATIVE_ALT, lat, lon, touch[2] - home_ground
            )
        ]
        return ending
    return endings.Ending()


def no_fly_fence(plan: PlanDocument, origin: Origin) -> tuple[list[FenceCircle], list]:
    """The no-fly zones as exclusion circles, each written as the largest whole-metre radius
    that every reading of the circle keeps inside its zone, and a note naming those written
    smaller than their zone by more than ``FENCE_NOTE_M``.  An autopilot does not measure a
    circle as the local frame draws it: ArduPilot takes the distance from the vehicle to the
    centre on its flat-earth approximation (:func:`mission.geo.ardupilot_distance_m`), PX4 on a
    sphere, QGroundControl on the ellipsoid.  So the radius is the least distance from the
    centre to the zone's boundary (``FENCE_BOUNDARY_POINTS`` points) in each reading.  Written as
    the zone's radius, the dense-1 plan's zone 4 (34 770 m) at 47,8,400 reached 69 m past the zone
    as ArduPilot reads it, and the legs, 20.4 m outside the zone, were 36.7 m inside the circle:
    a fence breach on a legal mission.  Written 34 661 m, they are 70.9 m outside it."""
    mpu = plan.scenario.metres_per_unit
    frame = GeoFrame.for_scenario(origin, plan.scenario)
    angle = np.linspace(0.0, 2 * np.pi, FENCE_BOUNDARY_POINTS, endpoint=False)
    fence, shrunk = [], []
    for k, zone in enumerate(plan.scenario.no_fly_zones):
        cx, cy, radius = zone.x * mpu, zone.y * mpu, zone.radius * mpu
        lat, lon = frame.to_geodetic(cx, cy)
        b_lat, b_lon = frame.to_geodetic(cx + radius * np.cos(angle), cy + radius * np.sin(angle))
        readings = (
            ardupilot_distance_m((lat, lon), b_lat, b_lon).min(),
            haversine_m((lat, lon), b_lat, b_lon).min(),
            np.min(WGS84.inv(np.full(len(angle), lon), np.full(len(angle), lat), b_lon, b_lat)[2]),
        )
        written = float(math.floor(min(radius, *readings)))
        fence.append(FenceCircle(float(lat), float(lon), written))
        if radius - written > FENCE_NOTE_M:
            shrunk.append((1 - written / radius, k, written, radius))
    if not shrunk:
        return fence, []
    share, k, written, radius = max(shrunk)
    return fence, [
        "fence: exclusion circles written smaller than their zones, so that no autopilot's "
        "reading of a circle reaches outside the zone (ArduPilot's flat-earth distance, PX4's "
        f"sphere, the ellipsoid): {len(shrunk)} of "
        f"{len(fence)}, by up to {100 * share:.1f} % (no_fly_zones[{k}]: {written:.0f} m for "
        f"{radius:.0f} m)"
    ]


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
