"""The flown curve checked densely: the plan document's ``flown_check``.

The paper's model judges a path on the polyline through its ``samples`` points (cost and
violation, :mod:`planner.problem`), while the exporter and the validator fly the B-spline its
control points define.  Between two samples the spline may swing wide of the chord: with few
samples it can enter a no-fly zone or dip below the terrain clearance the polyline clears.
This check, run once per plan (never in the optimizer's hot path), samples the spline densely
and measures on that dense polyline, with the same kernel and terms as the model:

- ``no_fly``: the deepest intrusion into any no-fly zone (radius minus the horizontal distance
  from the zone's centre to the nearest dense leg), 0 when the curve stays out;
- ``terrain``: the worst depth below ``terrain + uav.min_clearance`` over every cell a dense leg
  crosses (the kernel's per-leg terrain term, so it is 0 exactly when the legs clear);
- ``exposure``: the length flown inside radar and inside artillery circles;
- ``max_deviation``: the largest horizontal distance from the dense curve to the sample
  polyline, i.e. how far the flown path strays from the judged one;
- ``samples``: the number of dense points; ``no_fly_at`` / ``terrain_at``: the worst point
  ``[x, y, z]`` (null when not broken) and ``no_fly_zone`` the index of the zone entered.

Density.  The dense grid is uniform in the spline parameter with ``max(10 * samples, legs + 1)``
points, ``legs`` chosen so that no leg is longer than one terrain cell: the speed ``|dr/du|`` of
a B-spline is bounded by its largest derivative control point (convex hull), so ``legs = ceil(
max |Q| / cell)`` does it.  The grid is capped at :data:`MAX_DENSE` points (a coarser grid then:
the report says how many were used).  A dense leg of length at most one cell deviates from the
spline by at most its sagitta, ``cell^2 / (8 R)`` at turn radius ``R``.

A breach smaller than :data:`TOLERANCE_M` metres is not a breach: an optimised path rests on
its constraints' boundaries, and a few centimetres of rounding between samples is not an
intrusion a vehicle could notice.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import BSpline
from uavplan.planner.path import SplineBasis, clamped_knots
from uavplan.planner.problem import SLOPE, TERMS, PathProblem
from uavplan.planner.violations import worst_point_on_leg

DENSE_FACTOR = 10
MAX_DENSE = 100_000
TOLERANCE_M = 0.01
# the shape's breaches: curvature more than 1 % above the limit (a radius 1 % short), a climb
# more than 0.1 degree steeper; below them the optimum's rest on its limits (a climb chord at
# exactly 5 degrees whose tangent reaches 5.05) is no breach a vehicle could tell
CURVATURE_SLACK = 0.01
CLIMB_SLACK_DEG = 0.1


def dense_count(problem: PathProblem, ctrl: np.ndarray) -> int:
    """Dense points so that every leg is at most one terrain cell and there are at least
    ``DENSE_FACTOR`` times the samples, capped at ``MAX_DENSE``."""
    n_ctrl = len(ctrl)
    degree = min(3, n_ctrl - 1)
    knots = clamped_knots(n_ctrl, degree)
    span = knots[degree + 1 : n_ctrl + degree] - knots[1:n_ctrl]
    speed = degree * np.linalg.norm(np.diff(ctrl, axis=0), axis=1) / span
    legs = float(speed.max(initial=0.0)) / problem.terrain.cell
    wanted = math.ceil(legs) + 1 if math.isfinite(legs) else MAX_DENSE  # a point at 1e300
    return int(min(max(DENSE_FACTOR * problem.basis.samples, wanted), MAX_DENSE))


def flown_check(problem: PathProblem, ctrl) -> dict:
    """The dense check of the spline of control points ``ctrl`` (n_ctrl, 3), start and goal
    included, against ``problem``'s scenario; the plan document's ``flown_check``."""
    ctrl = np.asarray(ctrl, dtype=float)
    n = dense_count(problem, ctrl)
    dense = SplineBasis.build(len(ctrl), n).values @ ctrl
    samples = problem.samples_of(ctrl)
    no_fly, no_fly_at, zone = _no_fly_depth(problem.no_fly_circles, dense)
    terrain, terrain_at = _terrain_depth(problem, dense)
    curvature, curvature_at, climb, climb_at = _shape_excess(problem, ctrl, n)
    return {
        "no_fly": no_fly,
        "no_fly_at": no_fly_at,
        "no_fly_zone": zone,
        "terrain": terrain,
        "terrain_at": terrain_at,
        "curvature": curvature,
        "curvature_at": curvature_at,
        "climb": climb,
        "climb_at": climb_at,
        "exposure": problem.exposure(dense),
        "max_deviation": max_deviation(dense[:, :2], samples[:, :2], along=_share(problem, dense)),
        "samples": n,
    }


def _share(problem: PathProblem, dense: np.ndarray) -> np.ndarray | None:
    """Where the samples are even by arc length, each dense point's share of the length."""
    if problem.scenario.path.spacing != "arc":
        return None
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    return arc / arc[-1] if arc[-1] > 0 else np.linspace(0.0, 1.0, len(dense))


def check_plan(plan) -> dict:
    """``flown_check`` of a plan document (a :class:`planner.plandoc.PlanDocument`)."""
    return flown_check(PathProblem(plan.scenario), plan.control_points)


def breaches(check: dict, metres_per_unit: float, unit: str) -> list[str]:
    """The hard constraints the flown curve breaks, one phrase each (empty when none), e.g.
    ``"enters no_fly_zones[0] by 0.92 km at (150.3, 41.2)"``."""
    tol = TOLERANCE_M / metres_per_unit
    out = []
    if check["no_fly"] > tol:
        x, y = check["no_fly_at"][:2]
        out.append(
            f"enters no_fly_zones[{check['no_fly_zone']}] by {check['no_fly']:.3g} {unit} "
            f"at ({x:.6g}, {y:.6g})"
        )
    if check["terrain"] > tol:
        x, y, z = check["terrain_at"]
        out.append(
            f"passes {check['terrain']:.3g} {unit} below the terrain clearance at "
            f"({x:.6g}, {y:.6g}, z {z:.4g})"
        )
    if check.get("curvature", 0.0) > CURVATURE_SLACK:
        x, y = check["curvature_at"][:2]
        excess = check["curvature"]
        how = f"{100 * excess:.3g} %" if excess < 1 else f"{1 + excess:.3g} times"
        out.append(f"bends {how} tighter than uav.max_curvature allows at ({x:.6g}, {y:.6g})")
    if check.get("climb", 0.0) > CLIMB_SLACK_DEG:
        x, y, z = check["climb_at"]
        out.append(
            f"climbs or dives {check['climb']:.3g} degrees steeper than uav.max_climb_deg at "
            f"({x:.6g}, {y:.6g}, z {z:.4g})"
        )
    return out


def _shape_excess(problem: PathProblem, ctrl: np.ndarray, n: int):
    """The worst excess of the spline's curvature over ``uav.max_curvature`` (a fraction of
    the limit) and of its climb or dive angle over ``uav.max_climb_deg`` (degrees), each with
    its point (None where the limit holds), read from the analytic derivatives at ``n``
    uniform parameters and at every knot: a cubic's curvature can peak at a knot between two
    samples (on a generated maze, 5.4 % above the limit at u = 7/12, with every sample within
    it); and from the model's search of each span's highest curvature and steepest slope
    (``PathProblem.span_peaks``), which finds the spike of a near cusp however narrow."""
    degree = min(3, len(ctrl) - 1)
    knots = clamped_knots(len(ctrl), degree)
    u = np.union1d(np.linspace(0.0, 1.0, n), knots)
    spline = BSpline(knots, ctrl, degree)
    d1 = spline.derivative(1)(u)
    d2 = spline.derivative(2)(u) if degree >= 2 else np.zeros_like(d1)
    speed = np.linalg.norm(d1, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        bend = np.where(speed > 0, np.linalg.norm(np.cross(d1, d2), axis=1) / speed**3, 0.0)
        angle = np.degrees(np.arctan2(np.abs(d1[:, 2]), np.hypot(d1[:, 0], d1[:, 1])))
    uav = problem.scenario.uav
    over = bend / uav.max_curvature - 1.0
    steep = angle - uav.max_climb_deg
    read = [(u, over, steep)]
    if len(ctrl) == problem.n_free + 2:  # the model's search: a cusp's spike can be narrower
        peaks, at = problem.span_peaks(ctrl)  # than the dense grid
        slopes, at_slope = problem.span_peaks(ctrl, kind=SLOPE)
        none = np.full(len(at), -np.inf)
        read.append((at, peaks / uav.max_curvature - 1.0, none))
        read.append((at_slope, none, np.degrees(np.arctan(slopes)) - uav.max_climb_deg))
    u, over, steep = (np.concatenate(parts) for parts in zip(*read, strict=True))
    out = []
    for excess in (over, steep):
        k = int(np.argmax(excess))
        worst = float(excess[k])
        out += [worst, spline(u[k]).tolist()] if worst > 0 else [0.0, None]
    return tuple(out)


def _no_fly_depth(zones: np.ndarray, dense: np.ndarray):
    """Deepest intrusion of the dense legs into any zone, its point and the zone's index."""
    if len(zones) == 0:
        return 0.0, None, None
    a, s = dense[:-1, :2], np.diff(dense[:, :2], axis=0)
    q = (s * s).sum(1)
    rel = zones[None, :, :2] - a[:, None]  # (legs, zones, 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(q[:, None] > 0, (rel * s[:, None]).sum(-1) / q[:, None], 0.0)
    t = np.clip(t, 0.0, 1.0)
    depth = zones[None, :, 2] - np.linalg.norm(rel - t[..., None] * s[:, None], axis=-1)
    leg, k = np.unravel_index(int(np.argmax(depth)), depth.shape)
    worst = float(depth[leg, k])
    if not worst > 0:
        return 0.0, None, None
    point = dense[leg] + t[leg, k] * (dense[leg + 1] - dense[leg])
    return worst, point.tolist(), int(k)


def _terrain_depth(problem: PathProblem, dense: np.ndarray):
    """Worst depth of the dense legs below the clearance (the kernel's terrain term of each leg
    as a path of its own) and its point."""
    legs = np.stack([dense[:-1], dense[1:]], axis=1)
    still = np.zeros_like(legs)  # no speed: no curvature on a lone leg
    depth = problem.sampled_terms(legs, still, still)[:, TERMS.index("terrain")]
    leg = int(np.argmax(depth))
    if not depth[leg] > 0:
        return 0.0, None
    point = worst_point_on_leg(problem, "terrain", dense[leg], dense[leg + 1])
    return float(depth[leg]), point.tolist()


def max_deviation(
    curve: np.ndarray, polyline: np.ndarray, window: int = 3, along: np.ndarray | None = None
) -> float:
    """Largest horizontal distance from the points ``curve`` (M, 2) to their own stretch of
    the polyline (S, 2), whose points are even in ``along`` (M,), the share of the way each
    point of ``curve`` is at (by default its share of the parameter, both being uniform in it):
    each point is measured to the segment whose share holds it and to ``window`` segments
    either side.

    The distance to the whole polyline cost M x S pairs: 19 s of a 24 s plan with
    ``path.samples`` 5000.  It differs only where another stretch of the path comes nearer
    than the point's own, which is no measure of how far the flown path strays from the
    judged one there."""
    segments = len(polyline) - 1
    if segments < 1:
        return 0.0
    along = np.linspace(0.0, 1.0, len(curve)) if along is None else along
    own = np.minimum((along * segments).astype(int), segments - 1)
    k = np.clip(own[:, None] + np.arange(-window, window + 1), 0, segments - 1)  # (M, 2w + 1)
    a, s = polyline[:-1][k], np.diff(polyline, axis=0)[k]
    rel = curve[:, None] - a
    q = (s * s).sum(-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.clip(np.where(q > 0, (rel * s).sum(-1) / q, 0.0), 0.0, 1.0)
    d2 = ((rel - t[..., None] * s) ** 2).sum(-1).min(axis=1)
    return float(np.sqrt(d2.max()))
