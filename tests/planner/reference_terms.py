"""An independent re-computation of the cost terms and constraints, in plain numpy, from a plan
document's ``path`` and ``control_points`` and its ``scenario`` (docs/design.md section 3).

It shares no code with ``planner.problem``: the threats and no-fly zones from the closest point
of each leg, the terrain from the exact cut of each leg at every cell boundary it crosses, the
curvature from a scipy spline built here from the control points.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import BSpline


def leg_distances(path: np.ndarray, circles: list[dict]) -> np.ndarray:
    """(legs, circles) horizontal distance from each centre to the nearest point of each leg."""
    a, b = path[:-1, :2], path[1:, :2]
    out = np.empty((len(a), len(circles)))
    for k, c in enumerate(circles):
        centre = np.array([c["x"], c["y"]])
        for i in range(len(a)):
            s = b[i] - a[i]
            q = s @ s
            t = 0.0 if q == 0 else float(np.clip((centre - a[i]) @ s / q, 0, 1))
            out[i, k] = np.linalg.norm(a[i] + t * s - centre)
    return out


def threat_term(path: np.ndarray, threats: list[dict], reading: str = "segment") -> float:
    if not threats:
        return 0.0
    if reading == "segment":
        d = leg_distances(path, threats)
    else:
        d = np.array([[math.hypot(p[0] - c["x"], p[1] - c["y"]) for c in threats] for p in path])
    r = np.array([c["radius"] for c in threats])
    w = np.array([c.get("weight", 1.0) for c in threats])
    return float(np.where(d <= r, w * np.sqrt(np.maximum(r**2 - d**2, 0)), 0).sum())


def no_fly_term(path: np.ndarray, zones: list[dict]) -> float:
    if not zones:
        return 0.0
    r = np.array([z["radius"] for z in zones])
    return float(np.maximum(r - leg_distances(path, zones), 0).sum())


def terrain_grid(scenario: dict) -> tuple[np.ndarray, float, float, float]:
    """The map matrix ``heights[j, i]``, its origin and cell, rebuilt from the scenario."""
    t = scenario["terrain"]
    if t["type"] == "grid":
        return np.array(t["heights"], float), t["origin"][0], t["origin"][1], t["cell"]
    (x0, x1), (y0, y1) = scenario["bounds"]["x"], scenario["bounds"]["y"]
    nx = max(1, math.ceil((x1 - x0) / t["cell"]))
    ny = max(1, math.ceil((y1 - y0) / t["cell"]))
    xc = x0 + (np.arange(nx) + 0.5) * t["cell"]
    yc = y0 + (np.arange(ny) + 0.5) * t["cell"]
    h = np.zeros((ny, nx))
    for p in t["peaks"]:
        h += p["height"] * np.exp(
            -(((xc[None, :] - p["x"]) / p["sx"]) ** 2) - ((yc[:, None] - p["y"]) / p["sy"]) ** 2
        )
    return h, x0, y0, t["cell"]


def leg_terrain_depths(path: np.ndarray, grid, h_min: float) -> np.ndarray:
    """Worst depth of each leg below terrain + h_min (0 where it clears), exact on the grid:
    the leg is cut at every cell boundary; between two cuts it lies in one cell, lowest at a cut.
    """
    heights, x0, y0, cell = grid
    ny, nx = heights.shape
    out = np.zeros(len(path) - 1)
    for i, (a, b) in enumerate(zip(path[:-1], path[1:], strict=True)):
        cuts = [0.0, 1.0]
        for axis, origin, n in ((0, x0, nx), (1, y0, ny)):
            if b[axis] != a[axis]:
                lines = origin + cell * np.arange(1, n)  # interior boundaries only: edge clamps
                t = (lines - a[axis]) / (b[axis] - a[axis])
                cuts.extend(t[(t > 0) & (t < 1)])
        cuts = np.unique(cuts)
        mid = (cuts[:-1] + cuts[1:]) / 2
        pts = a + mid[:, None] * (b - a)
        ci = np.clip(np.floor((pts[:, 0] - x0) / cell), 0, nx - 1).astype(int)
        cj = np.clip(np.floor((pts[:, 1] - y0) / cell), 0, ny - 1).astype(int)
        z = a[2] + cuts * (b[2] - a[2])
        low = np.minimum(z[:-1], z[1:])
        out[i] = max(0.0, float((heights[cj, ci] + h_min - low).max()))
    return out


def climb_term(path: np.ndarray, max_climb_deg: float) -> float:
    s = np.diff(path, axis=0)
    theta = np.arctan2(np.abs(s[:, 2]), np.hypot(s[:, 0], s[:, 1]))
    return float(np.maximum(theta - math.radians(max_climb_deg), 0).sum())


def curvature_term(control_points: np.ndarray, samples: int, c_max: float) -> float:
    n = len(control_points)
    k = min(3, n - 1)
    knots = np.concatenate([np.zeros(k + 1), np.linspace(0, 1, n - k + 1)[1:-1], np.ones(k + 1)])
    spline = BSpline(knots, control_points, k)
    u = np.linspace(0, 1, samples)
    d1, d2 = spline.derivative(1)(u), spline.derivative(2)(u)
    c = np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3
    return float(np.maximum(c - c_max, 0).sum())


def recompute(doc: dict) -> dict:
    """All seven terms of a plan document, from its path, control points and scenario."""
    sc = doc["scenario"]
    path = np.array(doc["path"], float)
    reading = sc["path"].get("threat_distance", "segment")
    uav = sc["uav"]
    return {
        "radar": threat_term(path, sc["radars"], reading),
        "artillery": threat_term(path, sc["artillery"], reading),
        "length": float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()),
        "terrain": float(leg_terrain_depths(path, terrain_grid(sc), uav["min_clearance"]).sum()),
        "curvature": curvature_term(
            np.array(doc["control_points"], float), len(path), uav["max_curvature"]
        ),
        "climb": climb_term(path, uav["max_climb_deg"]),
        "no_fly": no_fly_term(path, sc["no_fly_zones"]),
    }
