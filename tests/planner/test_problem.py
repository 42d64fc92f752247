import math

import numpy as np
import pytest
from scipy.interpolate import BSpline
from uavplan.planner.errors import UserError
from uavplan.planner.path import clamped_knots
from uavplan.planner.problem import SLOPE, TERMS, PathProblem, block_max, inside_length
from uavplan.planner.scenario import load_scenario, parse_scenario

from .conftest import flat_scenario
from .reference_terms import leg_terrain_depths


def terms(problem, pos, d1=None, d2=None) -> dict:
    """The kernel's terms for one hand-made sampled curve."""
    pos = np.asarray(pos, dtype=float)[None]
    d1 = np.ones_like(pos) if d1 is None else np.asarray(d1, dtype=float)[None]
    d2 = np.zeros_like(pos) if d2 is None else np.asarray(d2, dtype=float)[None]
    return dict(zip(TERMS, problem.sampled_terms(pos, d1, d2)[0], strict=True))


LINE = [[-2, 0, 1], [-1, 0, 1], [0, 0, 1], [1, 0, 1], [2, 0, 1]]


def radar_problem(reading=None, **radar):
    path = {"control_points": 3, "samples": 5}
    if reading:
        path["threat_distance"] = reading
    return PathProblem(parse_scenario(flat_scenario(radars=[radar], path=path)))


def test_radar_through_the_centre_by_segment():
    # legs [-2,-1], [-1,0], [0,1], [1,2]: nearest points at d = 1, 0, 0, 1 -> 2 + 2 sqrt(5),
    # summed over the 4 legs (samples - 1), times the weight 2
    p = radar_problem(x=0, y=0, radius=math.sqrt(5), weight=2.0)
    t = terms(p, LINE)
    assert t["radar"] == pytest.approx(2 * (4 + 2 * math.sqrt(5)))
    assert t["artillery"] == 0 and t["length"] == pytest.approx(4.0)


def test_radar_through_the_centre_by_sample_point():
    # sqrt(5 - d^2) at d = 2, 1, 0, 1, 2: 1 + 2 + sqrt(5) + 2 + 1, times the weight 2
    p = radar_problem("sample", x=0, y=0, radius=math.sqrt(5), weight=2.0)
    assert terms(p, LINE)["radar"] == pytest.approx(2 * (6 + math.sqrt(5)))


def test_a_leg_crossing_a_circle_between_two_samples_is_not_free():
    # every sample is 0.6 or more from (0.5, 0.3), outside the radius 0.5; the leg (0,0)-(1,0)
    # passes at 0.3: sqrt(0.25 - 0.09) = 0.4
    pos = np.asarray(LINE, float)
    assert np.all(np.hypot(pos[:, 0] - 0.5, pos[:, 1] - 0.3) > 0.5)
    assert terms(radar_problem(x=0.5, y=0.3, radius=0.5), LINE)["radar"] == pytest.approx(0.4)
    assert terms(radar_problem("sample", x=0.5, y=0.3, radius=0.5), LINE)["radar"] == 0
    assert inside_length(pos, np.array([[0.5, 0.3, 0.5]])) == pytest.approx(0.8)


def test_artillery_by_segment_counts_the_nearest_point_of_each_leg():
    p = PathProblem(parse_scenario(flat_scenario(artillery=[{"x": 2, "y": 0.6, "radius": 1.0}])))
    # only the leg (1,0)-(2,0) comes within 1: nearest (2, 0) at d = 0.6 -> 0.8
    assert terms(p, LINE)["artillery"] == pytest.approx(0.8)


def test_threat_distance_is_validated():
    with pytest.raises(UserError, match="path.threat_distance"):
        parse_scenario(flat_scenario(path={"threat_distance": "centre"}))


def test_climb_at_a_known_angle():
    p = PathProblem(parse_scenario(flat_scenario()))  # theta_max = 30 deg
    rise = math.tan(math.radians(40))
    pos = [[-2 + i, 0, 1 + i * rise] for i in range(5)]
    t = terms(p, pos)
    assert t["climb"] == pytest.approx(4 * math.radians(10))
    assert t["length"] == pytest.approx(4 / math.cos(math.radians(40)))
    # a dive counts the same
    assert terms(p, pos[::-1])["climb"] == pytest.approx(4 * math.radians(10))


def ridge_problem(cells: dict[tuple[int, int], float], cell=1.0, origin=(-10, -10), n=20):
    heights = [[0.0] * n for _ in range(n)]
    for (j, i), h in cells.items():
        heights[j][i] = h
    grid = {"type": "grid", "origin": list(origin), "cell": cell, "heights": heights}
    return PathProblem(parse_scenario(flat_scenario(terrain=grid)))


def test_terrain_violation_is_the_depth_below_clearance():
    p = ridge_problem({(10, 10): 1.5})  # the cell [0, 1) x [0, 1)
    # the sample (0, 0, 1) sits in that cell: 1.5 + 0.1 - 1 = 0.6.  The leg before it only
    # touches the cell's edge at its end; each leg owns its start, so the depth counts once.
    assert terms(p, LINE)["terrain"] == pytest.approx(0.6)


def test_a_leg_dipping_into_a_ridge_between_two_samples_is_infeasible():
    # cells of 0.25: the ridge [0.5, 0.75) x [0, 0.25) lies between the samples at x = 0 and 1;
    # the leg climbs from z 1 to 2, so it is lowest where it enters the ridge, at z 1.5
    p = ridge_problem({(40, 42): 1.7}, cell=0.25, n=80)
    pos = [[-2, 0.1, 1], [-1, 0.1, 1], [0, 0.1, 1], [1, 0.1, 2], [2, 0.1, 2]]
    heights_at_samples = p.terrain.height(np.array(pos)[:, 0], np.array(pos)[:, 1])
    assert np.all(heights_at_samples == 0)
    assert terms(p, pos)["terrain"] == pytest.approx(1.7 + 0.1 - 1.5)


def test_terrain_counts_the_worst_cell_of_each_leg_once():
    # two ridge cells on the leg (0,0)-(1,0) (cells of 0.25): the higher one decides
    p = ridge_problem({(40, 41): 1.2, (40, 42): 1.4}, cell=0.25, n=80)
    assert terms(p, LINE)["terrain"] == pytest.approx(1.4 + 0.1 - 1)


def test_terrain_on_legs_agrees_with_an_exact_cut_on_random_grids():
    rng = np.random.default_rng(7)
    for trial in range(30):
        nx, ny = rng.integers(1, 40, size=2)  # beyond one 8-cell tile: the coarse test skips
        cell = rng.uniform(0.2, 2.0)
        heights = rng.uniform(0, 3, size=(ny, nx))
        if trial % 3 == 0:
            heights[rng.integers(ny), :] = 6.0  # a wall: legs often cross it between samples
        origin = rng.uniform(-6, 0, size=2)
        grid = {
            "type": "grid",
            "origin": origin.tolist(),
            "cell": cell,
            "heights": heights.tolist(),
        }
        doc = flat_scenario(
            terrain=grid, start={"x": -5, "y": 0, "z": 9}, goal={"x": 5, "y": 0, "z": 9}
        )
        p = PathProblem(parse_scenario(doc))
        # legs that run beyond the matrix too, where points take the edge cell
        pos = np.column_stack([rng.uniform(-10, 10, (6, 2)), rng.uniform(0, 7, 6)])
        expected = leg_terrain_depths(pos, (heights, *origin, cell), 0.1).sum()
        assert terms(p, pos)["terrain"] == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_no_fly_counts_a_leg_that_clips_a_zone_between_samples():
    p = PathProblem(
        parse_scenario(flat_scenario(no_fly_zones=[{"x": 0.5, "y": 0.3, "radius": 0.4}]))
    )
    # every sample is > 0.4 from (0.5, 0.3); the leg (0,0)-(1,0) passes at 0.3
    pos = np.asarray(LINE, float)
    assert np.all(np.hypot(pos[:, 0] - 0.5, pos[:, 1] - 0.3) > 0.4)
    assert terms(p, LINE)["no_fly"] == pytest.approx(0.1)


def test_curvature_of_a_spline_laid_on_a_circle():
    radius = 3.0
    doc = flat_scenario(
        start={"x": radius, "y": 0, "z": 1},
        goal={"x": -radius, "y": 0, "z": 1},
        uav={"max_curvature": 0.01, "max_climb_deg": 30, "min_clearance": 0.1},
        path={"control_points": 30, "samples": 200},
    )
    p = PathProblem(parse_scenario(doc))
    # least-squares control points of a half circle, then the kernel's analytic curvature
    u = np.linspace(0, 1, 400)
    from uavplan.planner.path import SplineBasis

    dense = SplineBasis.build(32, 400)
    circle = np.stack([radius * np.cos(np.pi * u), radius * np.sin(np.pi * u), np.ones_like(u)], 1)
    ctrl = np.linalg.lstsq(dense.values, circle, rcond=None)[0]
    pos, d1, d2 = p.basis.evaluate(ctrl[None])
    speed = np.linalg.norm(d1[0], axis=1)
    curvature = np.linalg.norm(np.cross(d1[0], d2[0]), axis=1) / speed**3
    np.testing.assert_allclose(curvature[5:-5], 1 / radius, rtol=0.01)
    excess = terms(p, pos[0], d1[0], d2[0])["curvature"]
    assert excess == pytest.approx(np.sum(curvature - 0.01), rel=1e-9)


def dense_curvature(ctrl, points=200_001):
    """The curvature of the clamped cubic spline of ``ctrl`` at ``points`` even parameters."""
    spline = BSpline(clamped_knots(len(ctrl), 3), ctrl, 3)
    u = np.linspace(0, 1, points)
    d1, d2 = spline(u, 1), spline(u, 2)
    return np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3


def test_a_turn_between_samples_breaks_the_curvature_limit():
    # a V whose apex is three control points 0.3 apart: the spline turns on a radius of 0.35
    # (limit 2) between the 4 samples, each of which reads a curvature within the limit
    p = PathProblem(parse_scenario(flat_scenario(path={"control_points": 5, "samples": 4})))
    x = np.array([[-2.5, 1.5, 1], [-0.3, 3, 1], [0, 3, 1], [0.3, 3, 1], [2.5, 1.5, 1]]).ravel()
    ctrl = p.control_points(x[None])[0]
    peak = dense_curvature(ctrl).max()
    assert peak == pytest.approx(2.8315, abs=1e-4)
    assert terms(p, *(a[0] for a in p.basis.evaluate(ctrl[None])))["curvature"] == 0
    # the apex's two spans each peak at `peak`, read to 0.1 % (a breach's size more loosely)
    found, at = p.span_peaks(ctrl)
    np.testing.assert_allclose(found[1:3], peak, rtol=1e-3)
    assert at[1] < 0.5 < at[2]
    excess = dict(zip(TERMS, p.terms(x[None])[0], strict=True))["curvature"]
    assert 2 * (peak / 1.5 - 0.5) <= excess <= 2 * (peak - 0.5) + 1e-9
    assert p.evaluate(x[None])[1][0] == pytest.approx(excess)


def test_span_peaks_are_the_highest_curvature_of_random_splines():
    p = PathProblem(load_scenario())
    for x in p.sample(20, np.random.default_rng(11)):
        ctrl = p.control_points(x[None])[0]
        found, at = p.span_peaks(ctrl)
        dense = dense_curvature(ctrl)
        assert found.max() >= dense.max() * (1 - 1e-3)
        k = int(np.argmax(found))
        u = np.linspace(0, 1, len(dense))
        near = dense[np.abs(u - at[k]) < 1e-3]  # it is a curvature the spline has, where it says
        assert found[k] <= near.max() * (1 + 1e-3)


def dense_slope(ctrl, points=200_001):
    """The climb or dive slope |dz| / |dxy| of the spline of ``ctrl`` at even parameters."""
    d1 = BSpline(clamped_knots(len(ctrl), 3), ctrl, 3)(np.linspace(0, 1, points), 1)
    return np.abs(d1[:, 2]) / np.hypot(d1[:, 0], d1[:, 1])


def test_span_slopes_are_the_steepest_tangents_of_random_splines():
    p = PathProblem(load_scenario())
    for x in p.sample(20, np.random.default_rng(13)):
        ctrl = p.control_points(x[None])[0]
        found, at = p.span_peaks(ctrl, kind=SLOPE)
        dense = dense_slope(ctrl)
        assert found.max() >= dense.max() * (1 - 1e-3)
        k = int(np.argmax(found))
        near = dense[np.abs(np.linspace(0, 1, len(dense)) - at[k]) < 1e-3]
        assert found[k] <= near.max() * (1 + 1e-3)


def test_the_climb_term_is_zero_exactly_when_every_tangent_keeps_the_limit():
    base = PathProblem(load_scenario())
    for x in base.sample(12, np.random.default_rng(14)):
        steepest = np.degrees(np.arctan(dense_slope(base.control_points(x[None])[0]).max()))
        for limit, broken in ((steepest + 0.05, False), (steepest - 0.05, True)):
            doc = load_scenario().model_dump(mode="json")
            doc["uav"]["max_climb_deg"] = limit
            p = PathProblem(parse_scenario(doc))
            assert (p.terms(x[None])[0][TERMS.index("climb")] > 0) == broken, (limit, steepest)


def test_the_curvature_term_is_zero_exactly_when_the_spline_keeps_the_limit():
    base = PathProblem(load_scenario())
    for x in base.sample(12, np.random.default_rng(12)):
        ctrl = base.control_points(x[None])[0]
        peak = dense_curvature(ctrl).max()
        for limit, broken in ((peak * 1.01, False), (peak / 1.003, True)):
            doc = load_scenario().model_dump(mode="json")
            doc["uav"]["max_curvature"] = limit
            p = PathProblem(parse_scenario(doc))
            curvature = p.terms(x[None])[0][TERMS.index("curvature")]
            assert (curvature > 0) == broken, (limit, peak)


def test_population_at_once_equals_single_rows():
    p = PathProblem(load_scenario())
    X = p.sample(17, np.random.default_rng(3))
    f, v = p.evaluate(X)
    single = np.array([p.evaluate(x[None]) for x in X])[:, :, 0]
    np.testing.assert_array_equal(f, single[:, 0])
    np.testing.assert_array_equal(v, single[:, 1])


def test_decode_is_a_clamped_spline_from_start_to_goal_in_order():
    p = PathProblem(load_scenario())
    X = p.sample(6, np.random.default_rng(1))
    ctrl = p.control_points(X)
    pos, _, _ = p.curve(X)
    np.testing.assert_allclose(pos[:, 0], np.broadcast_to(p.start, (6, 3)), atol=1e-9)
    np.testing.assert_allclose(pos[:, -1], np.broadcast_to(p.goal, (6, 3)), atol=1e-9)
    along = (ctrl[:, 1:-1, :2] - p.start[:2]) @ (p.goal - p.start)[:2]
    assert np.all(np.diff(along, axis=1) >= 0)
    assert pos.shape == (6, 100, 3)


def test_canonical_keeps_costs_and_stores_route_order():
    p = PathProblem(load_scenario())
    rng = np.random.default_rng(4)
    X = rng.uniform(p.lower, p.upper, size=(9, p.dim))
    C = p.canonical(X)
    np.testing.assert_array_equal(np.array(p.evaluate(C)), np.array(p.evaluate(X)))
    np.testing.assert_array_equal(p.canonical(C), C)
    along = (C.reshape(9, -1, 3)[..., :2] - p.start[:2]) @ (p.goal - p.start)[:2]
    assert np.all(np.diff(along, axis=1) >= 0)
    S = p.sample(5, rng)
    np.testing.assert_array_equal(p.canonical(S), S)
    assert p.canonical(X[:0]).shape == (0, p.dim) and p.sample(0, rng).shape == (0, p.dim)


def test_initial_population_is_above_terrain_and_in_bounds():
    p = PathProblem(load_scenario())
    X = p.sample(50, np.random.default_rng(2))
    assert np.all((X >= p.lower) & (X <= p.upper))
    pts = X.reshape(50, -1, 3)
    ground = p.terrain.height(pts[..., 0], pts[..., 1]) + p.scenario.uav.min_clearance
    assert np.all(pts[..., 2] >= ground - 1e-12)


def test_exposure_is_exact_and_sampling_independent():
    circles = np.array([[0.0, 0.0, 1.0], [0.5, 0.0, 1.0]])  # overlapping: union is [-1, 1.5]
    for n in (2, 7, 101):
        path = np.stack([np.linspace(-3, 3, n), np.zeros(n), np.zeros(n)], 1)
        assert inside_length(path, circles) == pytest.approx(2.5)
    # a climbing segment counts its 3D length
    path = np.array([[-2.0, 0, 0], [2.0, 0, 4.0]])
    assert inside_length(path, circles[:1]) == pytest.approx(2 * math.sqrt(2))


def test_tile_maxima_cover_every_cell_of_ragged_edges():
    rng = np.random.default_rng(8)
    for ny, nx in ((1, 1), (3, 17), (16, 8), (29, 41)):
        h = rng.normal(size=(ny, nx))
        tiles = block_max(h, 3)
        assert tiles.shape == (-(-ny // 8), -(-nx // 8))
        for j in range(ny):
            for i in range(nx):
                assert tiles[j // 8, i // 8] >= h[j, i]
        for (tj, ti), top in np.ndenumerate(tiles):
            assert top == h[8 * tj : 8 * tj + 8, 8 * ti : 8 * ti + 8].max()


def racing_and_spread(spacing: str):
    """Start (-5, 0, 1) to goal (5, 0, 1), radar at (0, 0.3) of radius 1; at 11 samples evenly
    spaced the legs are [-5, -4] ... [4, 5]: only [-1, 0] and [0, 1] come within 1 (at 0.3),
    2 sqrt(1 - 0.09); the next ones are 1.04 away.  Two straight paths: control points spread
    evenly, and bunched by the start, so that the curve races through the circle."""
    path = {"control_points": 3, "samples": 11, "spacing": spacing}
    doc = flat_scenario(radars=[{"x": 0, "y": 0.3, "radius": 1.0}], path=path)
    spread = [-2.5, 0, 1, 0, 0, 1, 2.5, 0, 1]
    bunched = [-4.9, 0, 1, -4.8, 0, 1, -4.7, 0, 1]
    return PathProblem(parse_scenario(doc)), np.array([spread, bunched], float)


def test_even_arc_reading_depends_on_the_shape_not_the_parameterisation():
    p, X = racing_and_spread("parameter")
    even = p.even_arc_terms(X)
    assert even[:, 0] == pytest.approx([2 * math.sqrt(0.91)] * 2)
    assert even[:, 1] == pytest.approx([0, 0])
    assert even[:, 2] == pytest.approx([10, 10])
    paper = p.terms(X)
    assert paper[1, 0] < 0.65 * paper[0, 0]  # samples even in u: the racing pays less
    assert paper[:, 2] == pytest.approx([10, 10])


def test_samples_even_by_arc_length_make_the_racing_path_pay_for_its_ground():
    # the samples are even to ARC_RTOL (1 %) of a leg: a sample e off x = 0 moves the legs'
    # nearest point to the radar by e, and the term by about e^2 / 2
    p, X = racing_and_spread("arc")
    pos, d1, _ = p.curve(X)
    np.testing.assert_allclose(pos[:, :, 0], np.tile(np.linspace(-5, 5, 11), (2, 1)), atol=0.01)
    assert (d1[:, :, 0] > 0).all()
    terms = p.terms(X)
    assert terms[:, 0] == pytest.approx([2 * math.sqrt(0.91)] * 2, abs=1e-4)
    assert terms[:, 2] == pytest.approx([10, 10], rel=1e-12)
    np.testing.assert_allclose(p.even_arc_terms(X), terms[:, :3], atol=1e-4)


def test_samples_even_by_arc_length_lie_on_the_curve_with_its_derivatives():
    """Random splines of the shipped scenario, loops and cusps included: the arc is read off
    the chords of the curve at ``samples`` even parameters, and from the last of those before
    it each sample's chord is the length still wanted, to 1 % of that table chord; every
    sample is on the curve, with the spline's own derivatives there."""
    p = PathProblem(load_scenario("paper-table3"))
    assert p.scenario.path.spacing == "arc"
    X = p.sample(8, np.random.default_rng(5))
    pos, d1, d2 = p.curve(X)
    n = p.basis.samples
    grid = np.linspace(0, 1, n)
    for k, x in enumerate(X):
        ctrl = p.control_points(x[None])[0]
        spline = BSpline(clamped_knots(len(ctrl), 3), ctrl, 3)
        table = spline(grid)
        arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(table, axis=0), axis=1))])
        want = arc[-1] * grid
        before = np.clip(np.searchsorted(arc, want, side="left") - 1, 0, n - 2)
        chord = np.linalg.norm(pos[k] - table[before], axis=1)
        np.testing.assert_array_less(
            np.abs(chord - (want - arc[before]))[1:-1], 0.01 * np.diff(arc)[before][1:-1] + 1e-9
        )
        for j in (1, 17, 50, 83, n - 2):
            u = _parameter_of(spline, pos[k, j], (before[j] + 0.5) / (n - 1))
            np.testing.assert_allclose(spline(u), pos[k, j], atol=1e-6)
            np.testing.assert_allclose(spline(u, 1), d1[k, j], rtol=1e-6, atol=1e-6)
            np.testing.assert_allclose(spline(u, 2), d2[k, j], rtol=1e-6, atol=1e-3)


def _parameter_of(spline, point, guess):
    """The parameter near ``guess`` at which ``spline`` passes ``point`` (Newton's method)."""
    u = guess
    for _ in range(50):
        r, d = spline(u) - point, spline(u, 1)
        u -= float(r @ d) / float(d @ d)
    return u


def test_even_arc_reading_of_a_population_matches_a_row_by_row_resampling():
    p = PathProblem(load_scenario("paper-table3"))
    X = p.sample(6, np.random.default_rng(3))
    even = p.even_arc_terms(X, dense=3000)
    u = np.linspace(0, 1, 3000)
    for row, x in zip(even, X, strict=True):
        ctrl = p.control_points(x[None])[0]
        k = len(ctrl)
        dense = BSpline(clamped_knots(k, 3), np.eye(k), 3)(u) @ ctrl
        arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
        at = np.linspace(0, arc[-1], p.basis.samples)
        pos = np.stack([np.interp(at, arc, dense[:, d]) for d in range(3)], -1)
        assert terms(p, pos)["radar"] == pytest.approx(row[0])
        assert terms(p, pos)["artillery"] == pytest.approx(row[1])
        assert terms(p, pos)["length"] == pytest.approx(row[2])
