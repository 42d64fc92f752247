"""Where a planned path breaks its constraints: the plan document's ``violations`` list.

Each entry is one stretch of consecutive samples over which one constraint is broken:
``{"constraint", "i_start", "i_end", "x", "y", "z", "amount"}``.  ``i_start..i_end`` are sample
indices into the document's ``path`` (a broken leg ``i`` covers samples ``i`` and ``i + 1``);
``x, y, z`` is the worst point of the stretch, on the path, in the scenario's unit; ``amount``
is the stretch's share of the constraint's term, so the amounts of one constraint add up to its
value in ``constraints`` (for a stretch of one leg it is that leg's depth, angle or intrusion).

The per-leg and per-sample amounts come from the cost kernel itself, run on each leg (and each
sample) as a path of its own, so the list can never disagree with the totals.  The worst point
is where the leg is deepest below the clearance (terrain, found on the cell boundaries it
crosses), nearest the zone's centre (no-fly), at the leg's middle (climb, constant along a
leg), or the sample itself (curvature).
"""

from __future__ import annotations

import numpy as np
from uavplan.planner.problem import CURVATURE, SLOPE, TERMS, PathProblem

LEG_CONSTRAINTS = ("terrain", "climb", "no_fly")


def find_violations(problem: PathProblem, x: np.ndarray) -> list[dict]:
    """The violations of the decision vector ``x`` (D,), in path order within each constraint:
    those of the samples, and one ``curvature`` (``climb``) entry for each knot span whose
    highest curvature (steepest slope, ``PathProblem.span_peaks``) breaks the limit, over the
    two samples around it."""
    x = np.asarray(x, float)[None]
    found = path_violations(problem, *(a[0] for a in problem.curve(x)))
    ctrl = problem.control_points(x)[0]
    spans = []
    params = problem.sample_parameters(ctrl)
    for name, kind in (("curvature", CURVATURE), ("climb", SLOPE)):
        excess, at = problem.span_excess(ctrl, kind)
        for k in np.flatnonzero(excess > 0):
            first = int(np.clip(np.searchsorted(params, at[k], "right") - 1, 0, len(params) - 2))
            point = problem.point_at(x[0], at[k])
            spans.append(
                {
                    "constraint": name,
                    "i_start": first,
                    "i_end": first + 1,
                    "x": float(point[0]),
                    "y": float(point[1]),
                    "z": float(point[2]),
                    "amount": float(excess[k]),
                }
            )
    order = ("terrain", "curvature", "climb", "no_fly")
    merged = found + spans
    merged.sort(key=lambda v: (order.index(v["constraint"]), v["i_start"]))
    return merged


def path_violations(problem: PathProblem, pos, d1, d2) -> list[dict]:
    """The violations of one sampled curve: positions, r' and r'' each (samples, 3)."""
    legs = np.stack([pos[:-1], pos[1:]], axis=1)
    still = np.zeros_like(legs)  # no speed: the kernel adds no curvature to a lone leg
    per_leg = problem.sampled_terms(legs, still, still)
    per_sample = problem.sampled_terms(pos[:, None], d1[:, None], d2[:, None])
    amounts = {name: per_leg[:, TERMS.index(name)] for name in LEG_CONSTRAINTS}
    amounts["curvature"] = per_sample[:, TERMS.index("curvature")]
    out = []
    for name in ("terrain", "curvature", "climb", "no_fly"):
        on_legs = name in LEG_CONSTRAINTS
        for first, last in stretches(amounts[name] > 0):
            worst = first + int(np.argmax(amounts[name][first : last + 1]))
            if on_legs:
                point = worst_point_on_leg(problem, name, pos[worst], pos[worst + 1])
            else:
                point = pos[worst]
            out.append(
                {
                    "constraint": name,
                    "i_start": first,
                    "i_end": last + 1 if on_legs else last,
                    "x": float(point[0]),
                    "y": float(point[1]),
                    "z": float(point[2]),
                    "amount": float(amounts[name][first : last + 1].sum()),
                }
            )
    return out


def stretches(broken: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True in ``broken``."""
    edges = np.diff(np.concatenate([[0], broken.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def worst_point_on_leg(problem: PathProblem, name: str, a: np.ndarray, b: np.ndarray):
    if name == "terrain":
        return _deepest_below_terrain(problem, a, b)
    if name == "no_fly":
        return _nearest_to_deepest_zone(problem, a, b)
    return (a + b) / 2


def _deepest_below_terrain(problem: PathProblem, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The point of the leg lowest against its cell: within a cell the leg is lowest where it
    enters or leaves it, so only the cuts at the cell boundaries need looking at."""
    t = problem.terrain
    ny, nx = t.heights.shape
    cuts = [np.array([0.0, 1.0])]
    for axis, origin, n in ((0, t.x0, nx), (1, t.y0, ny)):
        if b[axis] != a[axis]:
            lines = origin + t.cell * np.arange(1, n)
            c = (lines - a[axis]) / (b[axis] - a[axis])
            cuts.append(c[(c > 0) & (c < 1)])
    cuts = np.unique(np.concatenate(cuts))
    pieces = a + ((cuts[:-1] + cuts[1:]) / 2)[:, None] * (b - a)
    ground = t.height(pieces[:, 0], pieces[:, 1])
    z = a[2] + cuts * (b[2] - a[2])
    enter_lower = z[:-1] <= z[1:]
    depth = ground - np.where(enter_lower, z[:-1], z[1:])
    k = int(np.argmax(depth))
    at = cuts[k] if enter_lower[k] else cuts[k + 1]
    return a + at * (b - a)


def _nearest_to_deepest_zone(problem: PathProblem, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    zones = problem.no_fly_circles
    s = (b - a)[:2]
    q = s @ s
    rel = zones[:, :2] - a[:2]
    t = np.clip(rel @ s / q, 0, 1) if q > 0 else np.zeros(len(zones))
    depth = zones[:, 2] - np.linalg.norm(rel - t[:, None] * s, axis=1)
    k = int(np.argmax(depth))
    return a + t[k] * (b - a)
