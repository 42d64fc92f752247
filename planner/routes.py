"""The route stage: a global search over a coarse 2D graph of the scenario, which settles the
corridor, before GBSO-CR refines the path in the continuous space.

GBSO-CR's population of 25 settles in the first good corridor it finds; on scenarios it was never
tuned for that corridor is 20-60 % worse one time in three.  A shortest-path search on a grid
sees every way around the obstacles at once.

- **Graph.**  A grid of ``cells`` squares along the longer side of the bounds, 16-connected
  (the 8 neighbours and the 8 knight moves).  Edges never go backwards along the start-goal
  axis: the genotype decodes its waypoints in order along that axis (:mod:`planner.problem`),
  so a route that doubles back cannot be represented.  Walls: cells within a no-fly zone
  grown by ``grow`` of the longer side (0.003), and cells whose highest terrain plus the
  clearance is above the ceiling; an edge is open when its end cells and the cells at 1/4, 1/2
  and 3/4 of it are.  Cells within ``soft_grow`` (0.004) of a zone but outside its wall are open
  at a price: ``soft_cost`` (0.5) is added to their threat density, so an edge through them
  costs 1.5 times its length.  Walls of 0.004 alone were chosen first (on the suite
  0.0035-0.005 gave the same worst scenario; 0.0025 opens a gap on ``dir-N-1`` too narrow for
  the spline, whose seed wins on cost and refines 10 % off, and does so with the band too; the
  holdout decided against 0.005, which closes the gaps between the small zones of its
  ``max-101``, where the best path flies, 10 % cheaper than the corridors left open; 0.01
  closed gaps the best paths of two suite scenarios fly through, 32 % and 13 % cheaper than
  any way round).  They closed the only threat-free way of the generated ``dense-1301``
  (offset 1300): its best path (625) passes two zones and three threat circles at 0.01-4 from
  their edges, and runs from the corridors left ended 86 % off.  Walls of 0.003 open it (3 %
  below that best), but alone they moved the shipped scenario's corridor (1021.0 against
  1019.7 over 25 seeds); the band keeps corridors off the zones' edges unless that costs
  more than the price, and leaves the shipped plans as they were.  On the suite (10 seeds)
  soft costs of 0.5, 1 and 2 give the same worst scenario (2.05 %), and ``max-1`` at 0.47,
  0.53 and 0.56 %.
- **Resolution.**  Where the circles are small the grid is finer: enough cells that the median
  radius of the threats and zones spans ``cells_per_radius`` (2.5) of them, up to
  ``max_cells`` (300).  Of the generated kinds only ``max`` (600 circles, median radius 0.8 %
  of the longer side) gets more than 200, and it gets 300.  Chosen on the ``max`` scenarios of
  the suite, the holdout and fresh sets 3500-3700 (seeds 1-5), where 300 cells gave mean gaps
  of 0.49, 0.38, -0.03, 0.02 and -3.66 % against 0.58, 0.29, 0.32, 0.01 and 6.40 % at 200
  (250 cells: 0.48, 2.43, 0.32, 0.01, -1.74 %), and checked on those of fresh sets 3800-4100,
  drawn after: 1.62, 0.43, 0.48 and -3.29 % against 1.70, 0.61, 1.08 and -1.56 %.  In a maze
  of 600 circles the grid at 200 cells closes gaps between circles that the best paths fly
  through.  300 cells for every scenario put the suite's worst scenario from 3.63 to 2.36 %
  but the fresh ``boxed-3601``, ``boxed-3701`` and ``wall-3501`` from 1.53, 4.98 and 7.79 % to
  2.72, 6.05 and 10.17 %, and the suite's median time per run from 0.34 to 0.40 s.
- **Edge cost.**  ``length * (1 + threat density)``: the density is the paper's per-leg threat
  cost ``w sqrt(R^2 - d^2)`` divided by the nominal leg length ``L / (samples - 1)`` (``L`` the
  start-goal distance), with ``d`` the distance from the threat centre to the nearest point of
  a leg of the nominal length centred on the cell (the segment reading; ``leg_reach``
  0.5 of a leg), averaged over the edge's five cells.
- **Diversity.**  After each corridor, the cost of the edges within a band of ``band`` of the
  longer side around it is doubled and the search runs again; a corridor whose mean distance
  to an earlier one is below ``duplicate`` of the longer side is dropped.
- **Straightened.**  The penalty also bends a later corridor wherever it runs near an earlier
  one, not only where it goes another way: on the shipped scenario the fourth keeps out of the
  second's band up to the goal and climbs to y = 552 to do so (1053.5 long; 1062.6 with
  the walls of 0.004 alone).  So each penalised path is searched again under the plain
  weights within a tube of ``tube`` of the longer side around it, and the result joins the
  corridors too (unless it duplicates one):
  the fourth straightened is 1025.9 long, meets the goal the way the best path known does, and
  its seed wins (shipped scenario, 25 seeds: 1026.4 +- 1.35 to 1022.0 +- 1.35).  The suite
  gives the same figures with tubes of 0.04, 0.08 and 0.1 (0.06 put ``dir-NE-1`` 0.7 % worse,
  from the run's budget moved by a few FEs); at 0.08 and 0.1 the shipped scenario races its
  second corridor against the straightened one and takes the second in 4 of 25 runs (1023.3),
  so 0.04 is kept.  The holdout and the fresh sets of offsets 200-500 gave the same worst
  scenarios (within 0.03 points), offset 600 a better one (22.08 % to 20.80 %).
- **Tangent corridor.**  The grid cannot see a passage narrower than its walls and cells:
  on the generated ``defended-1502`` (offset 1500, drawn after every choice above) the best
  path known (578) runs threat-free between a no-fly zone and two threat circles through a gap
  of 1.3 km, where the walls grow zones by 3 km and cells are 5 km, and every run ended 10.5 %
  off round the far end of the wall.  So the shortest path around every no-fly zone and threat
  circle (:mod:`planner.tangents`, exact among circles) joins the corridors when it is more
  than ``tangent_gain`` (5 %) shorter than the cheapest corridor's graph cost, turns in order
  along the start-goal axis from its turn furthest back to its turn furthest on (the way
  there from the start, and from there into the goal, may run back) and crosses no terrain
  wall (:func:`_add_tangent_corridor`, :func:`_forward_and_open`).  It keeps inside the
  scenario's bounds, as the control points must (unbounded, the way round ``boxed-1``'s start
  went round a circle below the area's edge, and its fit, clipped to the bounds, cut through
  the threats).  The
  grid's own overhead (its 16 directions and its walls) makes its cheapest corridor 0.7-4.2 %
  dearer than that path on
  19 of the 20 suite scenarios where it exists, so 5 % only admits a way the grid did not see:
  on the suite that is ``dir-N-1`` alone (its corridors cost 2.4 times the path's length), on
  the shipped scenario none (3.2 %).  Its seed also races whatever its cost
  (``planner.planning._race``).  Its fit may come as near a zone as the path itself does
  (``clear`` would push it out of a 1.3 km gap into the threats: seed 670.7, and 635.1 so).
  A scenario of more than ``tangent_circles`` (60) circles gets none by default.
  ``tangent_neighbours`` > 0 gives it one from the tangents between
  each circle and only that many nearest (:mod:`planner.tangents`; 64 come within 0.6 % of
  the exact path's length on 18 generated ``max`` scenarios of 600 circles, in 0.14-0.36 s),
  which joins only if its fitted seed is feasible: such a path grazes dozens of circles,
  and an infeasible fit of it won on cost and refined 12 points worse on ``max-1101``
  (offset 1100).  Measured on those 18 (seeds 1-5) it was not taken: ``max-2001`` (offset
  2000) went from 2.54 % to 0.22 % off, the holdout's ``max-101`` from 0.10 % to 0.35 %,
  the others moved within their noise (the extra seeds move the run's budget by 3 FEs), and
  the stage took 0.2-0.6 s longer there.
- **Taut.**  Each corridor's cell path is pulled taut (:func:`pull_taut`): straight shortcuts
  that cross no wall cell and cost no more under the same model replace zigzags of the grid's
  16 directions, which next to a threat dip into it.
- **Control points.**  Each corridor is fitted by least squares with the planner's own clamped
  B-spline (start and goal fixed), at the corridor's arc-length parameters, and again with the
  curve covering ``warps`` times the ground per unit of parameter inside threat circles (so its
  samples cross them in fewer, longer legs, as GBSO-CR's refined paths do).  Where the fitted
  curve comes within ``clear`` of the longer side of a no-fly zone's edge (or nearer than the
  corridor comes there, for the tangent corridor's narrow gaps), or goes deeper into a
  threat circle than the corridor goes there, its target points there are moved out by the
  shortfall and the fit is made again (up to ``repairs`` times: 20, chosen on the suite, where 8
  and 12 left ``boxed-2`` 2.1 % off, 20 1.8 % and 40 2.0 % with a worse worst run), so that
  rounding a corner of the corridor does not cut into the zone or the threat.  A target moves
  along the radius through its curve point, so a cut corner comes back the way it went in.
  Where the corridor takes a gap tighter than the spline can bend into, the curve passes over
  the zone beside it, beyond its centre, and moving out from there leads away from the
  corridor; so a fit that still enters a zone is made again with each target moved along the
  radius through itself, on the corridor's side.  On the generated ``defended-1701``
  (``generate.py --offset 1700``) the corridor through a wall's defended gap was fitted straight
  over a zone (seed 839.5, no-fly violation 38.8, no threat cost), the cheapest of five seeds,
  and every run refined it through the threats to 1289-1302, 44 % above the best known; on
  its side the seed shows its threats (1408) and the run goes round the end of the wall.
  The altitude of each free control point is the highest terrain under the fitted curve over
  the span of that control point's basis function (so the curve, a convex combination, clears
  it) plus the clearance plus ``margin`` of the z range, then raised where needed so that no
  leg of the control polygon climbs or sinks steeper than ``slope`` of the climb limit.

The walls, the threat density and the edges are numba kernels (each zone and threat over its
circle's bounding box only; the edges cell by cell, so already in CSR order), and so are the taut
pull and the search: Dijkstra's algorithm on a 4-ary heap, stopped when the goal is settled,
which breaks ties between equal distances as ``scipy.sparse.csgraph.dijkstra`` does (scipy 1.16
on); the blocked report uses scipy's.  The rest is numpy over whole arrays.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import numba
import numpy as np
from scipy import ndimage
from scipy.interpolate import BSpline
from scipy.optimize import isotonic_regression
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from uavplan.planner.path import clamped_knots
from uavplan.planner.tangents import tangent_path

OFFSETS = np.array(  # (di, dj): steps in x, y
    [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]
    + [(1, 2), (2, 1), (-1, 2), (-2, 1), (1, -2), (2, -1), (-1, -2), (-2, -1)]
)
PROBES = (0.25, 0.5, 0.75)  # where an edge's inner cells are checked


@dataclass(frozen=True)
class RouteOptions:
    cells: int = 200
    max_cells: int = 300
    cells_per_radius: float = 2.5
    corridors: int = 4
    grow: float = 0.003
    soft_grow: float = 0.004
    soft_cost: float = 0.5
    band: float = 0.03
    duplicate: float = 0.02
    margin: float = 0.05
    slope: float = 0.8
    leg_reach: float = 0.5
    clear: float = 0.0025
    repairs: int = 20
    taut: bool = True
    warps: tuple[float, ...] = (1.0, 2.0, 3.0)
    tube: float = 0.04
    tangent_circles: int = 60
    tangent_neighbours: int = 0
    tangent_gain: float = 0.05


@dataclass
class Grid:
    """The coarse model: cell (j, i) is centred at ``(x0 + (i + .5) cell, y0 + (j + .5) cell)``."""

    x0: float
    y0: float
    cell: float
    shape: tuple[int, int]
    no_fly: np.ndarray  # (ny, nx) bool walls
    terrain: np.ndarray  # (ny, nx) bool walls: terrain + clearance above the ceiling
    density: np.ndarray  # (ny, nx) threat cost per unit length

    @property
    def wall(self) -> np.ndarray:
        return self.no_fly | self.terrain

    @property
    def side(self) -> float:
        """The longer side of the grid, the unit of the stage's widths."""
        return max(self.shape) * self.cell

    def index(self, x: float, y: float) -> tuple[int, int]:
        ny, nx = self.shape
        i = min(max(int((x - self.x0) // self.cell), 0), nx - 1)
        j = min(max(int((y - self.y0) // self.cell), 0), ny - 1)
        return j, i

    def centres(self, j, i) -> np.ndarray:
        return np.stack([self.x0 + (i + 0.5) * self.cell, self.y0 + (j + 0.5) * self.cell], -1)


@dataclass
class RouteStage:
    """What the stage found: corridors (polylines in x, y), their graph costs, and the seed
    vectors fitted to them, in the order found (cheapest first).  ``blocked`` is set, and the
    lists are empty, when no corridor reaches the goal."""

    corridors: list[np.ndarray] = field(default_factory=list)
    graph_costs: list[float] = field(default_factory=list)
    seeds: np.ndarray | None = None
    variants: np.ndarray | None = None
    blocked: dict | None = None
    tangent: int | None = None  # the index of the tangent corridor, when there is one
    tangent_exact: bool = True  # whether it came from every pair's tangents (not neighbours)


def build_grid(scenario, options: RouteOptions = RouteOptions()) -> Grid:
    b = scenario.bounds
    width, height = b.x[1] - b.x[0], b.y[1] - b.y[0]
    side = max(width, height)
    cell = side / grid_cells(scenario, side, options)
    nx, ny = max(1, math.ceil(width / cell)), max(1, math.ceil(height / cell))
    grid = Grid(b.x[0], b.y[0], cell, (ny, nx), None, None, None)
    jj, ii = np.mgrid[0:ny, 0:nx]
    xy = grid.centres(jj, ii)
    grid.no_fly = _no_fly_walls(scenario, xy, options.grow * side)
    ceiling = b.z[1] - scenario.uav.min_clearance
    grid.terrain = _cell_max_terrain(scenario, grid) > ceiling
    for end in (scenario.start, scenario.goal):  # the end cells are open: the scenario says so
        grid.terrain[grid.index(end.x, end.y)] = False
    grid.density = _threat_density(scenario, xy, options.leg_reach)
    if options.soft_grow > options.grow and options.soft_cost > 0:
        soft = _no_fly_walls(scenario, xy, options.soft_grow * side) & ~grid.no_fly
        grid.density = grid.density + options.soft_cost * soft
    return grid


def grid_cells(scenario, side: float, options: RouteOptions = RouteOptions()) -> int:
    """Cells along the longer side: ``cells``, or more where the circles are small, so that the
    median radius of the threats and zones spans ``cells_per_radius`` cells, up to
    ``max_cells`` (see the module's docstring, **Resolution**)."""
    radii = [c.radius for c in (*scenario.radars, *scenario.artillery, *scenario.no_fly_zones)]
    if not radii:
        return options.cells
    wanted = math.ceil(options.cells_per_radius * side / float(np.median(radii)))
    return max(options.cells, min(options.max_cells, wanted))


def _no_fly_walls(scenario, xy: np.ndarray, grow: float) -> np.ndarray:
    """Cells whose centre lies inside a no-fly zone grown by ``grow``, except near start and
    goal, which may lie just outside a zone: there the zone is not grown."""
    zones = np.array([[z.x, z.y, z.radius] for z in scenario.no_fly_zones]).reshape(-1, 3)
    ends = np.array([[scenario.start.x, scenario.start.y], [scenario.goal.x, scenario.goal.y]])
    return _no_fly_kernel(np.ascontiguousarray(xy, dtype=float), zones, ends, float(grow))


@numba.njit(cache=True)
def _no_fly_kernel(xy, zones, ends, grow):
    ny, nx = xy.shape[0], xy.shape[1]
    xs, ys = xy[0, :, 0].copy(), xy[:, 0, 1].copy()
    wall = np.zeros((ny, nx), np.bool_)
    for z in range(zones.shape[0]):
        zx, zy, radius = zones[z, 0], zones[z, 1], zones[z, 2]
        j0, j1, i0, i1 = _box(xs, ys, zx, zy, abs(radius) + max(grow, 0.0))
        for j in range(j0, j1):
            for i in range(i0, i1):
                if wall[j, i]:
                    continue
                x, y = xy[j, i, 0], xy[j, i, 1]
                to_end = min(
                    math.hypot(x - ends[0, 0], y - ends[0, 1]),
                    math.hypot(x - ends[1, 0], y - ends[1, 1]),
                )
                reach = radius + (0.0 if to_end < 3 * grow else grow)
                wall[j, i] = math.hypot(x - zx, y - zy) < reach
    return wall


@numba.njit(cache=True)
def _box(xs, ys, x, y, r):
    """The rows ``j0:j1`` and columns ``i0:i1`` of the cells whose centres (columns at ``xs``,
    rows at ``ys``, both evenly spaced and ascending) may lie within ``r`` of (x, y), with a
    cell or two more each side, so that rounding leaves none out (a cell outside adds nothing)."""
    i0, i1 = _span(xs, x, r)
    j0, j1 = _span(ys, y, r)
    return j0, j1, i0, i1


@numba.njit(cache=True, inline="always")
def _span(centres, c, r):
    n = centres.size
    if n < 2:
        return 0, n
    step = centres[1] - centres[0]
    lo = int(math.floor((c - r - centres[0]) / step)) - 1
    hi = int(math.ceil((c + r - centres[0]) / step)) + 2
    return min(max(lo, 0), n), min(max(hi, 0), n)


def _cell_max_terrain(scenario, grid: Grid, sub: int = 4) -> np.ndarray:
    """Highest terrain in each coarse cell, looked up on a ``sub`` x ``sub`` lattice per cell
    (finer when the terrain cells are finer than that), then over the 8 neighbours."""
    terrain = scenario.terrain_map
    ny, nx = grid.shape
    k = max(sub, math.ceil(grid.cell / terrain.cell))
    offs = (np.arange(k) + 0.5) / k
    x = grid.x0 + (np.arange(nx)[:, None] + offs).ravel() * grid.cell
    y = grid.y0 + (np.arange(ny)[:, None] + offs).ravel() * grid.cell
    h = terrain.height(x[None, :], y[:, None]).reshape(ny, k, nx, k).max(axis=(1, 3))
    return ndimage.maximum_filter(h, size=3, mode="nearest")


def _threat_density(scenario, xy: np.ndarray, reach: float) -> np.ndarray:
    threats = np.array(
        [[t.x, t.y, t.radius, t.weight] for t in (*scenario.radars, *scenario.artillery)]
    ).reshape(-1, 4)
    s, g = scenario.start, scenario.goal
    leg = max(math.hypot(g.x - s.x, g.y - s.y), 1e-12) / (scenario.path.samples - 1)
    segment = getattr(scenario.path, "threat_distance", "segment") == "segment"
    shift = reach * leg if segment else 0.0  # nearest point of a leg through here
    xy = np.ascontiguousarray(xy, dtype=float)
    return _threat_sum(xy, threats, shift, segment) / leg


def _threat_sum(xy: np.ndarray, threats: np.ndarray, shift: float, segment: bool) -> np.ndarray:
    """The threats' costs ``w sqrt(R^2 - d^2)`` at the cell centres, summed over the threats in
    the order numpy's pairwise sum adds them (more than 128: each half on its own, then the
    two), so that the density is to the bit a numpy ``sum`` over a (cells, threats) array."""
    n = len(threats)
    if n > 128:
        half = n // 2 - (n // 2) % 8
        return _threat_sum(xy, threats[:half], shift, segment) + _threat_sum(
            xy, threats[half:], shift, segment
        )
    return _threat_block(xy, np.ascontiguousarray(threats), shift, segment)


@numba.njit(cache=True)
def _threat_block(xy, threats, shift, segment):
    """Up to 128 threats, each over the cells of its circle's bounding box only (a cell outside
    adds an exact zero), in numpy's order: threat ``t`` adds into accumulator ``t % 8``, the 8
    are added in pairs, then the last ``n % 8`` threats one at a time."""
    ny, nx = xy.shape[0], xy.shape[1]
    xs, ys = xy[0, :, 0].copy(), xy[:, 0, 1].copy()
    n = threats.shape[0]
    paired = n - n % 8
    acc = np.zeros((8, ny, nx))
    for t in range(paired):
        _add_threat(acc[t % 8], xy, xs, ys, threats[t], shift, segment)
    total = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))
    for t in range(paired, n):
        _add_threat(total, xy, xs, ys, threats[t], shift, segment)
    return total


@numba.njit(cache=True)
def _add_threat(out, xy, xs, ys, threat, shift, segment):
    tx, ty, radius, weight = threat[0], threat[1], threat[2], threat[3]
    j0, j1, i0, i1 = _box(xs, ys, tx, ty, abs(radius) + max(shift, 0.0))
    for j in range(j0, j1):
        for i in range(i0, i1):
            d = math.hypot(xy[j, i, 0] - tx, xy[j, i, 1] - ty)
            if segment:
                d = max(d - shift, 0.0)
            out[j, i] += weight * math.sqrt(max(radius * radius - d * d, 0.0))


# -- the graph -------------------------------------------------------------------------------------
@dataclass
class Graph:
    """The edges in CSR order (by source, then target): ``weight[k]`` is edge ``src[k] ->
    dst[k]``, so a re-weighted matrix shares ``indices`` and ``indptr``."""

    src: np.ndarray
    dst: np.ndarray
    weight: np.ndarray
    indptr: np.ndarray
    n: int

    def matrix(self, weight: np.ndarray) -> csr_matrix:
        return csr_matrix((weight, self.dst, self.indptr), shape=(self.n, self.n))

    def edges(self, nodes: np.ndarray) -> np.ndarray:
        """Indices of the edges along a node path."""
        return np.searchsorted(self.src * self.n + self.dst, nodes[:-1] * self.n + nodes[1:])


def build_graph(grid: Grid, axis: np.ndarray) -> Graph:
    """Forward edges (``offset . axis >= 0``) between open cells, weighted by length and threat."""
    ny, nx = grid.shape
    offsets = OFFSETS[OFFSETS @ axis >= -1e-9]
    # each cell's edges in CSR order: by target, whose id is the source's plus dj nx + di
    offsets = offsets[np.argsort(offsets[:, 1] * nx + offsets[:, 0], kind="stable")]
    steps = np.array(  # (edge kind, end cells and probes, (dj, di))
        [
            [(0, 0), (dj, di)] + [(round(t * dj), round(t * di)) for t in PROBES]
            for di, dj in offsets
        ]
    ).reshape(-1, 2 + len(PROBES), 2)
    lengths = np.array([math.hypot(di, dj) * grid.cell for di, dj in offsets])
    src, dst, weight, indptr = _graph_edges(
        np.ascontiguousarray(~grid.wall), np.ascontiguousarray(grid.density, float), steps, lengths
    )
    return Graph(src, dst, weight, indptr, ny * nx)


@numba.njit(cache=True)
def _graph_edges(open_, density, steps, lengths):
    """The edges of each cell in turn (so in CSR order, ``steps`` being sorted by target): an
    edge is open when its end cells and probe cells are; its weight is its length times one
    plus the mean density over them."""
    ny, nx = open_.shape
    kinds, probes = steps.shape[0], steps.shape[1]
    src = np.empty(ny * nx * kinds, np.int64)
    dst = np.empty(ny * nx * kinds, np.int64)
    weight = np.empty(ny * nx * kinds)
    indptr = np.zeros(ny * nx + 1, np.int64)
    m = 0
    for j in range(ny):
        for i in range(nx):
            for k in range(kinds):
                tj, ti = j + steps[k, 1, 0], i + steps[k, 1, 1]
                if tj < 0 or tj >= ny or ti < 0 or ti >= nx:
                    continue
                ok = True
                total = 0.0
                for p in range(probes):
                    pj, pi = j + steps[k, p, 0], i + steps[k, p, 1]
                    ok = ok and open_[pj, pi]
                    total += density[pj, pi]
                if ok:
                    src[m] = j * nx + i
                    dst[m] = tj * nx + ti
                    weight[m] = lengths[k] * (1 + total / probes)
                    m += 1
            indptr[j * nx + i + 1] = m
    return src[:m].copy(), dst[:m].copy(), weight[:m].copy(), indptr


def _shortest(graph: Graph, weight: np.ndarray, s: int, g: int) -> tuple[list[int], float]:
    dist, nodes = _dijkstra(graph.indptr, graph.dst, np.ascontiguousarray(weight, float), s, g)
    if not np.isfinite(dist):
        return [], math.inf
    return nodes.tolist(), float(dist)


@numba.njit(cache=True)
def _dijkstra(indptr, dst, weight, s, g):
    """Dijkstra's search from ``s``, stopped when ``g`` is settled: the distance to ``g`` and
    the cells of the path (none if ``g`` is not reached).  The heap (4-ary, with decrease-key)
    settles the cell of least distance and, of equal distances, the higher cell first, and a
    cell's predecessor changes only on a strictly shorter distance, as in
    ``scipy.sparse.csgraph.dijkstra`` (scipy 1.16 on): ties resolve to the same path."""
    n = indptr.size - 1
    dist = np.full(n, np.inf)
    pred = np.full(n, -1, np.int64)
    key = np.empty(n)  # the heap: distances and cells
    cell = np.empty(n, np.int64)
    slot = np.full(n, -1, np.int64)  # each cell's place in the heap, -1 when not in it
    dist[s] = 0.0
    key[0], cell[0], slot[s] = 0.0, s, 0
    size = 1
    while size:
        d, v = key[0], cell[0]
        slot[v] = -1
        size -= 1
        if size:
            _sift_down(key, cell, slot, size, key[size], cell[size])
        if v == g:
            break
        for k in range(indptr[v], indptr[v + 1]):
            u = dst[k]
            du = d + weight[k]
            if dist[u] > du:  # never true of a settled cell: the distances settled only grow
                dist[u] = du
                pred[u] = v
                if slot[u] < 0:
                    slot[u] = size
                    size += 1
                _sift_up(key, cell, slot, slot[u], du, u)
    if not dist[g] < np.inf:
        return np.inf, np.empty(0, np.int64)
    count, v = 1, g
    while v != s:
        v = pred[v]
        count += 1
    nodes = np.empty(count, np.int64)
    v = g
    for k in range(count - 1, -1, -1):
        nodes[k] = v
        v = pred[v]
    return dist[g], nodes


@numba.njit(cache=True, inline="always")
def _before(d1, v1, d2, v2):
    return d1 < d2 or (d1 == d2 and v1 > v2)


@numba.njit(cache=True)
def _sift_up(key, cell, slot, k, d, v):
    """Put (d, v) at place ``k`` of the heap and move it up to where it belongs."""
    while k > 0:
        parent = (k - 1) // 4
        if not _before(d, v, key[parent], cell[parent]):
            break
        key[k], cell[k] = key[parent], cell[parent]
        slot[cell[k]] = k
        k = parent
    key[k], cell[k] = d, v
    slot[v] = k


@numba.njit(cache=True)
def _sift_down(key, cell, slot, size, d, v):
    """Put (d, v) at the root of the heap of ``size`` entries and move it down to where it
    belongs."""
    k = 0
    while True:
        first = 4 * k + 1
        if first >= size:
            break
        child = first
        for c in range(first + 1, min(first + 4, size)):
            if _before(key[c], cell[c], key[child], cell[child]):
                child = c
        if not _before(key[child], cell[child], d, v):
            break
        key[k], cell[k] = key[child], cell[child]
        slot[cell[k]] = k
        k = child
    key[k], cell[k] = d, v
    slot[v] = k


# -- the stage -------------------------------------------------------------------------------------
def find_corridors(scenario, options: RouteOptions = RouteOptions()) -> RouteStage:
    """Up to ``options.corridors`` diverse corridors from start to goal, cheapest first."""
    grid = build_grid(scenario, options)
    start = np.array([scenario.start.x, scenario.start.y])
    goal = np.array([scenario.goal.x, scenario.goal.y])
    axis = _unit(goal - start)
    graph = build_graph(grid, axis)
    s = np.ravel_multi_index(grid.index(*start), grid.shape)
    g = np.ravel_multi_index(grid.index(*goal), grid.shape)
    side = grid.side
    weight = graph.weight.copy()
    stage = RouteStage()
    searched = 0  # corridors found by the penalised search itself
    for _ in range(2 * options.corridors):
        nodes, _cost = _shortest(graph, weight, s, g)
        if not nodes:
            break
        penalised = bool(stage.corridors)  # the first search is the unpenalised optimum
        searched += _add_corridor(stage, graph, grid, nodes, (start, goal, axis), options)
        if options.tube and penalised:
            straight = _within_tube(graph, grid, nodes, options.tube * side, s, g)
            _add_corridor(stage, graph, grid, straight, (start, goal, axis), options)
        if searched == options.corridors:
            break
        band = _cells_near(grid, nodes, options.band * side)
        weight = np.where(band[graph.src], 2 * weight, weight)
    if not stage.corridors:
        stage.blocked = blocked_report(scenario, grid, graph, s, axis)
    elif options.tangent_circles:
        _add_tangent_corridor(stage, scenario, grid, (start, goal, axis), options)
    return stage


TANGENT_INFLATE = 1e-4  # of the longer side: how far off the circles the tangent path runs


def _add_tangent_corridor(stage: RouteStage, scenario, grid: Grid, ends, options) -> None:
    """Append the shortest path around every no-fly zone and threat circle
    (:func:`planner.tangents.tangent_path`) as a corridor, when it is more than
    ``tangent_gain`` shorter than the cheapest corridor's graph cost (less is the grid's own
    overhead, see the module docstring), runs forwards along the start-goal axis (the
    genotype's order) and crosses no terrain wall.  It
    may follow a corridor already found: on ``defended-1502`` the grid's second corridor takes
    the same gap, 7 km from it on average, through the threats (graph cost 951 against 572).
    Threat circles that hold the start or the goal are left out.  Among more than
    ``tangent_circles`` circles the tangents of each go to its ``tangent_neighbours`` nearest
    only (the graph grows as the square of the pairs); 0 neighbours gives such a scenario no
    tangent corridor."""
    start, goal, axis = ends
    items = (*scenario.no_fly_zones, *scenario.radars, *scenario.artillery)
    circles = np.array([[c.x, c.y, c.radius] for c in items], dtype=float).reshape(-1, 3)
    holds = np.zeros(len(circles), bool)
    for end in (start, goal):
        holds |= np.hypot(*(circles[:, :2] - end).T) <= circles[:, 2]
    circles = circles[~holds]
    neighbours = None if len(circles) <= options.tangent_circles else options.tangent_neighbours
    if neighbours == 0:
        return
    b = scenario.bounds
    line = tangent_path(start, goal, circles, TANGENT_INFLATE * grid.side, neighbours, (b.x, b.y))
    if line is None:
        return
    length = float(np.hypot(*np.diff(line, axis=0).T).sum())
    if length * (1 + options.tangent_gain) >= min(stage.graph_costs):
        return
    if not _forward_and_open(line, grid, axis):
        return
    stage.tangent = len(stage.corridors)
    stage.tangent_exact = neighbours is None
    stage.corridors.append(line)
    stage.graph_costs.append(length)


def _forward_and_open(line: np.ndarray, grid: Grid, axis: np.ndarray) -> bool:
    """Whether ``line``'s turns from the one furthest back along ``axis`` to the one furthest
    on come in order along it (none more than a cell behind one before it) and it crosses no
    terrain wall (read every quarter cell).

    The genotype orders its free points along the axis, not the fixed ends, so the way from the
    start to the turn furthest back, and from the turn furthest on into the goal, may run back:
    on a generated ``dir-S-3401`` the threat-free way (704 long, against 1055 for the grid's
    cheapest corridor, which cuts through the threats) climbs over an artillery circle whose
    top lies 5.6 km behind the start, and the best path known flies it.  Round a boxed start
    the way runs back 75-87 km, in an arc, before it turns forward: while the samples were
    even in the spline parameter such a U-turn lost every race to a corridor through the
    threats, which a few long legs crossed cheaply, and an earlier rule (no turn behind the
    furthest so far) kept it out.  With the samples even along the curve the U-turn is the
    best way known on the suite's ``boxed-1`` (996.4 against 1066 through the artillery)."""
    along = line[1:-1] @ axis
    if len(along):
        back, on = int(np.argmin(along)), int(np.argmax(along))
        middle = along[back : on + 1]
        if back > on or (np.maximum.accumulate(middle) - middle > grid.cell).any():
            return False
    steps = np.hypot(*np.diff(line, axis=0).T)
    s = np.r_[0.0, np.cumsum(steps)]
    at = np.arange(0.0, s[-1], grid.cell / 4)
    xy = np.column_stack([np.interp(at, s, line[:, 0]), np.interp(at, s, line[:, 1])])
    ny, nx = grid.shape
    i = np.clip(((xy[:, 0] - grid.x0) // grid.cell).astype(int), 0, nx - 1)
    j = np.clip(((xy[:, 1] - grid.y0) // grid.cell).astype(int), 0, ny - 1)
    return not grid.terrain[j, i].any()


def _add_corridor(stage: RouteStage, graph: Graph, grid: Grid, nodes, ends, options) -> bool:
    """Append the cell path ``nodes`` to ``stage`` as a corridor (pulled taut) unless it
    duplicates one already there; whether it was added."""
    start, goal, axis = ends
    j, i = np.unravel_index(np.array(nodes), grid.shape)
    line = _with_ends(grid.centres(j, i), start, goal, axis)
    if options.taut:
        line = pull_taut(line, grid)
    if any(_mean_distance(line, c) < options.duplicate * grid.side for c in stage.corridors):
        return False
    stage.corridors.append(line)
    stage.graph_costs.append(float(graph.weight[graph.edges(np.array(nodes))].sum()))
    return True


def _within_tube(graph: Graph, grid: Grid, nodes: list[int], width: float, s, g) -> list[int]:
    """The cheapest path under the unpenalised weights among the cells within ``width`` of
    ``nodes``: the corridor the penalised search found, without the detours that the penalty
    alone put in it."""
    tube = _cells_near(grid, nodes, width)
    weight = np.where(tube[graph.src] & tube[graph.dst], graph.weight, np.inf)
    return _shortest(graph, weight, s, g)[0] or nodes


def _cells_near(grid: Grid, nodes, width: float) -> np.ndarray:
    """(cells,) whether each cell's centre is within ``width`` of a cell of the path ``nodes``."""
    on = np.zeros(grid.shape, bool)
    on[np.unravel_index(np.array(nodes), grid.shape)] = True
    return (ndimage.distance_transform_edt(~on) * grid.cell <= width).ravel()


def blocked_report(scenario, grid: Grid, graph: Graph, s: int, axis: np.ndarray) -> dict:
    """Which walls close the way (``no_fly``, ``terrain`` or both together) and where: the
    reachable point that gets furthest towards the goal."""
    reach = np.isfinite(dijkstra(graph.matrix(graph.weight), indices=s, limit=np.inf))
    j, i = np.unravel_index(np.flatnonzero(reach), grid.shape)
    xy = grid.centres(j, i)
    k = int(np.argmax(xy @ axis))
    closes = []
    for name, walls in (("no_fly", grid.no_fly), ("terrain", grid.terrain)):
        alone = Grid(grid.x0, grid.y0, grid.cell, grid.shape, walls, ~walls & walls, grid.density)
        other = build_graph(alone, axis)
        g = np.ravel_multi_index(grid.index(scenario.goal.x, scenario.goal.y), grid.shape)
        if not np.isfinite(dijkstra(other.matrix(other.weight), indices=s)[g]):
            closes.append(name)
    constraint = closes[0] if len(closes) == 1 else "no_fly+terrain"
    walls = {
        "no_fly": "no-fly zones",
        "terrain": "terrain above the ceiling",
        "no_fly+terrain": "no-fly zones and terrain above the ceiling together",
    }[constraint]
    x, y = (float(c) for c in xy[k])
    message = (
        f"no feasible path: {walls} close every way forward to the goal; the furthest "
        f"reachable point towards it is near ({x:.6g}, {y:.6g}) {scenario.unit}"
    )
    enclosed = _enclosed_end(scenario, grid)
    if enclosed:
        end, (x, y) = enclosed
        message = (
            f"no feasible path: {walls} enclose the {end} at ({x:.6g}, {y:.6g}) "
            f"{scenario.unit}; no way leads to it from any side"
        )
    return {"constraint": constraint, "x": x, "y": y, "message": message}


def _enclosed_end(scenario, grid: Grid):
    """``(name, (x, y))`` of the start or the goal when the walls ring it in: its open cells,
    joined in every direction, neither reach the other end nor the edge of the bounds.  None
    otherwise: a wall from edge to edge cuts the map in two rather than enclosing an end, and
    ends that share open ground are kept apart only by the forward-only edges."""
    labels, _ = ndimage.label(~grid.wall, structure=np.ones((3, 3)))
    edge = set(np.unique(np.r_[labels[0], labels[-1], labels[:, 0], labels[:, -1]]).tolist())
    ends = {
        "goal": (scenario.goal.x, scenario.goal.y),
        "start": (scenario.start.x, scenario.start.y),
    }
    label = {name: int(labels[grid.index(*xy)]) for name, xy in ends.items()}
    if label["start"] == label["goal"] != 0:
        return None
    for name, xy in ends.items():
        if label[name] == 0 or label[name] not in edge:
            return name, xy
    return None


def pull_taut(line: np.ndarray, grid: Grid) -> np.ndarray:
    """``line`` with runs of its vertices replaced by straight shortcuts: from each kept
    vertex, the furthest later vertex whose straight segment crosses no wall cell and costs
    (length times one plus the threat density, read every half cell) no more than the stretch
    of ``line`` it replaces.  The grid's 16 directions make a corridor zigzag where the best
    path runs straight at another angle, and a zigzag next to a threat dip into it."""
    line = np.ascontiguousarray(line, dtype=float)
    keep = _taut_keep(line, grid.wall, grid.density, grid.x0, grid.y0, grid.cell)
    return line[keep]


@numba.njit(cache=True)
def _taut_keep(line, wall, density, x0, y0, cell):
    n = line.shape[0]
    along = np.zeros(n)
    for k in range(n - 1):
        along[k + 1] = along[k] + _segment_cost(line[k], line[k + 1], None, density, x0, y0, cell)
    slack = 1e-9 * along[n - 1]
    keep = [0]
    k = 0
    while k < n - 1:
        nxt = k + 1  # the next vertex is always kept if nothing further is
        for m in range(n - 1, k + 1, -1):  # the furthest that will do
            c = _segment_cost(line[k], line[m], wall, density, x0, y0, cell)
            if c <= along[m] - along[k] + slack:
                nxt = m
                break
        keep.append(nxt)
        k = nxt
    return np.array(keep)


@numba.njit(cache=True)
def _segment_cost(a, b, wall, density, x0, y0, cell):
    """Model cost of the straight segment a -> b read every half cell (at least at its
    midpoint), or infinity if it crosses a cell of ``wall`` (None: walls not checked)."""
    ny, nx = density.shape
    step = cell / 2
    dx, dy = b[0] - a[0], b[1] - a[1]
    length = math.hypot(dx, dy)
    total, count, m = 0.0, 0, 0
    while True:
        frac = (m + 0.5) * step / max(length, 1e-300)
        if m == 0:
            frac = min(frac, 0.5)
        elif frac > 1.0:
            break
        # floor division, as Grid.index: on a cell boundary floor(p / cell) can be one more
        i = min(max(int((a[0] + frac * dx - x0) // cell), 0), nx - 1)
        j = min(max(int((a[1] + frac * dy - y0) // cell), 0), ny - 1)
        if wall is not None and wall[j, i]:
            return math.inf
        total += density[j, i]
        count += 1
        m += 1
    return length * (1 + total / count)


def _with_ends(cells: np.ndarray, start, goal, axis) -> np.ndarray:
    """The cell centres of a path with its ends at the exact start and goal, without the inner
    vertices that the cells' rounding puts behind the start or beyond the goal."""
    inner = cells[1:-1]
    along = inner @ axis
    inner = inner[(along > start @ axis) & (along < goal @ axis)]
    return np.vstack([start, inner, goal])


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.hypot(*v)
    return v / n if n > 0 else np.array([1.0, 0.0])


def _mean_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Mean distance from the points of polyline ``a`` to the vertices of ``b``."""
    return float(np.sqrt(((a[:, None] - b[None]) ** 2).sum(-1)).min(1).mean())


# -- corridor -> control points -------------------------------------------------------------------
def fit_control_points(problem, line: np.ndarray, options: RouteOptions = RouteOptions(), warp=1.0):
    """The decision vector (D,) of ``problem``'s spline that follows the polyline ``line``, with
    the spline's samples ``warp`` times as far apart inside threat circles as outside."""
    n_ctrl = problem.n_free + 2
    degree = problem.basis.degree
    sc = problem.scenario
    zones = np.array([[z.x, z.y, z.radius] for z in sc.no_fly_zones]).reshape(-1, 3)
    threats = np.array([[t.x, t.y, t.radius] for t in (*sc.radars, *sc.artillery)]).reshape(-1, 3)
    uu = np.linspace(0.0, 1.0, max(4 * n_ctrl, 2 * len(line)))
    pts = _warped_targets(line, threats, warp, uu)
    B, solve = _basis(n_ctrl, degree, len(uu))
    ends = B[:, [0]] * problem.start[:2] + B[:, [-1]] * problem.goal[:2]
    lo, hi = problem.lower.reshape(-1, 3)[0], problem.upper.reshape(-1, 3)[0]
    circles = np.vstack([zones, threats])
    b = sc.bounds
    clear = options.clear * max(b.x[1] - b.x[0], b.y[1] - b.y[0])
    # how near each target point may come to each centre: a zone's radius plus ``clear``, or
    # as near as the corridor itself comes there (the tangent corridor runs through gaps
    # narrower than ``clear``); a threat's radius, or as near as the corridor itself comes
    # where it enters the circle
    near = np.hypot(*(pts[:, None] - circles[:, :2]).transpose(2, 0, 1))
    floor = np.where(
        np.arange(len(circles)) < len(zones),
        np.minimum(circles[:, 2] + clear, np.maximum(near, circles[:, 2])),
        np.minimum(circles[:, 2], near),
    )
    axis = _unit(problem.goal[:2] - problem.start[:2])
    fit = functools.partial(
        _repaired_fit, pts, ends, B, solve, circles, floor, axis, clear, lo[:2], hi[:2], options
    )
    free_xy = fit(0)
    if len(zones) and _enters(B[:, 1:-1] @ free_xy + ends, zones):
        free_xy = fit(len(zones))  # it crossed over a zone: keep to the corridor's side
    z = _altitudes(problem, free_xy, options)
    return np.column_stack([free_xy, z]).ravel()


def _repaired_fit(pts, ends, B, solve, circles, floor, axis, clear, lo, hi, options, sided):
    """The free points (n_free, 2) of the least-squares fit of ``pts``, in decoding order and
    in the bounds, made again up to ``options.repairs`` times with the target points moved out
    where the curve comes nearer a circle's centre than ``floor``: radially from the curve's
    point, or, for the first ``sided`` circles, from the target point's own side."""
    for _ in range(options.repairs + 1):
        free_xy = solve @ (pts - ends)
        for _ in range(3):  # the bounds can undo the order, the order the bounds
            free_xy = np.clip(_in_decoding_order(free_xy, axis, clear), lo, hi)
        # what the bounds still undo, the decoding's own sort settles, so that the repairs
        # below see the curve the run will decode
        free_xy = free_xy[np.argsort(_along(free_xy, axis), kind="stable")]
        push = _push_out(B[:, 1:-1] @ free_xy + ends, circles, floor, pts, sided)
        if not push.any():
            break
        pts = pts + push
    return free_xy


def _enters(curve: np.ndarray, zones: np.ndarray) -> bool:
    """Whether a point of ``curve`` is inside one of the circles ``zones`` (K, 3)."""
    d = np.hypot(*(curve[:, None] - zones[:, :2]).transpose(2, 0, 1))
    return bool((d < zones[:, 2]).any())


@functools.lru_cache(maxsize=16)
def _basis(n_ctrl: int, degree: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The clamped spline's design matrix at ``n`` even parameters, and the least-squares
    solver (pseudo-inverse) of its free columns: the same for every fit of a scenario."""
    u = np.linspace(0.0, 1.0, n)
    B = BSpline.design_matrix(u, clamped_knots(n_ctrl, degree), degree).toarray()
    B.flags.writeable = False
    solve = np.linalg.pinv(B[:, 1:-1])
    solve.flags.writeable = False
    return B, solve


def _in_decoding_order(free_xy: np.ndarray, axis: np.ndarray, gap: float) -> np.ndarray:
    """``free_xy`` moved along ``axis`` as little as possible (in the least-squares sense) so
    that their projections on it increase, by at least ``gap / n`` each.

    The problem decodes the free points in order of their projection on the start-goal axis
    (:mod:`planner.problem`), so a fit whose points double back along it is not the curve the
    run sees: on the generated ``metres-902`` the corridor round two artillery circles leaves
    the start sideways and back, decoding reordered its points, and the seed cut 783 m into a
    circle its fit kept clear of (artillery cost 22 051, and the corridor lost the choice).
    The small gap keeps the order strict, so that rounding cannot swap two points."""
    along = _along(free_xy, axis)
    step = gap / max(len(along), 1) * np.arange(len(along))
    if np.all(np.diff(along - step) >= 0):
        return free_xy
    fixed = isotonic_regression(along - step).x + step
    return free_xy + (fixed - along)[:, None] * axis


def _along(xy: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Projections on ``axis`` computed as the decoder's sort computes them (not by a BLAS
    product, which may round two near-equal ones the other way)."""
    return xy[:, 0] * axis[0] + xy[:, 1] * axis[1]


def _warped_targets(line, threats, warp, uu) -> np.ndarray:
    """Points of ``line`` at the spline parameters ``uu``: by arc length, except that where the
    line is inside a threat circle a unit of parameter covers ``warp`` times the ground.

    With the samples even in the spline parameter (``path.spacing: "parameter"``) a path that
    crosses a circle in fewer, longer legs pays less for the same ground.  GBSO-CR finds that
    in time (on ``dir-NE-1`` it took a corridor's radar cost from 300 to 88), but a seed fitted
    by plain arc length does not show it, and the corridor is judged by its seed.  With the
    samples even along the curve (the default) a warp no longer changes what the seed pays
    for its ground, only where its control points sit along it: the population gets the same
    corridor with its control points spread three ways."""
    seg = np.hypot(*np.diff(line, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    dense = np.union1d(arc, np.linspace(0.0, arc[-1], 2000))
    xy = np.stack([np.interp(dense, arc, line[:, 0]), np.interp(dense, arc, line[:, 1])], -1)
    inside = np.zeros(len(dense), bool)
    if len(threats) and warp != 1.0:
        d = np.hypot(*(xy[:, None] - threats[:, :2]).transpose(2, 0, 1))
        inside = (d < threats[:, 2]).any(1)
    u = np.concatenate([[0.0], np.cumsum(np.diff(dense) / np.where(inside[1:], warp, 1.0))])
    u /= max(u[-1], 1e-300)
    return np.stack([np.interp(uu, u, xy[:, 0]), np.interp(uu, u, xy[:, 1])], -1)


def _push_out(
    curve: np.ndarray, circles: np.ndarray, floor: np.ndarray, targets=None, sided: int = 0
) -> np.ndarray:
    """(n, 2) moves that take each point of ``curve`` out of the circle it is deepest in, to
    ``floor`` (n, circles), the least distance from each centre allowed there: radially from
    the curve's point, or, in the first ``sided`` circles, along the radius through the point's
    target in ``targets`` (n, 2), so that the move keeps to the target's side of the circle."""
    if not len(circles):
        return np.zeros_like(curve)
    targets = curve if targets is None else targets
    return _push_kernel(
        np.ascontiguousarray(curve, dtype=float),
        np.ascontiguousarray(circles[:, :2], dtype=float),
        np.ascontiguousarray(floor, dtype=float),
        np.ascontiguousarray(targets, dtype=float),
        sided,
    )


@numba.njit(cache=True)
def _push_kernel(curve, centres, floor, targets, sided):
    out = np.zeros_like(curve)
    for p in range(len(curve)):
        k, deepest = 0, 0.0
        for c in range(len(centres)):  # the first deepest, as numpy's argmax
            dx, dy = curve[p, 0] - centres[c, 0], curve[p, 1] - centres[c, 1]
            if abs(dx) >= floor[p, c] or abs(dy) >= floor[p, c]:
                continue  # not inside: d >= floor
            depth = floor[p, c] - max(math.hypot(dx, dy), 1e-12)
            if depth > deepest:
                k, deepest = c, depth
        if deepest <= 0.0:
            continue
        base = targets[p] if k < sided else curve[p]
        rx, ry = base[0] - centres[k, 0], base[1] - centres[k, 1]
        d = max(math.hypot(rx, ry), 1e-12)
        out[p, 0] = rx / d * deepest
        out[p, 1] = ry / d * deepest
    return out


def _altitudes(problem, free_xy: np.ndarray, options: RouteOptions) -> np.ndarray:
    sc = problem.scenario
    zlo, zhi = sc.bounds.z
    n_ctrl = problem.n_free + 2
    degree = problem.basis.degree
    ctrl = np.vstack([problem.start[:2], free_xy, problem.goal[:2]])
    B = _basis(n_ctrl, degree, 8 * problem.basis.samples)[0]
    xy = B @ ctrl
    t = problem.terrain
    # the terrain under the curve and one terrain cell either side of it
    shifts = np.array([-t.cell, 0.0, t.cell])
    h = (
        t.height(xy[:, 0, None, None] + shifts[:, None], xy[:, 1, None, None] + shifts[None, :])
        .reshape(len(xy), -1)
        .max(1)
    )
    support = B[:, 1:-1] > 0  # (samples, n_free): where each free basis function acts
    floor = np.where(support, h[:, None], -np.inf).max(0)
    z = floor + sc.uav.min_clearance + options.margin * (zhi - zlo)
    # climb limit on the control polygon, start and goal fixed
    zs = np.concatenate([[problem.start[2]], z, [problem.goal[2]]])
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(ctrl, axis=0).T))])
    rate = options.slope * math.tan(math.radians(sc.uav.max_climb_deg))
    up = np.maximum.accumulate(zs + rate * arc) - rate * arc  # no descent steeper than allowed
    down = (np.maximum.accumulate((zs - rate * arc)[::-1]) + rate * arc[::-1])[::-1]  # no climb
    return np.clip(np.maximum(up, down)[1:-1], zlo, zhi)


def route_seeds(problem, options: RouteOptions = RouteOptions()) -> RouteStage:
    """The corridors of ``problem``'s scenario and their fitted seed vectors, canonical:
    ``variants`` (corridors, warps, D), one for each of ``options.warps``, and ``seeds`` the
    first warp's."""
    stage = find_corridors(problem.scenario, options)
    if stage.corridors:
        X = np.array(
            [
                [fit_control_points(problem, c, options, w) for w in options.warps]
                for c in stage.corridors
            ]
        )
        stage.variants = problem.canonical(X.reshape(-1, X.shape[-1])).reshape(X.shape)
        stage.seeds = stage.variants[:, 0].copy()
    return stage


# -- seeding a run ---------------------------------------------------------------------------------
@dataclass
class Seeding:
    """The outcome of the stage for one run: the individual to seed (or None), what the stage
    found, the FEs it spent (counted in the run's budget) and its wall time."""

    x0: np.ndarray | None
    stage: RouteStage
    chosen: int
    evaluations: int
    runtime_s: float
    seed_costs: np.ndarray | None = None
    raced: list[dict] | None = None
    polish: dict | None = None  # set by planner.planning once the run is polished

    def document(self) -> dict:
        """The plan document's ``route_stage`` entry."""
        doc = {
            "corridors": [np.round(c, 6).tolist() for c in self.stage.corridors],
            "chosen": self.chosen,
            "raced": self.raced,
            "evaluations": self.evaluations,
            "runtime_s": round(self.runtime_s, 4),
        }
        if self.stage.blocked is not None:
            doc["blocked"] = self.stage.blocked
        return doc


def seed_run(
    problem,
    seed: int,
    max_fe: int,
    copies: int = 5,
    options: RouteOptions = RouteOptions(),
) -> Seeding:
    """Find the corridors and choose the one that seeds the run: ``copies`` individuals from
    :func:`corridor_population`.

    One corridor per population: the per-variable donors and crossover of BSO mix coordinates
    across individuals, and children of two routes never beat the seeds.  Each corridor's
    fitted seeds (one per warp, :func:`fit_control_points`) are evaluated (one FE each); the
    cheapest stands for the corridor in ``stage.seeds`` and leads its population, and the
    corridor of the cheapest seed wins.  A budget too small for every warp evaluates the first
    warp's only.

    Cost, not the feasibility rules: the corridors avoid the walls by construction, and a
    seed's violations are the fit's (a corner cut, a climb a little steep), which the run's
    epsilon comparison repairs; preferring a feasible seed picked long detours over the
    cheapest corridor.  An earlier rule let a warped seed count only if it broke the
    constraints no more than the plain fit: on the generated ``dense-401`` warped seeds cut
    deep into no-fly zones and won.  Those cuts were the decoding's reordering of the fit's
    points (see :func:`_in_decoding_order`); with the fit in decoding order they are gone
    (violations 0.14 and 0.08), and the rule only kept corridors whose warped seeds break the
    curvature limit a little from the choice (fresh sets: ``boxed-602`` 21.8 % with it, 8.8 %
    without; ``boxed-802`` 18.1 %, 11.9 %).  The choice depends on the scenario and ``seed``
    only, not on the algorithm that runs next.
    """
    t0 = time.perf_counter()
    stage = route_seeds(problem, options)
    if stage.seeds is None:
        return Seeding(None, stage, -1, 0, time.perf_counter() - t0)
    variants = stage.variants
    if variants.size // variants.shape[-1] > max_fe // 2:
        variants = variants[: max_fe // 2, :1]
    if not len(variants):  # a budget of one FE leaves nothing to choose a corridor with
        return Seeding(None, stage, -1, 0, time.perf_counter() - t0)
    k, w, d = variants.shape
    f, violation = (v.reshape(k, w) for v in problem.evaluate(variants.reshape(-1, d)))
    order = np.argsort(f, axis=1, kind="stable")
    stage.variants = np.take_along_axis(variants, order[..., None], axis=1)
    stage.seeds = stage.variants[:, 0].copy()
    f = f.min(axis=1)
    lead_violation = np.take_along_axis(violation, order[:, :1], axis=1)[:, 0]
    if stage.tangent is not None and not stage.tangent_exact and lead_violation[stage.tangent] > 0:
        f[stage.tangent] = np.inf  # a maze path its fit cannot follow (see the docstring)
        stage.tangent = None
    best = int(np.argmin(f))
    x0 = corridor_population(problem, stage, best, seed, copies)
    return Seeding(x0, stage, best, k * w, time.perf_counter() - t0, f)


def corridor_population(problem, stage: RouteStage, k: int, seed: int, copies: int) -> np.ndarray:
    """``copies`` individuals for corridor ``k``: its fitted seeds, one per warp, cheapest first,
    then copies of the cheapest moved by normal steps of 1 % of each range (drawn from
    ``seed``).  With fewer ``copies`` than warps, the cheapest seed and its moved copies.

    The warps give the run the same corridor sampled differently along it: choosing one by
    cost alone took a seed with a curvature break on ``boxed-2``, while the run with all three
    chose well (suite: ``boxed-2`` 2.72 % to 2.14 %, worst run 6.22 % to 2.67 %)."""
    v = stage.variants[k]
    if copies <= len(v):
        return seed_copies(problem, v[0], seed, copies)
    return np.vstack([v, seed_copies(problem, v[0], seed, copies - len(v) + 1)[1:]])


def seed_copies(problem, x: np.ndarray, seed: int, copies: int) -> np.ndarray:
    """``x`` and ``copies - 1`` copies of it moved by normal steps of 1 % of each range."""
    rng = np.random.default_rng([seed, 11])
    noise = 0.01 * (problem.upper - problem.lower) * rng.standard_normal((copies - 1, len(x)))
    return np.vstack([x, problem.canonical(np.clip(x + noise, problem.lower, problem.upper))])
