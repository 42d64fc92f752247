"""The UAV path-planning problem of the paper's section 2: decode, cost and constraints.

The optimizers see only :class:`PathProblem`'s ``lower``, ``upper``, ``evaluate(X) -> (cost,
violation)`` and ``sample(n, rng)``; nothing in ``planner.optimizers`` imports this module.

Decision vector: ``control_points`` free points laid out ``[x1, y1, z1, x2, y2, z2, ...]`` within
the scenario bounds.  Decoding sorts the free points by their projection on the start-goal
direction before they enter the spline.  The paper does not say whether it orders them; sorting
removes the permutation symmetry (the same polygon in another order is a looping path) so that
every individual decodes to a forward path.  :meth:`PathProblem.canonical` writes that order back
into the vectors (the sampler returns canonical vectors, and GBSO-CR canonicalises every new
idea); it changes no cost, only the layout, so that variable k is "the k-th waypoint along the
route" in every individual and the per-variable operators of BSO exchange like with like.
Without it the stored order stays the random order of the initial draw, and the donor of
variable k mixes coordinates of unrelated waypoints.

Cost ``f = C_radar + C_artillery + C_length`` (equations 2-5) and violation
``lambda = G_terrain + G_curvature + G_climb + G_no_fly`` (equations 6-8 plus the no-fly
intrusion).  The paper's index ``i`` runs over the *segments* of the path; ours are the
``samples - 1`` legs between consecutive samples, spread evenly along the curve by arc length
(``path.spacing``, :mod:`planner.path`: so that every segment is as long as every other and a
path cannot make a threat cheaper by racing through it on few long legs), and each sum below is
over those legs, except curvature, which is a property of the curve at each sample:

- radar/artillery: ``w * sqrt(R^2 - d^2)`` for each leg and each threat with ``d <= R``, ``d``
  the horizontal distance from the threat's centre to the nearest point of the leg (threats are
  vertical cylinders).  Under equations 3-4 ``d_{i,k}`` is "the distance between the i-th
  segment of a path and the k-th radar", so a leg that crosses a circle between two samples is
  never free.  ``path.threat_distance: "sample"`` keeps the first reading, the distance from
  each of the ``samples`` points, which lets samples sit just outside a circle while the leg
  between them cuts through; it is there to reproduce the old figures;
- length: the 3D length of the sampled polyline;
- terrain: per leg, the worst depth of the leg below ``H_map + h_min`` over every map cell it
  crosses, the altitude linear along the leg (exact for the map matrix: within a cell the leg
  is lowest where it enters or leaves it).  The paper's ``g_i`` is one number per segment; the
  worst depth is the segment's version of its point depth (the paper writes it with the sign
  flipped) and, like it, is 0 exactly when the leg clears the terrain everywhere;
- curvature: ``c - c_max`` where positive, ``c = |r' x r''| / |r'|^3`` in 1/unit, per sample,
  plus, for each knot span of the spline, the excess of the highest curvature anywhere on it
  (``_span_peak``, to 0.1 % of the limit).  The samples alone let a path through three almost
  coincident control points turn 19.5 times tighter than the limit between two of them and
  read feasible (the best path known of the suite's ``boxed-2``, by SHADE at 200 000 FEs, and
  9 more of 72 generated scenarios' best paths broke the limit between samples); a path the
  model calls feasible must be one the aircraft can turn;
- climb: ``|theta| - theta_max`` in **radians** where positive, ``theta = atan(|dz| / |dxy|)`` per
  leg (the paper gives no unit; radians keep the term on the scale of the others), plus, for
  each knot span, the excess of its steepest tangent (``_span_peak`` again): a tangent can be
  steeper than every chord;
- no-fly: ``R - d`` where positive, ``d`` the horizontal distance from the zone centre to each
  leg, so a leg that clips a zone between two samples counts.
"""

from __future__ import annotations

import math
from functools import cached_property

import numba
import numpy as np
from scipy.interpolate import BSpline
from uavplan.planner.path import SplineBasis, clamped_knots, even_arc_curve
from uavplan.planner.scenario import Scenario
from uavplan.planner.threads import share

TERMS = ("radar", "artillery", "length", "terrain", "curvature", "climb", "no_fly")
COST_TERMS = TERMS[:3]
CONSTRAINT_TERMS = TERMS[3:]
# the search for each knot span's highest curvature (_span_peak): pieces are halved, down to
# this width of the span, until none can be 0.1 % above the limit, or once the limit is
# broken, 50 % above the highest value found, or 10 times the limit is found
SPAN_MIN_WIDTH = 1e-7
SPAN_LIMIT_RTOL = 1e-3
SPAN_PEAK_RTOL = 0.5
SPAN_ENOUGH = 10.0
SPAN_STACK = 64
# a span standing still (its control points coincide: the bounds clip them to one corner) has
# no bound anywhere; the search gives up there after this many pieces
SPAN_MAX_PIECES = 512
CURVATURE, SLOPE = 0, 1  # what _span_peak looks for
TERRAIN_SHIFT = 3  # tiles of 2**3 cells a side, whose highest cell lets a leg skip the walk


class PathProblem:
    """A scenario turned into ``evaluate(X)`` over populations ``X`` of shape (P, D)."""

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.n_free = scenario.path.control_points
        self.dim = 3 * self.n_free
        b = scenario.bounds
        self.lower = np.tile([b.x[0], b.y[0], b.z[0]], self.n_free).astype(float)
        self.upper = np.tile([b.x[1], b.y[1], b.z[1]], self.n_free).astype(float)
        self.start = np.array([scenario.start.x, scenario.start.y, scenario.start.z])
        self.goal = np.array([scenario.goal.x, scenario.goal.y, scenario.goal.z])
        axis = (self.goal - self.start)[:2]
        norm = np.hypot(*axis)
        self._axis = axis / norm if norm > 0 else np.array([1.0, 0.0])
        self.basis = SplineBasis.build(self.n_free + 2, scenario.path.samples)
        self.terrain = scenario.terrain_map
        self._tiles = block_max(self.terrain.heights, TERRAIN_SHIFT)
        self._by_leg = scenario.path.threat_distance == "segment"
        self._by_arc = scenario.path.spacing == "arc"
        self._radars = _circles(scenario.radars, weighted=True)
        self._artillery = _circles(scenario.artillery, weighted=True)
        self._no_fly = _circles(scenario.no_fly_zones, weighted=False)
        uav = scenario.uav
        self._limits = np.array(
            [uav.min_clearance, uav.max_curvature, math.radians(uav.max_climb_deg)]
        )

    # -- decoding ---------------------------------------------------------------------------
    def control_points(self, X: np.ndarray) -> np.ndarray:
        """(P, D) decision vectors to (P, n_free + 2, 3) control points, start and goal included."""
        return self._ctrl_by_index(X).transpose(1, 0, 2)

    def _ctrl_by_index(self, X: np.ndarray) -> np.ndarray:
        """Control points laid out (n_ctrl, P, 3), the layout one matrix product decodes."""
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=float)
        ctrl = np.empty((self.n_free + 2, len(X), 3))
        ctrl[0] = self.start
        ctrl[-1] = self.goal
        _sort_free(X.reshape(len(X), self.n_free, 3), self._axis, ctrl[1:-1].transpose(1, 0, 2))
        return ctrl

    def canonical(self, X: np.ndarray) -> np.ndarray:
        """``X`` with each individual's free points stored in decoding order (same costs)."""
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=float)
        out = np.empty_like(X)
        shape = (len(X), self.n_free, 3)
        _sort_free(X.reshape(shape), self._axis, out.reshape(shape))
        return out

    def _decoded(self, X: np.ndarray) -> np.ndarray:
        """(3 * samples + 3 * n_spans, P, 3): positions, r' and r'' at the samples, then the
        spans' coefficients of dr/dt (:class:`planner.path.SplineBasis`), from one product."""
        return self._product(self._ctrl_by_index(X))

    def _product(self, ctrl: np.ndarray) -> np.ndarray:
        return self.basis.decode(ctrl, self._by_arc)

    def sample_parameters(self, ctrl: np.ndarray) -> np.ndarray:
        """The spline parameters (samples,) at which the cost samples the spline of control
        points ``ctrl`` (n_ctrl, 3), start and goal included."""
        return self.basis.sample_parameters(ctrl, self._by_arc)

    def samples_of(self, ctrl: np.ndarray) -> np.ndarray:
        """The ``samples`` points (samples, 3) of the spline of control points ``ctrl``
        (n_ctrl, 3), start and goal included, where the cost reads them."""
        ctrl = np.ascontiguousarray(np.asarray(ctrl, dtype=float)[:, None, :])
        return self._product(ctrl)[: self.basis.samples, 0]

    def curve(self, X: np.ndarray):
        """Positions, r' and r'' at the samples, each (P, samples, 3)."""
        out = self._decoded(X).transpose(1, 0, 2)
        n = self.basis.samples
        return out[:, :n], out[:, n : 2 * n], out[:, 2 * n : 3 * n]

    # -- evaluation -------------------------------------------------------------------------
    def terms(self, X: np.ndarray) -> np.ndarray:
        """(P, 7) array of the separate terms, in the order of :data:`TERMS`."""
        ctrl = self._ctrl_by_index(X)
        if not self._by_arc:
            return self._kernel(self._product(ctrl), self.basis.samples, self.basis.n_spans)
        poly, table, curve = self.basis.arc_rows(ctrl)
        n, count = self.basis.samples, ctrl.shape[1]
        out, params = np.empty((count, 7)), np.empty((n, count))
        args = poly, table, curve, params, n, self.basis.n_spans, *self._kernel_args, out
        share(lambda first, stop: _placed_terms(*args, first, stop), count)
        return out

    def control_point_terms(self, ctrl: np.ndarray) -> np.ndarray:
        """The terms of the splines of control points ``ctrl`` (P, n_free + 2, 3), start and
        goal included, taken as they are (not sorted)."""
        curve = self._product(np.ascontiguousarray(np.asarray(ctrl, float).transpose(1, 0, 2)))
        return self._kernel(curve, self.basis.samples, self.basis.n_spans)

    def sampled_terms(self, pos: np.ndarray, d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
        """The terms of already sampled curves: positions, r' and r'' each (P, samples, 3).
        Only the samples are known, so the curvature is read at them alone (no span peaks)."""
        curve = np.concatenate([pos, d1, d2], axis=1).transpose(1, 0, 2)
        return self._kernel(np.ascontiguousarray(curve), pos.shape[1], 0)

    def span_peaks(
        self, ctrl: np.ndarray, exact: bool = True, kind: int = CURVATURE
    ) -> tuple[np.ndarray, np.ndarray]:
        """The highest curvature (``kind`` CURVATURE) or steepest slope ``|dz| / |dxy|``
        (SLOPE) on each knot span of the spline of control points ``ctrl`` (n_free + 2, 3)
        and its parameter ``u`` in [0, 1]: two (n_spans,) arrays.  ``exact`` pins each peak
        to 0.1 %; else they are read as the cost kernel reads them (a breach's size loosely,
        see ``_span_peak``), so that they add up to its terms."""
        ctrl = np.asarray(ctrl, dtype=float)
        rows = (self.basis.spans @ ctrl)[:, None]  # (3 * n_spans, 1, 3)
        limit = self._limits[1] if kind == CURVATURE else math.tan(self._limits[2])
        limit, rtol = (0.0, SPAN_LIMIT_RTOL) if exact else (limit, SPAN_PEAK_RTOL)
        stack = np.empty((SPAN_STACK, 20))
        spans = range(self.basis.n_spans)
        peaks = [_span_peak(rows, 3 * s, 0, limit, rtol, stack, kind) for s in spans]
        k, t = np.array(peaks, dtype=float).reshape(-1, 2).T
        return k, (np.arange(len(t)) + t) / max(len(t), 1)

    def span_excess(self, ctrl: np.ndarray, kind: int) -> tuple[np.ndarray, np.ndarray]:
        """What each knot span adds to the curvature (``kind`` CURVATURE) or the climb term
        (SLOPE, in radians like the legs'), as the cost kernel reads it, and where (``u``)."""
        peaks, at = self.span_peaks(ctrl, exact=False, kind=kind)
        if kind == CURVATURE:
            limit, excess = self._limits[1], peaks - self._limits[1]
        else:
            limit, excess = math.tan(self._limits[2]), np.arctan(peaks) - self._limits[2]
        return np.where(peaks > limit, excess, 0.0), at

    def point_at(self, x: np.ndarray, u: float) -> np.ndarray:
        """The point of the decoded curve of ``x`` (D,) at the spline parameter ``u``."""
        ctrl = self.control_points(np.asarray(x, float)[None])[0]
        degree = self.basis.degree
        return BSpline(clamped_knots(len(ctrl), degree), ctrl, degree)(u)

    def _kernel(self, curve: np.ndarray, samples: int, spans: int) -> np.ndarray:
        out = np.empty((curve.shape[1], 7))
        args = curve, samples, spans, *self._kernel_args, out
        share(lambda first, stop: _terms_kernel(*args, first, stop), curve.shape[1])
        return out

    @cached_property
    def _kernel_args(self) -> tuple[tuple, tuple]:
        """The terrain grid and the threat model, as the cost kernel takes them."""
        t = self.terrain
        grid = t.heights, t.x0, t.y0, t.cell, self._tiles, TERRAIN_SHIFT
        return grid, (self._radars, self._artillery, self._no_fly, self._limits, self._by_leg)

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cost f (P,) and total violation lambda (P,); one row is one function evaluation."""
        t = self.terms(X)
        return t[:, 0] + t[:, 1] + t[:, 2], t[:, 3] + t[:, 4] + t[:, 5] + t[:, 6]

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Initial individuals: x, y uniform in the bounds, and each z uniform between the terrain
        (plus the clearance) under that (x, y) and the ceiling -- the paper's "initially
        generated based on the terrain height" -- stored in canonical order."""
        X = rng.uniform(self.lower, self.upper, size=(n, self.dim))
        pts = X.reshape(n, self.n_free, 3)
        floor = self.terrain.height(pts[:, :, 0], pts[:, :, 1]) + self.scenario.uav.min_clearance
        zlo, zhi = self.scenario.bounds.z
        floor = np.clip(floor, zlo, zhi)
        pts[:, :, 2] = floor + rng.uniform(size=floor.shape) * (zhi - floor)
        return self.canonical(X)

    # -- reporting --------------------------------------------------------------------------
    @cached_property
    def threat_circles(self) -> dict[str, np.ndarray]:
        return {"radar": self._radars, "artillery": self._artillery}

    @property
    def no_fly_circles(self) -> np.ndarray:
        """(K, 3) centre x, y and radius of each no-fly zone."""
        return self._no_fly

    def even_arc_terms(self, X: np.ndarray, dense: int = 4096) -> np.ndarray:
        """(P, 3) radar, artillery and length terms of each decoded curve read again with its
        ``samples`` spaced evenly by arc length, located on ``dense`` points per curve.

        With ``path.spacing: "arc"`` (the default) the cost reads the same samples, to the 1 %
        of a leg its own spacing allows, and this reading checks it.  With ``"parameter"`` the
        legs are even in the spline parameter, so a curve that races through a circle on
        far-apart control points and idles elsewhere on bunched ones pays for few legs while
        flying the same ground inside, and this reading compares two paths on what they
        fly."""
        ctrl = self.control_points(X)
        u = np.linspace(0.0, 1.0, dense)
        degree = self.basis.degree
        B = BSpline(clamped_knots(self.n_free + 2, degree), np.eye(self.n_free + 2), degree)(u)
        pts = np.einsum("mk,pkd->pmd", B, ctrl)  # (P, dense, 3)
        arc = np.concatenate(
            [np.zeros((len(pts), 1)), np.cumsum(np.linalg.norm(np.diff(pts, axis=1), axis=2), 1)],
            axis=1,
        )
        n = self.basis.samples
        want = arc[:, -1:] * np.linspace(0.0, 1.0, n)
        # one sorted search for every curve: each row's arcs shifted past the previous row's
        shift = (arc[:, -1:] + 1.0).cumsum(0) - (arc[:, -1:] + 1.0)
        flat = (arc + shift).ravel()
        hi = np.clip(np.searchsorted(flat, (want + shift).ravel()), 1, flat.size - 1)
        hi = np.maximum(hi.reshape(want.shape), np.arange(len(pts))[:, None] * dense + 1)
        lo = hi - 1
        w = np.clip((want + shift - flat[lo]) / np.maximum(flat[hi] - flat[lo], 1e-300), 0, 1)
        flat_pts = pts.reshape(-1, 3)
        pos = flat_pts[lo] * (1 - w[..., None]) + flat_pts[hi] * w[..., None]
        zero = np.zeros_like(pos)
        d1 = np.gradient(pos, axis=1)  # any nonzero tangent: the curvature term is not read
        return self.sampled_terms(pos, d1, zero)[:, :3]

    def exposure(self, path: np.ndarray) -> dict[str, float]:
        """Length of the polyline ``path`` (samples, 3) flown inside radar and inside artillery
        circles (the union of each kind), computed exactly on the segments."""
        return {k: inside_length(path, c[:, :3]) for k, c in self.threat_circles.items()}


@numba.njit(cache=True)
def _sort_free(free, axis, out):
    """``out[p]``: the free points ``free[p]`` (n_free, 3) in order along ``axis`` (a stable
    insertion sort of their projections ``x a0 + y a1``: a handful of points each).  Two points
    side by side across the route may have projections an ulp apart; they are ordered by the
    projections as computed here (the BLAS product used before could round them the other way,
    and depended on the BLAS build)."""
    P, n = free.shape[0], free.shape[1]
    key = np.empty(n)
    idx = np.empty(n, np.int64)
    for p in range(P):
        for k in range(n):
            v = free[p, k, 0] * axis[0] + free[p, k, 1] * axis[1]
            m = k
            while m > 0 and key[m - 1] > v:
                key[m], idx[m] = key[m - 1], idx[m - 1]
                m -= 1
            key[m], idx[m] = v, k
        for k in range(n):
            out[p, k, 0] = free[p, idx[k], 0]
            out[p, k, 1] = free[p, idx[k], 1]
            out[p, k, 2] = free[p, idx[k], 2]


@numba.njit(cache=True)
def block_max(heights: np.ndarray, shift: int) -> np.ndarray:
    """The highest cell of each tile of ``2**shift`` x ``2**shift`` cells of the map matrix."""
    ny, nx = heights.shape
    size = 1 << shift
    out = np.full(((ny + size - 1) >> shift, (nx + size - 1) >> shift), -np.inf)
    for j in range(ny):
        row = out[j >> shift]
        for i in range(nx):
            row[i >> shift] = max(row[i >> shift], heights[j, i])
    return out


def _circles(items, weighted: bool) -> np.ndarray:
    cols = 4 if weighted else 3
    rows = [[c.x, c.y, c.radius] + ([c.weight] if weighted else []) for c in items]
    return np.array(rows, dtype=float).reshape(len(rows), cols)


def inside_length(path: np.ndarray, circles: np.ndarray) -> float:
    """3D length of the polyline inside the union of the vertical cylinders ``circles`` (K, 3)."""
    if len(circles) == 0:
        return 0.0
    a, b = path[:-1], path[1:]
    seg = b - a
    seg_len = np.linalg.norm(seg, axis=1)
    # Parameter interval [t0, t1] of each segment inside each circle (horizontal geometry).
    dxy = seg[:, None, :2]
    rel = a[:, None, :2] - circles[None, :, :2]
    qa = (dxy**2).sum(-1)
    qb = 2 * (dxy * rel).sum(-1)
    qc = (rel**2).sum(-1) - circles[None, :, 2] ** 2
    disc = qb**2 - 4 * qa * qc
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(np.maximum(disc, 0))
        t0 = np.where(qa > 0, (-qb - root) / (2 * qa), np.where(qc <= 0, 0.0, 1.0))
        t1 = np.where(qa > 0, (-qb + root) / (2 * qa), np.where(qc <= 0, 1.0, 0.0))
    t0 = np.clip(np.where(disc < 0, 1.0, t0), 0, 1)
    t1 = np.clip(np.where(disc < 0, 1.0, t1), 0, 1)
    t1 = np.maximum(t1, t0)
    # Union of the intervals on each segment: sort by start, sweep the (few) circles.
    order = np.argsort(t0, axis=1)
    t0 = np.take_along_axis(t0, order, 1)
    t1 = np.take_along_axis(t1, order, 1)
    covered = np.zeros(len(seg))
    reach = np.zeros(len(seg))
    for k in range(circles.shape[0]):
        lo = np.maximum(t0[:, k], reach)
        covered += np.maximum(t1[:, k] - lo, 0)
        reach = np.maximum(reach, t1[:, k])
    return float((covered * seg_len).sum())


@numba.njit(cache=True, nogil=True)
def _terms_kernel(curve, N, spans, grid, model, out, first, stop):
    """The terms of the decoded curves ``first`` to ``stop - 1`` of ``curve`` into those rows
    of ``out`` (P, 7) (:meth:`PathProblem._kernel`)."""
    stack = np.empty((SPAN_STACK, 20))
    for p in range(first, stop):
        _individual_terms(curve, p, N, spans, grid, model, stack, out[p])


@numba.njit(cache=True, nogil=True)
def _placed_terms(poly, table, curve, params, N, spans, grid, model, out, first, stop):
    """:func:`planner.path.even_arc` of the curves ``first`` to ``stop - 1`` into ``curve``
    and ``params``, then :func:`_terms_kernel` of them."""
    stack = np.empty((SPAN_STACK, 20))
    for p in range(first, stop):
        even_arc_curve(poly, table, curve, params, p)
        _individual_terms(curve, p, N, spans, grid, model, stack, out[p])


@numba.njit(cache=True, fastmath=False)
def _individual_terms(curve, p, N, spans, grid, model, stack, terms):
    """The 7 terms of individual ``p`` into ``terms``; ``grid`` is the terrain (heights, x0, y0,
    cell, tiles, shift), ``model`` the threats, limits and threat reading (radars, artillery,
    no_fly, limits, by_leg), ``stack`` scratch for :func:`_span_peak`."""
    # curve[i, p] is sample i of individual p; curve[N + i, p] its r', curve[2N + i, p] its r'';
    # curve[3N + 3s : 3N + 3s + 3, p] the power coefficients of dr/dt on knot span s
    heights, x0, y0, cell, tiles, shift = grid
    radars, artillery, no_fly, limits, by_leg = model
    ny, nx = heights.shape
    h_min, c_max, theta_max = limits[0], limits[1], limits[2]
    tan_max = math.tan(theta_max)
    tan2_max = tan_max**2
    radar = art = length = terrain = curv = climb = nofly = 0.0
    ci = _clamped_cell(curve[0, p, 0], x0, cell, nx)
    cj = _clamped_cell(curve[0, p, 1], y0, cell, ny)
    for i in range(N):
        x, y, z = curve[i, p, 0], curve[i, p, 1], curve[i, p, 2]
        if not by_leg:
            radar += _point_threat(x, y, radars)
            art += _point_threat(x, y, artillery)
        ax, ay, az = curve[N + i, p, 0], curve[N + i, p, 1], curve[N + i, p, 2]
        bx, by, bz = curve[2 * N + i, p, 0], curve[2 * N + i, p, 1], curve[2 * N + i, p, 2]
        cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
        speed2 = ax * ax + ay * ay + az * az
        cross2 = cx * cx + cy * cy + cz * cz
        # c > c_max tested without roots; the root only where the limit is broken
        if speed2 > 0 and cross2 > c_max * c_max * speed2 * speed2 * speed2:
            curv += math.sqrt(cross2) / (speed2 * math.sqrt(speed2)) - c_max
        if i + 1 == N:
            continue
        ex, ey, ez = curve[i + 1, p, 0], curve[i + 1, p, 1], curve[i + 1, p, 2]
        sx, sy, sz = ex - x, ey - y, ez - z
        hxy2 = sx * sx + sy * sy
        length += math.sqrt(hxy2 + sz * sz)
        if sz * sz > tan2_max * hxy2:
            climb += math.atan2(abs(sz), math.sqrt(hxy2)) - theta_max
        inv = 1.0 / hxy2 if hxy2 > 0 else 0.0
        if by_leg:
            radar += _leg_threat(x, y, sx, sy, inv, radars)
            art += _leg_threat(x, y, sx, sy, inv, artillery)
        for k in range(no_fly.shape[0]):
            dd = _leg_distance2(x, y, sx, sy, inv, no_fly[k, 0], no_fly[k, 1])
            if dd < no_fly[k, 2] ** 2:
                nofly += no_fly[k, 2] - math.sqrt(dd)
        ce = _clamped_cell(ex, x0, cell, nx)
        cf = _clamped_cell(ey, y0, cell, ny)
        # Coarse test first: a leg whose lower end clears the highest tile of its bounding
        # box clears every cell under it; only the others walk the cells.
        top = -math.inf
        for bj in range(min(cj, cf) >> shift, (max(cj, cf) >> shift) + 1):
            for bi in range(min(ci, ce) >> shift, (max(ci, ce) >> shift) + 1):
                top = max(top, tiles[bj, bi])
        if not min(z, ez) >= top + h_min:
            depth = _leg_terrain_depth(x, y, z, sx, sy, sz, ci, cj, heights, x0, y0, cell)
            if not depth + h_min <= 0:  # NaN passes on
                terrain += depth + h_min
        ci, cj = ce, cf
    for s in range(spans):
        row = 3 * N + 3 * s
        peak, _ = _span_peak(curve, row, p, c_max, SPAN_PEAK_RTOL, stack, CURVATURE)
        if peak > c_max:
            curv += peak - c_max
        steep, _ = _span_peak(curve, row, p, tan_max, SPAN_PEAK_RTOL, stack, SLOPE)
        if steep > tan_max:
            climb += math.atan(steep) - theta_max
    terms[0], terms[1], terms[2], terms[3] = radar, art, length, terrain
    terms[4], terms[5], terms[6] = curv, climb, nofly


@numba.njit(cache=True)
def _span_peak(curve, row, p, c_max, peak_rtol, stack, kind):
    """``(value, t)``: the highest curvature (``kind`` CURVATURE) or the steepest climb or dive
    as a slope ``|z'| / |(x', y')|`` (``kind`` SLOPE) on one knot span and where, ``t`` in
    [0, 1], with ``q = dr/dt = c0 + c1 t + c2 t^2`` in ``curve[row : row + 3, p]``; ``c_max``
    is the limit of that value; ``stack`` is scratch space, ``SPAN_STACK`` x 20: a piece
    ``[a, b]`` and ``q``, ``q'``, ``W = q x q'`` at each end.

    A grid misses it: near three almost coincident control points the curve slows into a knot
    and turns within a sliver of the span (on the suite's ``boxed-2`` the best path known bent
    19.5 times tighter than the limit at t = 0.024, where 100 samples, the knots and the
    slowest point all read it within the limit), and an optimizer pushes the spike between
    whatever points are read.  So this is a branch and bound: every piece of the span whose
    bound can still beat ``c_max`` by ``SPAN_LIMIT_RTOL`` is halved, down to
    ``SPAN_MIN_WIDTH``, and once a value above ``c_max`` is found, only the pieces that can
    still beat it by ``peak_rtol``, and none once ``SPAN_ENOUGH`` times the limit is found:
    whether a path keeps the limit is read to 0.1 %, and the size of a breach, which only
    ranks infeasible paths, more loosely (a random path is full of near-cusps, each a deep
    search to pin down).  On a piece the curvature ``|q x q'| / |q|^3`` is bounded
    by the convex hulls of its two quadratics' Bernstein coefficients: ``|q x q'|`` by the
    largest of ``W0, W1, W2``, and ``|q|`` from below by the least of ``Q0, Q1, Q2`` along
    the direction of ``q`` at the piece's middle; the slope likewise, ``|z'|`` by the
    largest ``|Q_z|`` and ``|(x', y')|`` from below along the middle's horizontal direction.

    The slope because the paper's climb is the chord's, per leg: a tangent steeper than
    every chord (at the foot of a climb, or between two samples) is a climb too; seeded
    GBSO-CR's plans of the suite's ``metres-1`` (seeds 2 and 4, 8 degree limit) climbed
    0.13 and 0.19 degrees steeper than the limit where no chord did."""
    c = curve[row : row + 3, p]
    # squares throughout (values, bounds): no roots in the loop
    stack[0, 0], stack[0, 1] = 0.0, 1.0
    best, best_t = _push_state(stack[0], 2, c, 0.0, kind), 0.0
    k = _push_state(stack[0], 11, c, 1.0, kind)
    if k > best:
        best, best_t = k, 1.0
    limit = (c_max * (1 + SPAN_LIMIT_RTOL)) ** 2
    top = 1
    pieces = 0
    while top > 0 and pieces < SPAN_MAX_PIECES:
        top -= 1
        pieces += 1
        piece = stack[top]
        a, b = piece[0], piece[1]
        enough = limit
        if best > c_max * c_max:
            if c_max > 0 and best > (SPAN_ENOUGH * c_max) ** 2:
                break
            enough = max(enough, best * (1 + peak_rtol) ** 2)
        if _piece_bound2(c, piece, 0.5 * (b - a), kind) <= enough:
            continue
        if b - a < SPAN_MIN_WIDTH or top + 2 > stack.shape[0]:
            continue
        m = 0.5 * (a + b)
        right = stack[top + 1]
        right[:] = piece
        right[0] = m
        k = _push_state(right, 2, c, m, kind)  # the right half starts at m ...
        piece[1] = m
        piece[11:20] = right[2:11]  # ... where the left half ends
        if k > best:
            best, best_t = k, m
        top += 2
    return math.sqrt(best), best_t


@numba.njit(cache=True, inline="always")
def _push_state(row, at, c, t, kind):
    """Write ``q``, ``q'`` and ``W = q x q'`` at ``t`` into ``row[at : at + 9]``; the squared
    curvature or slope there (0 at a standstill: a straight path through coincident control
    points; a vertical tangent's slope is inf)."""
    q0 = c[0, 0] + t * (c[1, 0] + t * c[2, 0])
    q1 = c[0, 1] + t * (c[1, 1] + t * c[2, 1])
    q2 = c[0, 2] + t * (c[1, 2] + t * c[2, 2])
    d0, d1, d2 = c[1, 0] + 2 * t * c[2, 0], c[1, 1] + 2 * t * c[2, 1], c[1, 2] + 2 * t * c[2, 2]
    w0, w1, w2 = q1 * d2 - q2 * d1, q2 * d0 - q0 * d2, q0 * d1 - q1 * d0
    row[at], row[at + 1], row[at + 2] = q0, q1, q2
    row[at + 3], row[at + 4], row[at + 5] = d0, d1, d2
    row[at + 6], row[at + 7], row[at + 8] = w0, w1, w2
    if kind == SLOPE:
        h2 = q0 * q0 + q1 * q1
        return q2 * q2 / h2 if h2 > 0 else (math.inf if q2 != 0 else 0.0)
    s2 = q0 * q0 + q1 * q1 + q2 * q2
    return (w0 * w0 + w1 * w1 + w2 * w2) / (s2 * s2 * s2) if s2 > 0 else 0.0


@numba.njit(cache=True, inline="always")
def _piece_bound2(c, piece, h, kind):
    """A bound on the squared curvature or slope over the piece ``[a, b]`` of half-width ``h``
    (inf where ``q``, or its horizontal part, may vanish), from the states at its ends stored
    in ``piece``."""
    qa, da, wa = piece[2:5], piece[5:8], piece[8:11]
    qb, wb = piece[11:14], piece[17:20]
    e0, e1, e2 = c[2, 0], c[2, 1], c[2, 2]
    # Bernstein middle coefficients: Q1 = q(a) + h q'(a), W1 = W(a) + h W'(a), W' = 2 q x c2
    q1 = (qa[0] + h * da[0], qa[1] + h * da[1], qa[2] + h * da[2])
    if kind == SLOPE:
        rise2 = max(qa[2] * qa[2], q1[2] * q1[2], qb[2] * qb[2])
        mx = 0.25 * (qa[0] + qb[0]) + 0.5 * q1[0]
        my = 0.25 * (qa[1] + qb[1]) + 0.5 * q1[1]
        run = min(qa[0] * mx + qa[1] * my, q1[0] * mx + q1[1] * my, qb[0] * mx + qb[1] * my)
        if not run > 0:
            return math.inf
        return rise2 * (mx * mx + my * my) / (run * run)
    wr = (qa[1] * e2 - qa[2] * e1, qa[2] * e0 - qa[0] * e2, qa[0] * e1 - qa[1] * e0)
    w1 = (wa[0] + 2 * h * wr[0], wa[1] + 2 * h * wr[1], wa[2] + 2 * h * wr[2])
    turn2 = max(_dot(wa, wa), _dot(w1, w1), _dot(wb, wb))
    mid = (
        0.25 * (qa[0] + qb[0]) + 0.5 * q1[0],
        0.25 * (qa[1] + qb[1]) + 0.5 * q1[1],
        0.25 * (qa[2] + qb[2]) + 0.5 * q1[2],
    )
    # |q| >= min over the coefficients of their component along mid: floor / |mid|
    floor = min(_dot(qa, mid), _dot(q1, mid), _dot(qb, mid))
    if not floor > 0:
        return math.inf
    n2 = _dot(mid, mid)
    f2 = floor * floor
    return turn2 * (n2 * n2 * n2) / (f2 * f2 * f2)


@numba.njit(cache=True, inline="always")
def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


@numba.njit(cache=True, inline="always")
def _leg_distance2(x, y, sx, sy, inv, cx, cy):
    """Squared horizontal distance from (cx, cy) to the leg (x, y) + t (sx, sy), t in [0, 1];
    ``inv`` is 1 / (sx^2 + sy^2), or 0 for a vertical leg."""
    rx, ry = cx - x, cy - y
    t = min(max((rx * sx + ry * sy) * inv, 0.0), 1.0)
    return (rx - t * sx) ** 2 + (ry - t * sy) ** 2


@numba.njit(cache=True, inline="always")
def _leg_threat(x, y, sx, sy, inv, threats):
    total = 0.0
    for k in range(threats.shape[0]):
        r2 = threats[k, 2] ** 2
        dd = _leg_distance2(x, y, sx, sy, inv, threats[k, 0], threats[k, 1])
        if dd <= r2:
            total += threats[k, 3] * math.sqrt(r2 - dd)
    return total


@numba.njit(cache=True, inline="always")
def _point_threat(x, y, threats):
    total = 0.0
    for k in range(threats.shape[0]):
        r2 = threats[k, 2] ** 2
        dd = (x - threats[k, 0]) ** 2 + (y - threats[k, 1]) ** 2
        if dd <= r2:
            total += threats[k, 3] * math.sqrt(r2 - dd)
    return total


@numba.njit(cache=True)
def _leg_terrain_depth(x, y, z, sx, sy, sz, ci, cj, heights, x0, y0, cell):
    """The worst depth of the leg (x, y, z) + t (sx, sy, sz), t in [0, 1], below the map matrix
    (the caller adds the clearance) over every cell it crosses; ``(ci, cj)`` is the start's cell.

    A cell walk (Amanatides-Woo) in clamped cell indices: beyond the matrix a point takes the edge
    cell, so only crossings between two cells of the matrix change the height.  Within a cell the
    altitude is linear, so the leg is lowest where it enters or leaves the cell.
    """
    ny, nx = heights.shape
    if not math.isfinite(x + y + z + sx + sy + sz):
        return math.nan
    step_i = 1 if sx > 0 else -1
    step_j = 1 if sy > 0 else -1
    t_next_i, dt_i = _first_crossing(x, sx, x0, cell, ci, step_i, nx)
    t_next_j, dt_j = _first_crossing(y, sy, y0, cell, cj, step_j, ny)
    worst = -math.inf
    t_in = 0.0
    for _ in range(nx + ny):  # a leg crosses at most nx + ny - 1 cells
        t_out = min(t_next_i, t_next_j, 1.0)
        worst = max(worst, heights[cj, ci] - min(z + sz * t_in, z + sz * t_out))
        if t_out >= 1.0:
            break
        if t_next_i <= t_next_j:
            ci += step_i
            more = ci < nx - 1 if step_i > 0 else ci > 0
            t_next_i = t_next_i + dt_i if more else math.inf
        else:
            cj += step_j
            more = cj < ny - 1 if step_j > 0 else cj > 0
            t_next_j = t_next_j + dt_j if more else math.inf
        t_in = t_out
    return worst


@numba.njit(cache=True, inline="always")
def _clamped_cell(v, v0, cell, n):
    return min(max(int(math.floor((v - v0) / cell)), 0), n - 1)


@numba.njit(cache=True, inline="always")
def _first_crossing(v, dv, v0, cell, c, step, n):
    """Leg parameter of the first boundary that moves the clamped cell index ``c`` by ``step``,
    and the parameter distance between boundaries (inf where none is crossed)."""
    if dv == 0 or (step > 0 and c == n - 1) or (step < 0 and c == 0):
        return math.inf, math.inf
    edge = v0 + (c + 1) * cell if step > 0 else v0 + c * cell
    return max((edge - v) / dv, 0.0), cell / abs(dv)
