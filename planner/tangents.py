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
numpy over whole arrays; the work grows as the square of the circles (``planner.routes`` calls
it only for scenarios of at most ``RouteOptions.tangent_circles``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

ARC_READS = 10
ARC_STEP = np.radians(5.0)  # the returned polyline's turn at each corner along an arc
_BLOCK = 2048


def tangent_path(start, goal, circles, inflate: float) -> np.ndarray | None:
    """The shortest polyline (m, 2) from ``start`` to ``goal`` that enters none of
    ``circles`` (n, 3: x, y, radius), its arcs on the circles grown by ``inflate``; None when
    every way is closed.  Circles that hold the start or the goal must be left out by the
    caller (no path avoids them)."""
    c = np.asarray(circles, dtype=float).reshape(-1, 3)
    centre, r = c[:, :2], c[:, 2]
    grown = r + inflate
    ends = np.array([start, goal], dtype=float)
    points, owner, seg_a, seg_b = _tangents(ends, centre, grown)
    inside = _inside_any(points, centre, r)
    ok = ~(inside[seg_a] | inside[seg_b]) & _segments_clear(points[seg_a], points[seg_b], c)
    seg_a, seg_b = seg_a[ok], seg_b[ok]
    arc_a, arc_b, arc_from, arc_span = _arcs(points, owner, inside, centre, r, grown)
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


def _tangents(ends, centre, grown):
    """Every tangent point: (points (N, 2): start, goal, then the tangent points; owner (N,):
    each point's circle, -1 for the ends; the segments' end indices (seg_a, seg_b), the
    straight line first)."""
    pts, owner, seg_a, seg_b = [ends], [np.array([-1, -1])], [np.array([0])], [np.array([1])]
    count = 2

    def add(p, circle):
        nonlocal count
        idx = count + np.arange(len(p))
        pts.append(p)
        owner.append(circle)
        count += len(p)
        return idx

    n = len(centre)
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
    i, j = np.triu_indices(n, 1)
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


def _arcs(points, owner, inside, centre, r, grown):
    """The arcs between neighbouring live tangent points of each circle, counter-clockwise:
    (from node, to node, start angle, span), those that enter no other circle."""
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
    reads = angle[:, None] + span[:, None] * np.linspace(0.0, 1.0, ARC_READS)
    arc = centre[own, None] + grown[own, None, None] * _unit(reads)
    enters = np.zeros(len(live), bool)
    for lo in range(0, len(live), _BLOCK):
        q = arc[lo : lo + _BLOCK]
        d = np.hypot(q[..., None, 0] - centre[:, 0], q[..., None, 1] - centre[:, 1])
        enters[lo : lo + _BLOCK] = (d < r * (1 - 1e-9)).any(axis=(1, 2))
    keep &= ~enters
    return live[keep], live[nxt[keep]], angle[keep], span[keep]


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


def _inside_any(points, centre, r) -> np.ndarray:
    out = np.zeros(len(points), bool)
    for lo in range(0, len(points), _BLOCK):
        p = points[lo : lo + _BLOCK]
        d = np.hypot(p[:, None, 0] - centre[:, 0], p[:, None, 1] - centre[:, 1])
        out[lo : lo + _BLOCK] = (d < r * (1 - 1e-9)).any(axis=1)
    return out


def _segments_clear(a, b, circles) -> np.ndarray:
    """(E,) whether each segment a-b keeps out of every circle (tangent ones touch it)."""
    out = np.ones(len(a), bool)
    centre, r = circles[:, :2], circles[:, 2]
    for lo in range(0, len(a), _BLOCK):
        p, q = a[lo : lo + _BLOCK], b[lo : lo + _BLOCK]
        d = q - p
        dd = np.maximum((d * d).sum(1), 1e-300)
        rel = centre[None] - p[:, None]
        t = np.clip((rel * d[:, None]).sum(-1) / dd[:, None], 0.0, 1.0)
        off = rel - t[..., None] * d[:, None]
        out[lo : lo + _BLOCK] = (np.hypot(off[..., 0], off[..., 1]) >= r * (1 - 1e-9)).all(1)
    return out


def _unit(theta):
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)
