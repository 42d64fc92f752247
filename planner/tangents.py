"""The shortest path around circles: a tangent visibility graph (the route stage's exact corridor).

The route stage's grid (:mod:`planner.routes`) cannot see a passage narrower than a few of its
cells, and its walls grow every zone by 0.3 % of the longer side: on the generated
``defended-1502`` (offset 1500) the best path known (578) squeezes between a no-fly zone and
two threat circles through a gap of 1.3 km, where the grid's cells are 5 km, and every run
seeded from the grid's corridors ended 10.5 % off, round the far end of the wall.  Among
circles the shortest path is exact and cheap to find: it runs along common tangents of the
circles and along their arcs, so a graph of those tangent segments (those that cross no
circle) and arcs (those that enter no other circle) holds it, and Dijkstra's algorithm finds it.

Nodes: start, goal, and the tangent points on every circle grown by ``inflate`` (from start and
goal to each circle, and the four common tangents of each pair).  Edges: the straight line, the
tangent segments that keep out of every circle, and the arcs between neighbouring tangent
points of a circle (read at ``ARC_READS`` points) that enter no other circle.  All of it is
numpy over whole arrays, and the tests of points, segments and arcs against the circles are numba
kernels: a point or an arc on circle k is tested only against the circles that can hold a point of
it (their discs reach k's grown circle), a segment against the circles whose bounding boxes meet
its own, stopping at the first hit.

The tangents grow as the square of the circles.  With ``neighbours`` set, each circle gets the
common tangents with only its ``neighbours`` nearest circles (by the gap between them), not with
every other one: the path is still one that enters no circle (every edge is tested against all of
them), but it may be longer than the shortest, or miss every way.  On 18 generated ``max``
scenarios of 600 circles (the suite's, the holdout's and those of ``generate.py`` offsets
1100-3200) every pair takes 1.4-6.6 s; 64 neighbours come within 0.6 % of its length in
0.14-0.36 s, 24 within 1.2 %, 96 within 0.15 %.  Before the kernels every pair took 126 s on
``max-2001``.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

ARC_READS = 10
ARC_STEP = np.radians(5.0)  # the returned polyline's turn at each corner along an arc


def tangent_path(
    start, goal, circles, inflate: float, neighbours: int | None = None, bounds=None
) -> np.ndarray | None:
    """The shortest polyline (m, 2) from ``start`` to ``goal`` that enters none of
    ``circles`` (n, 3: x, y, radius), its arcs on the circles grown by ``inflate``; None when
    every way is closed.  Circles that hold the start or the goal must be left out by the
    caller (no path avoids them).  ``neighbours``: tangents between each circle and only its
    that many nearest (see the module docstring); None for every pair, the exact path.  With
    few neighbours the graph can miss every way that exists, and the answer is then None too.
    ``bounds`` ((x0, x1), (y0, y1)), if given: the path keeps inside them (a tangent point
    outside is no node, an arc read outside them no edge; a segment between two points inside
    stays inside), as the planner's control points must: round a boxed start the way round a
    circle that overhangs the edge of the area is no way at all."""
    c = np.asarray(circles, dtype=float).reshape(-1, 3)
    centre, r = np.ascontiguousarray(c[:, :2]), np.ascontiguousarray(c[:, 2])
    grown = r + inflate
    ends = np.array([start, goal], dtype=float)
    apart = np.hypot(*(centre[:, None] - centre[None]).transpose(2, 0, 1))  # centre to centre
    points, owner, seg_a, seg_b = _tangents(ends, centre, grown, _pairs(apart, grown, neighbours))
    near = _near(apart, r, grown)
    inside = _inside_kernel(points, owner, centre, r, *near)
    if bounds is not None:
        inside |= ~_in_bounds(points[:, 0], points[:, 1], bounds)
    ok = ~(inside[seg_a] | inside[seg_b])
    ok[ok] = _segments_clear(points[seg_a[ok]], points[seg_b[ok]], centre, r)
    seg_a, seg_b = seg_a[ok], seg_b[ok]
    arc_a, arc_b, arc_from, arc_span = _arcs(points, owner, inside, centre, r, grown, near, bounds)
    seg_w = np.hypot(*(points[seg_b] - points[seg_a]).T)
    arc_w = grown[owner[arc_a]] * arc_span
    src = np.concatenate([seg_a, seg_b, arc_a, arc_b])
    dst = np.concatenate([seg_b, seg_a, arc_b, arc_a])
    weight = np.maximum(np.concatenate([seg_w, seg_w, arc_w, arc_w]), 1e-12)
    n = len(points)
    graph = csr_matrix((weight, (src, dst)), shape=(n, n))
    dist, pred = dijkstra(graph, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        return None
    chain = [1]
    while chain[-1] != 0:
        chain.append(int(pred[chain[-1]]))
    chain.reverse()
    line = [points[0]]
    for a, b in zip(chain, chain[1:], strict=False):
        k = owner[a]
        if k >= 0 and owner[b] == k:  # along the circle: the arc, the way the graph took it
            line.extend(
                _arc_points(
                    centre[k],
                    grown[k],
                    points[a],
                    points[b],
                    arc_a,
                    arc_b,
                    arc_from,
                    arc_span,
                    a,
                    b,
                )
            )
        else:
            line.append(points[b])
    return np.array(line)


def _pairs(apart, grown, neighbours: int | None) -> tuple[np.ndarray, np.ndarray]:
    """The pairs of circles (i < j) whose common tangents are tried: every pair, or each
    circle with its ``neighbours`` nearest by the gap between the grown circles (``apart``:
    the distances between the centres)."""
    n = len(grown)
    if neighbours is None or neighbours >= n - 1:
        return np.triu_indices(n, 1)
    gap = apart - grown - grown[:, None]
    np.fill_diagonal(gap, np.inf)
    nearest = np.argpartition(gap, neighbours - 1, axis=1)[:, :neighbours].ravel()
    mine = np.repeat(np.arange(n), neighbours)
    key = np.unique(np.minimum(mine, nearest) * n + np.maximum(mine, nearest))
    return key // n, key % n


def _tangents(ends, centre, grown, pairs):
    """Every tangent point: (points (N, 2): start, goal, then the tangent points; owner (N,):
    each point's circle, -1 for the ends; the segments' end indices (seg_a, seg_b), the
    straight line first).  ``pairs`` (i, j): the pairs of circles whose common tangents are
    taken."""
    pts, owner, seg_a, seg_b = [ends], [np.array([-1, -1])], [np.array([0])], [np.array([1])]
    count = 2

    def add(p, circle):
        nonlocal count
        idx = count + np.arange(len(p))
        pts.append(p)
        owner.append(circle)
        count += len(p)
        return idx

    for k in (0, 1):  # from an end to each circle it lies outside
        v = ends[k] - centre
        d = np.hypot(*v.T)
        out = np.flatnonzero(d > grown)
        base = np.arctan2(v[out, 1], v[out, 0])
        half = np.arccos(grown[out] / d[out])
        for sign in (-1.0, 1.0):
            idx = add(centre[out] + grown[out, None] * _unit(base + sign * half), out)
            seg_a.append(np.full(len(idx), k))
            seg_b.append(idx)
    i, j = pairs
    v = centre[j] - centre[i]
    d = np.hypot(*v.T)
    base = np.arctan2(v[:, 1], v[:, 0])
    for inner in (False, True):  # outer tangents, then the crossing ones
        s = grown[i] + grown[j] if inner else grown[i] - grown[j]
        ok = d > np.abs(s) + 1e-9 * np.maximum(d, 1.0)
        half = np.arccos(s[ok] / d[ok])
        for sign in (-1.0, 1.0):
            u = _unit(base[ok] + sign * half)
            a = add(centre[i[ok]] + grown[i[ok], None] * u, i[ok])
            b = add(centre[j[ok]] + (-1.0 if inner else 1.0) * grown[j[ok], None] * u, j[ok])
            seg_a.append(a)
            seg_b.append(b)
    return np.vstack(pts), np.concatenate(owner), np.concatenate(seg_a), np.concatenate(seg_b)


def _arcs(points, owner, inside, centre, r, grown, near, bounds=None):
    """The arcs between neighbouring live tangent points of each circle, counter-clockwise:
    (from node, to node, start angle, span), those that enter no other circle (``near``, from
    :func:`_near`, the circles to test each circle's arcs against) and, read at the same
    points, leave no ``bounds``."""
    live = np.flatnonzero((owner >= 0) & ~inside)
    own = owner[live]
    angle = np.arctan2(points[live, 1] - centre[own, 1], points[live, 0] - centre[own, 0])
    order = np.lexsort((angle, own))
    live, own, angle = live[order], own[order], angle[order]
    m = np.arange(len(live))
    first = np.r_[True, own[1:] != own[:-1]] if len(live) else np.zeros(0, bool)
    last = np.r_[own[1:] != own[:-1], True] if len(live) else np.zeros(0, bool)
    group_first = np.maximum.accumulate(np.where(first, m, 0)) if len(live) else m
    nxt = np.where(last, group_first, m + 1)
    span = (angle[nxt] - angle) % (2 * np.pi)
    keep = nxt != m
    fractions = np.linspace(0.0, 1.0, ARC_READS)
    keep &= ~_arcs_enter(own, angle, span, fractions, centre, r, grown, *near)
    if bounds is not None:
        theta = angle[:, None] + span[:, None] * fractions
        x = centre[own, 0, None] + grown[own, None] * np.cos(theta)
        y = centre[own, 1, None] + grown[own, None] * np.sin(theta)
        keep &= _in_bounds(x, y, bounds).all(axis=1)
    return live[keep], live[nxt[keep]], angle[keep], span[keep]


def _in_bounds(x, y, bounds) -> np.ndarray:
    (x0, x1), (y0, y1) = bounds
    return (x0 <= x) & (x <= x1) & (y0 <= y) & (y <= y1)


def _arc_points(centre, radius, pa, pb, arc_a, arc_b, arc_from, arc_span, a, b):
    """The points after ``pa`` up to ``pb`` along the arc edge a -> b (either direction)."""
    hit = np.flatnonzero((arc_a == a) & (arc_b == b))
    if len(hit):
        start, span = arc_from[hit[0]], arc_span[hit[0]]
    else:
        hit = np.flatnonzero((arc_a == b) & (arc_b == a))
        start, span = arc_from[hit[0]] + arc_span[hit[0]], -arc_span[hit[0]]
    # the polygon circumscribing the arc: each of its sides lies on a tangent of the circle,
    # so the polyline keeps out of it as the arc does
    m = max(1, int(np.ceil(abs(span) / ARC_STEP)))
    half = span / (2 * m)
    corners = centre + radius / math.cos(half) * _unit(start + half * (2 * np.arange(m) + 1))
    return [*corners, pb]


def _near(apart, r, grown) -> tuple[np.ndarray, np.ndarray]:
    """CSR (indptr, index): for each circle k the other circles whose disc can hold a point of
    k's grown circle (centres nearer than their radius plus k's grown one)."""
    near = apart < r[None, :] + grown[:, None]
    np.fill_diagonal(near, False)
    k, j = np.nonzero(near)
    return np.searchsorted(k, np.arange(len(r) + 1)), j


@numba.njit(cache=True)
def _within(x, y, cx, cy, r) -> bool:
    return math.hypot(x - cx, y - cy) < r * (1 - 1e-9)


@numba.njit(cache=True)
def _inside_kernel(points, owner, centre, r, indptr, index):
    """(N,) whether each point lies inside a circle: the ends against every circle, a tangent
    point against the circles near its own."""
    out = np.zeros(len(points), np.bool_)
    every = np.arange(len(r))
    for p in range(len(points)):
        o = owner[p]
        candidates = every if o < 0 else index[indptr[o] : indptr[o + 1]]
        for k in candidates:
            if _within(points[p, 0], points[p, 1], centre[k, 0], centre[k, 1], r[k]):
                out[p] = True
                break
    return out


@numba.njit(cache=True)
def _arcs_enter(own, angle, span, fractions, centre, r, grown, indptr, index):
    """(A,) whether each arc, read at ``fractions`` of its span, enters a circle near its own."""
    out = np.zeros(len(own), np.bool_)
    for a in range(len(own)):
        o = own[a]
        for f in fractions:
            theta = angle[a] + span[a] * f
            x = centre[o, 0] + grown[o] * math.cos(theta)
            y = centre[o, 1] + grown[o] * math.sin(theta)
            for k in index[indptr[o] : indptr[o + 1]]:
                if _within(x, y, centre[k, 0], centre[k, 1], r[k]):
                    out[a] = True
                    break
            if out[a]:
                break
    return out


@numba.njit(cache=True)
def _segments_clear(a, b, centre, r):
    """(E,) whether each segment a-b keeps out of every circle (tangent ones touch it); a
    circle whose bounding box misses the segment's is skipped."""
    out = np.ones(len(a), np.bool_)
    for e in range(len(a)):
        px, py, qx, qy = a[e, 0], a[e, 1], b[e, 0], b[e, 1]
        dx, dy = qx - px, qy - py
        dd = max(dx * dx + dy * dy, 1e-300)
        for k in range(len(r)):
            cx, cy, rk = centre[k, 0], centre[k, 1], r[k]
            if cx + rk < min(px, qx) or cx - rk > max(px, qx):
                continue
            if cy + rk < min(py, qy) or cy - rk > max(py, qy):
                continue
            rx, ry = cx - px, cy - py
            t = min(max((rx * dx + ry * dy) / dd, 0.0), 1.0)
            if math.hypot(rx - t * dx, ry - t * dy) < rk * (1 - 1e-9):
                out[e] = False
                break
    return out


def _unit(theta):
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)
