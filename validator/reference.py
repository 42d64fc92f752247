"""The planned path as the autopilot follows it: the plan's B-spline sampled densely in metres.

The validator flies the spline of the plan's control points (start and goal included), not the
100-sample polyline: the spline is what the planner constrained.  Points are laid about
``spacing_m`` apart along the curve; ``s`` is the horizontal arc length at each point.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import BSpline
from uavplan.planner.path import clamped_knots

# Dense sampling: points this far apart (metres), at most this many in all.
DEFAULT_SPACING_M = 2.0
MAX_POINTS = 600_000


class ReferencePath:
    """Dense samples of the spline: ``points`` (N, 3) metres, ``s`` horizontal arc length,
    ``gamma`` flight-path angle (rad), ``curvature`` (1/m, 3D as the planner computes it)."""

    def __init__(self, ctrl_m: np.ndarray, spacing_m: float = DEFAULT_SPACING_M):
        ctrl_m = np.asarray(ctrl_m, dtype=float)
        rough = np.linalg.norm(np.diff(ctrl_m, axis=0), axis=1).sum()
        n = int(min(MAX_POINTS, max(200, math.ceil(rough / spacing_m))))
        # the planner's spline (planner.path.SplineBasis), evaluated on the control points
        # directly: a (n, n_ctrl) basis matrix would take hundreds of MB over 1000 km
        degree = min(3, len(ctrl_m) - 1)
        spline = BSpline(clamped_knots(len(ctrl_m), degree), ctrl_m, degree)
        u = np.linspace(0.0, 1.0, n)
        self.points = spline(u)
        d1 = spline.derivative(1)(u)
        d2 = spline.derivative(2)(u) if degree >= 2 else np.zeros_like(d1)
        speed = np.linalg.norm(d1, axis=1)
        cross = np.linalg.norm(np.cross(d1, d2), axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            self.curvature = np.where(speed > 0, cross / speed**3, 0.0)
        self.gamma = np.arctan2(d1[:, 2], np.hypot(d1[:, 0], d1[:, 1]))
        self.heading = np.arctan2(d1[:, 0], d1[:, 1])  # from north (y) towards east (x)
        steps = np.hypot(*np.diff(self.points[:, :2], axis=0).T)
        self.s = np.concatenate([[0.0], np.cumsum(steps)])
        self.length = float(self.s[-1])
        self._xy = np.ascontiguousarray(self.points[:, :2])

    def closest(self, x: float, y: float, hint: int, ahead_m: float) -> tuple[int, float, float]:
        """Nearest point to (x, y) searching from ``hint`` back a little and ``ahead_m`` forward.

        The window keeps the search from jumping to another stretch of the path that happens to
        pass nearby.  Returns (index, along-track s, signed cross-track: + left of the path).
        """
        lo = max(0, hint - 20)
        hi = int(np.searchsorted(self.s, self.s[hint] + ahead_m)) + 2
        window = self._xy[lo:hi]
        d2 = (window[:, 0] - x) ** 2 + (window[:, 1] - y) ** 2
        i = lo + int(np.argmin(d2))
        j = min(i, len(self.s) - 2)
        a, b = self._xy[j], self._xy[j + 1]
        seg = b - a
        seg_len2 = float(seg @ seg) or 1e-12
        t = ((x - a[0]) * seg[0] + (y - a[1]) * seg[1]) / seg_len2
        s = self.s[j] + t * math.sqrt(seg_len2)
        cross = (seg[0] * (y - a[1]) - seg[1] * (x - a[0])) / math.sqrt(seg_len2)
        return i, float(s), float(cross)

    def at(self, s: float) -> tuple[float, float, float]:
        """Position on the path at arc length ``s``; beyond the goal it continues straight along
        the final tangent, so guidance can look past the end."""
        if s >= self.length:
            a, b = self.points[-2], self.points[-1]
            step = math.hypot(b[0] - a[0], b[1] - a[1]) or 1e-12
            p = b + (s - self.length) / step * (b - a)
            return float(p[0]), float(p[1]), float(b[2])
        s = max(s, 0.0)
        k = max(1, int(np.searchsorted(self.s, s)))
        s0, s1 = self.s[k - 1], self.s[k]
        t = (s - s0) / (s1 - s0) if s1 > s0 else 0.0
        p = self.points[k - 1] + t * (self.points[k] - self.points[k - 1])
        return float(p[0]), float(p[1]), float(p[2])

    def index_range(self, s0: float, s1: float) -> slice:
        return slice(int(np.searchsorted(self.s, s0)), int(np.searchsorted(self.s, s1)) + 1)
