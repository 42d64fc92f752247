"""The path: a clamped cubic B-spline whose end control points are the fixed start and goal.

The basis matrices (positions and the analytic first and second derivatives at the sample
parameters) are built once per scenario with ``scipy.interpolate.BSpline``, so decoding a whole
population is one matrix product.
"""

from __future__ import annotations

from dataclasses import dataclass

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
        return cls(values, d1, d2, spans, stacked, degree)

    @property
    def samples(self) -> int:
        return self.values.shape[0]

    @property
    def n_spans(self) -> int:
        return self.spans.shape[0] // 3

    def evaluate(self, ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Control points (P, n_ctrl, 3) to positions, r' and r'' at the samples, each
        (P, samples, 3)."""
        out = self.stacked @ ctrl
        n = self.samples
        return out[:, :n], out[:, n : 2 * n], out[:, 2 * n : 3 * n]
