"""The path: a clamped cubic B-spline whose end control points are the fixed start and goal.

The basis matrices (positions and the analytic first and second derivatives at the sample
parameters) are built once per scenario with ``scipy.interpolate.BSpline``, so decoding a whole
population is one matrix product.

Where the samples sit (``path.spacing``):

- ``"arc"`` (the default): evenly by arc length along the curve.  The paper's terms are sums
  over the segments of the path and it does not say how the curve is cut into them; cut
  evenly in the spline parameter, a path that crosses a threat circle on far-apart control
  points and bunches them elsewhere pays for a few long legs while it flies the same ground
  inside.  The best path known for the suite's ``boxed-2`` (SHADE at 200 000 FEs) crossed a
  radar in legs of up to 39 km, read 90.8 for 107 km inside it, and 479.2 with the same
  number of samples spread evenly along it.  Cut evenly along the curve, every segment is
  the same length, so a sum over segments is a sum over ground flown, whatever the
  parameterisation: the cost a plan reports is the cost of what the aircraft flies.
- ``"parameter"``: evenly in the spline parameter, the first reading, kept to reproduce old
  figures.

The even spacing is read from the curve at the even parameters (its chords, ``samples`` of
them), and the samples are then placed exactly on the curve by each knot span's cubic
(:func:`even_arc`), with their derivatives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from scipy.interpolate import BSpline


def clamped_knots(n_ctrl: int, degree: int) -> np.ndarray:
    """Open uniform (clamped) knot vector: ``degree+1`` repeated knots at 0 and at 1."""
    interior = np.linspace(0.0, 1.0, n_ctrl - degree + 1)[1:-1]
    return np.concatenate([np.zeros(degree + 1), interior, np.ones(degree + 1)])


def span_derivatives(spline: BSpline) -> np.ndarray:
    """(3 * n_spans, n) power-basis rows of ``dr/dt`` on each knot span of ``spline`` (whose
    coefficients are the identity, n columns), ``t`` running over [0, 1] on the span: read at
    t = 0, 1/2, 1 and fitted exactly by the quadratic through them."""
    k = spline.k
    edges = np.unique(spline.t[k : len(spline.t) - k])
    a, b = edges[:-1], edges[1:]
    width = (b - a)[:, None]
    d = spline.derivative(1) if k >= 1 else None
    q0, qm, q1 = (width * d(u) for u in (a, (a + b) / 2, b)) if d else (0, 0, 0)
    c2 = 2 * (q0 - 2 * qm + q1)
    c1 = q1 - q0 - c2
    return np.ascontiguousarray(np.stack([q0, c1, c2], axis=1).reshape(-1, q0.shape[-1]))


def span_polynomials(spline: BSpline) -> np.ndarray:
    """(4 * n_spans, n) power-basis rows of ``r`` itself on each knot span of ``spline`` (whose
    coefficients are the identity, n columns), ``t`` over [0, 1] on the span: read at four
    points and fitted exactly by the cubic through them (zero rows above the degree)."""
    k = spline.k
    edges = np.unique(spline.t[k : len(spline.t) - k])
    a, b = edges[:-1], edges[1:]
    ts = np.linspace(0.0, 1.0, 4)
    values = np.stack([spline(a + t * (b - a)) for t in ts], axis=1)  # (n_spans, 4, n)
    rows = np.linalg.solve(np.vander(ts, 4, increasing=True), values)
    return np.ascontiguousarray(rows.reshape(-1, values.shape[-1]))


NEWTON_STEPS = 3  # at most, refining each even-arc sample's parameter (even_arc) ...
ARC_RTOL = 1e-2  # ... until its chord is right to this share of the table's chord there


@numba.njit(cache=True)
def even_arc(poly, table, out, params):
    """Fill ``out[:3 n]`` (``out`` at least 3 n x P x 3) with the positions, dr/du and d2r/du2
    of each curve at ``n`` points evenly spaced along it by arc length, first = start, last =
    goal, and ``params`` (n, P) with their parameters.

    ``poly`` (4 * n_spans, P, 3): each curve's span polynomials (:func:`span_polynomials`
    times its control points); ``table`` (m, P, 3): the curve at m even parameters, whose
    chords give the arc length up to each of them.  Between two of them the curve's speed can
    change many times over (control points bunched at one end race through the rest), so a
    point's parameter is read off the table linearly, then moved by Newton steps until its
    chord from the table point before it is the length still wanted; every point is
    evaluated exactly on its knot span (the spans are even in ``u``)."""
    for p in range(table.shape[1]):
        even_arc_curve(poly, table, out, params, p)


@numba.njit(cache=True)
def even_arc_curve(poly, table, out, params, p):
    """:func:`even_arc` for curve ``p``."""
    m, n = table.shape[0], params.shape[0]
    spans = poly.shape[0] // 4
    arc = np.zeros(m)
    for i in range(1, m):
        dx = table[i, p, 0] - table[i - 1, p, 0]
        dy = table[i, p, 1] - table[i - 1, p, 1]
        dz = table[i, p, 2] - table[i - 1, p, 2]
        arc[i] = arc[i - 1] + math.sqrt(dx * dx + dy * dy + dz * dz)
    du, share = 1.0 / (m - 1), 1.0 / (n - 1)
    i = 1
    for j in range(n):
        want = arc[m - 1] * (j * share)
        while i < m - 1 and arc[i] < want:
            i += 1
        lo, hi = (i - 1) * du, i * du
        rest = want - arc[i - 1]
        chord = arc[i] - arc[i - 1]
        u = lo + du * (min(max(rest / chord, 0.0), 1.0) if chord > 0 else 0.0)
        near = max(rest - ARC_RTOL * chord, 0.0) ** 2
        far = (rest + ARC_RTOL * chord) ** 2
        if j == 0 or j == n - 1:
            u = 0.0 if j == 0 else 1.0
        r, t = 0, 0.0
        for step in range(NEWTON_STEPS + 1):
            r, t = _span_at(u, spans)
            gap2 = 0.0
            for c in range(3):
                c0, c1 = poly[r, p, c], poly[r + 1, p, c]
                c2, c3 = poly[r + 2, p, c], poly[r + 3, p, c]
                out[j, p, c] = c0 + t * (c1 + t * (c2 + t * c3))
                d = out[j, p, c] - table[i - 1, p, c]
                gap2 += d * d
            if j == 0 or j == n - 1 or step == NEWTON_STEPS or near <= gap2 <= far:
                break
            slope = 0.0
            for c in range(3):
                c1, c2, c3 = poly[r + 1, p, c], poly[r + 2, p, c], poly[r + 3, p, c]
                d = out[j, p, c] - table[i - 1, p, c]
                slope += d * (c1 + t * (2.0 * c2 + 3.0 * t * c3)) * spans
            if slope <= 0.0:  # no way to step
                break
            gap = math.sqrt(gap2)
            u = min(max(u - (gap - rest) * gap / slope, lo), hi)
        params[j, p] = u
        for c in range(3):
            c1, c2, c3 = poly[r + 1, p, c], poly[r + 2, p, c], poly[r + 3, p, c]
            out[n + j, p, c] = (c1 + t * (2.0 * c2 + 3.0 * t * c3)) * spans
            out[2 * n + j, p, c] = (2.0 * c2 + 6.0 * t * c3) * spans * spans


@numba.njit(cache=True, inline="always")
def _span_at(u, spans):
    """The first row of the knot span holding ``u`` in ``poly`` and ``u``'s place on it (a
    ``u`` that is NaN, from a curve too long for floats, reads the first span)."""
    if not u >= 0.0:
        u = 0.0
    span = min(int(u * spans), spans - 1)
    return 4 * span, u * spans - span


@dataclass(frozen=True)
class SplineBasis:
    """``values``, ``d1`` and ``d2``: (samples, n_ctrl) matrices, so ``values @ C`` samples the
    curve of control points ``C`` (n_ctrl, 3), ``d1 @ C`` its derivative dr/du, ``d2 @ C``
    d2r/du2.

    ``spans`` (3 * n_spans, n_ctrl): for each knot span ``[a, b]`` three rows ``c0, c1, c2``
    such that ``(c0 + c1 t + c2 t^2) @ C`` is ``dr/dt`` on it, ``t = (u - a) / (b - a)`` in
    [0, 1] (the derivative of a cubic is a quadratic on each span).  The curvature anywhere
    between the samples is read from them (:mod:`planner.problem`)."""

    values: np.ndarray
    d1: np.ndarray
    d2: np.ndarray
    spans: np.ndarray
    stacked: np.ndarray  # the four above on top of each other: one product decodes all
    degree: int
    # ``values``, ``spans`` and each span's cubic (:func:`span_polynomials`) on top of each
    # other: the product that even arc spacing decodes from
    arc_stacked: np.ndarray

    @classmethod
    def build(cls, n_ctrl: int, samples: int) -> SplineBasis:
        # Cubic needs 4 control points; with a single free point (3 in all) the curve is quadratic.
        degree = min(3, n_ctrl - 1)
        spline = BSpline(clamped_knots(n_ctrl, degree), np.eye(n_ctrl), degree)
        u = np.linspace(0.0, 1.0, samples)
        values = spline(u)
        d1 = spline.derivative(1)(u)
        d2 = spline.derivative(2)(u) if degree >= 2 else np.zeros_like(values)
        spans = span_derivatives(spline)
        stacked = np.ascontiguousarray(np.vstack([values, d1, d2, spans]))
        arc = np.ascontiguousarray(np.vstack([values, spans, span_polynomials(spline)]))
        return cls(values, d1, d2, spans, stacked, degree, arc)

    @property
    def samples(self) -> int:
        return self.values.shape[0]

    @property
    def n_spans(self) -> int:
        return self.spans.shape[0] // 3

    def decode(self, ctrl: np.ndarray, by_arc: bool) -> np.ndarray:
        """Control points laid out (n_ctrl, P, 3) to (3 * samples + 3 * n_spans, P, 3):
        positions, r' and r'' at the samples (evenly by arc length, or in the parameter), then
        the spans' rows of dr/dt."""
        return self._decode(ctrl, by_arc)[0]

    def sample_parameters(self, ctrl: np.ndarray, by_arc: bool) -> np.ndarray:
        """The spline parameters (samples,) of the samples of control points ``ctrl``
        (n_ctrl, 3)."""
        if not by_arc:
            return np.linspace(0.0, 1.0, self.samples)
        return self._decode(np.asarray(ctrl, float)[:, None, :], True)[1][:, 0]

    def _decode(self, ctrl, by_arc):
        k, p, _ = ctrl.shape
        if not by_arc:
            flat = np.ascontiguousarray(ctrl).reshape(k, p * 3)
            return (self.stacked @ flat).reshape(-1, p, 3), None
        poly, table, out = self.arc_rows(ctrl)
        params = np.empty((self.samples, p))
        even_arc(poly, table, out, params)
        return out, params

    def arc_rows(self, ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(poly, table, out)`` for :func:`even_arc`, from control points laid out
        (n_ctrl, P, 3): each curve's span cubics and its table, and the decoded layout with the
        spans' rows of dr/dt filled in, its samples still to place."""
        k, p, _ = ctrl.shape
        n, s = self.samples, 3 * self.n_spans
        rows = (self.arc_stacked @ np.ascontiguousarray(ctrl).reshape(k, p * 3)).reshape(-1, p, 3)
        out = np.empty((3 * n + s, p, 3))
        out[3 * n :] = rows[n : n + s]
        return rows[n + s :], rows[:n], out

    def evaluate(
        self, ctrl: np.ndarray, by_arc: bool = False
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Control points (P, n_ctrl, 3) to positions, r' and r'' at the samples, each
        (P, samples, 3): evenly in the parameter, or ``by_arc`` evenly by arc length."""
        out = self.decode(np.ascontiguousarray(np.asarray(ctrl, float).transpose(1, 0, 2)), by_arc)
        out = out.transpose(1, 0, 2)
        n = self.samples
        return out[:, :n], out[:, n : 2 * n], out[:, 2 * n : 3 * n]
