"""The route stage: corridors on the coarse graph, their fit, and seeded planning."""

import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from uavplan.planner import planning
from uavplan.planner.planning import RACE_FE, make_plan, seeded_minimize
from uavplan.planner.problem import TERMS, PathProblem
from uavplan.planner.routes import (
    Grid,
    RouteOptions,
    _in_decoding_order,
    _mean_distance,
    _push_out,
    _warped_targets,
    _within_tube,
    build_graph,
    build_grid,
    corridor_population,
    find_corridors,
    fit_control_points,
    grid_cells,
    pull_taut,
    route_seeds,
    seed_run,
)
from uavplan.planner.scenario import Scenario, load_scenario

WALL_X = 50.0
FIXTURES = Path(__file__).parent / "fixtures"


def walled(gaps=(), radars=(), plug=(), spacing="arc"):
    """100 x 60 km, flat, start (10, 30), goal (90, 30); a wall of no-fly zones across x = 50,
    zones of radius 4 every 5 km, two left out around each y in ``gaps`` (which must lie half
    way between two zones, 1.5 + 5k): a gap 7 km wide between zone edges; ``plug``: extra zones."""
    ys = np.arange(-6.0, 67.0, 5.0)
    keep = np.all([np.abs(ys - g) > 3 for g in gaps], axis=0) if gaps else np.ones(len(ys), bool)
    zones = [{"x": WALL_X, "y": float(y), "radius": 4.0} for y in ys[keep]]
    zones += [{"x": WALL_X, "y": y, "radius": 4.0} for y in plug]
    return Scenario.model_validate(
        {
            "name": "wall",
            "unit": "km",
            "bounds": {"x": [0, 100], "y": [0, 60], "z": [0, 2]},
            "start": {"x": 10, "y": 30, "z": 0.5},
            "goal": {"x": 90, "y": 30, "z": 0.5},
            "terrain": {"type": "peaks", "cell": 1.0, "peaks": []},
            "radars": [{"x": x, "y": y, "radius": r} for x, y, r in radars],
            "no_fly_zones": zones,
            "uav": {"max_curvature": 0.5, "max_climb_deg": 30, "min_clearance": 0.05},
            "path": {"control_points": 8, "samples": 100, "spacing": spacing},
        }
    )


def crossing_y(line):
    """y where the polyline crosses x = WALL_X."""
    k = int(np.argmax(line[:, 0] >= WALL_X))
    (x0, y0), (x1, y1) = line[k - 1, :2], line[k, :2]
    return y0 + (WALL_X - x0) / (x1 - x0) * (y1 - y0) if x1 != x0 else y1


def test_finds_the_gap_in_a_wall_and_its_seed_is_feasible():
    scenario = walled(gaps=[11.5])
    stage = route_seeds(PathProblem(scenario))
    assert stage.blocked is None and stage.corridors
    for line in stage.corridors:
        assert abs(crossing_y(line) - 11.5) < 3.5
        assert np.all(np.diff(line[:, 0]) >= -1e-9)  # never backwards along the axis
    problem = PathProblem(scenario)
    f, v = problem.evaluate(stage.seeds)
    assert v[0] == 0.0, problem.terms(stage.seeds[:1])
    # the straight line is 80 km; through the gap 18 km off it, a little longer
    assert 80 < f[0] < 1.1 * 2 * np.hypot(40, 18)


def test_refuses_a_closed_wall_naming_the_constraint_and_where():
    stage = find_corridors(walled())
    assert stage.corridors == [] and stage.seeds is None
    blocked = stage.blocked
    assert blocked["constraint"] == "no_fly"
    assert 40 < blocked["x"] < WALL_X and "no-fly zones" in blocked["message"]


def test_a_goal_ringed_by_zones_is_named_enclosed_at_the_goal():
    doc = walled(gaps=(31.5,)).model_dump(mode="json")
    ring = np.radians(np.arange(0, 360, 30))
    doc["no_fly_zones"] = [
        {"x": 90 + 6 * math.cos(a), "y": 30 + 6 * math.sin(a), "radius": 2.0} for a in ring
    ]
    stage = find_corridors(Scenario.model_validate(doc))
    blocked = stage.blocked
    assert blocked["constraint"] == "no_fly" and (blocked["x"], blocked["y"]) == (90, 30)
    assert "enclose the goal at (90, 30) km" in blocked["message"]
    # a wall from edge to edge encloses neither end
    assert "enclose" not in find_corridors(walled()).blocked["message"]


def test_small_circles_make_the_grid_finer_up_to_its_cap():
    # 100 km long, 2.5 cells per median radius: 15 zones of 4 km want 63 cells (the floor,
    # 200, stands); with 16 radars of 1 km the median radius is 1 km: 250 cells
    assert grid_cells(walled(), 100.0) == 200
    assert build_grid(walled()).cell == pytest.approx(0.5)
    small = [(20.0 + 4 * k, 5.0, 1.0) for k in range(16)]
    assert grid_cells(walled(radars=small), 100.0) == 250
    tiny = [(20.0 + 4 * k, 5.0, 0.2) for k in range(16)]
    assert grid_cells(walled(radars=tiny), 100.0) == 300
    assert build_grid(walled(radars=tiny)).cell == pytest.approx(100 / 300)
    assert grid_cells(walled(radars=tiny), 100.0, RouteOptions(max_cells=200)) == 200


def test_terrain_above_the_ceiling_is_a_wall():
    doc = walled().model_dump(mode="json")
    doc["no_fly_zones"] = []
    doc["terrain"]["peaks"] = [{"x": 50, "y": 30, "height": 5.0, "sx": 4, "sy": 400}]
    stage = find_corridors(Scenario.model_validate(doc))
    assert stage.blocked["constraint"] == "terrain"
    doc["terrain"]["peaks"][0]["height"] = 1.5  # below the 2 km ceiling: not a wall
    assert find_corridors(Scenario.model_validate(doc)).corridors


def test_a_defended_gap_costs_more_than_a_clear_one():
    radar = [(WALL_X, 31.5, 7.0)]
    both = walled(gaps=[31.5, 6.5], radars=radar)  # near gap on the line, defended; far gap clear
    defended_only = walled(gaps=[31.5, 6.5], radars=radar, plug=[6.5])
    chosen = find_corridors(both)
    assert abs(crossing_y(chosen.corridors[0]) - 6.5) < 3.5
    forced = find_corridors(defended_only)
    assert abs(crossing_y(forced.corridors[0]) - 31.5) < 3.5
    assert forced.graph_costs[0] > chosen.graph_costs[0]
    # and in the planner's own cost, the fitted seeds agree
    problem = PathProblem(both)
    f_clear, _ = problem.evaluate(route_seeds(problem).seeds[:1])
    f_defended, _ = problem.evaluate(route_seeds(PathProblem(defended_only)).seeds[:1])
    assert f_defended[0] > f_clear[0]
    # an unguarded near gap would be the better one
    assert abs(crossing_y(find_corridors(walled(gaps=[31.5, 6.5])).corridors[0]) - 31.5) < 3.5


def narrow_gap_wall():
    """The wall of ``walled`` with one gap 0.7 km wide between zone edges on the straight line
    (y = 30.25, a row of cell centres) and one 2 km wide 24 km off it (y = 5.9)."""
    doc = walled().model_dump(mode="json")
    ys = [25.9 - 5 * k for k in range(7) if k != 4] + [34.6 + 5 * k for k in range(7)]
    doc["no_fly_zones"] = [{"x": WALL_X, "y": y, "radius": 4.0} for y in ys]
    doc["start"]["y"] = doc["goal"]["y"] = 30.25
    return Scenario.model_validate(doc)


def test_a_gap_narrower_than_the_soft_band_is_open_at_a_price():
    scenario = narrow_gap_wall()
    # the walls alone at the soft band's width close it: the way round is the far gap
    hard = RouteOptions(grow=0.004, soft_grow=0.0, soft_cost=0.0)
    assert abs(crossing_y(find_corridors(scenario, hard).corridors[0]) - 5.9) < 2
    options = RouteOptions()
    stage = find_corridors(scenario, options)
    assert abs(crossing_y(stage.corridors[0]) - 30.25) < 0.5
    grid = build_grid(scenario, options)
    j, i = grid.index(WALL_X, 30.25)
    # the gap's middle is 0.35 km from both zones: open, inside the 0.4 km band, priced
    assert not grid.wall[j, i]
    assert grid.density[j, i] == pytest.approx(options.soft_cost)
    assert grid.density[j, i + 4] == 0  # 2 km on, clear of the band
    assert grid.wall[j - 1, i] and grid.wall[j + 1, i]  # the cells either side: in the zones
    # the straight line, 80 km, through two band cells (x = 49.75 and 50.25, 0.5 km each)
    # at 1.5 times their length
    assert stage.graph_costs[0] == pytest.approx(80 + 0.5 * 1.0)


def test_seeded_plan_is_deterministic_and_reports_the_stage():
    scenario = walled(gaps=[11.5])
    a = make_plan(scenario, seed=4, max_fe=3000)
    b = make_plan(scenario, seed=4, max_fe=3000)
    for doc in (a, b):
        doc.pop("runtime_s")
        doc["route_stage"].pop("runtime_s")
    assert a == b
    assert a["init"] == "routes" and a["feasible"] and a["evaluations"] == 3000
    stage = a["route_stage"]
    assert 0 <= stage["chosen"] < len(stage["corridors"]) and stage["evaluations"] >= 1
    assert a["history"][0][0] > stage["evaluations"]  # the stage's FEs come first
    assert abs(crossing_y(np.array(a["path"])) - 11.5) < 4
    c = make_plan(scenario, seed=5, max_fe=3000)
    assert c["cost"] != a["cost"]
    random = make_plan(scenario, seed=4, max_fe=3000, init="random")
    assert random["init"] == "random" and random["route_stage"] is None


def test_no_way_through_is_one_line_and_in_the_document(tmp_path):
    path = tmp_path / "closed.json"
    path.write_text(walled().model_dump_json())
    out = tmp_path / "plan.json"
    cmd = [sys.executable, "-m", "uavplan", "plan", str(path), "--max-fe", "1000", "--out", out]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 1, r.stderr
    lines = [line for line in r.stderr.splitlines() if "no feasible path" in line]
    assert len(lines) == 1 and "no-fly zones" in lines[0] and "Traceback" not in r.stderr
    doc = json.loads(out.read_text())
    assert not doc["feasible"] and doc["route_stage"]["blocked"]["constraint"] == "no_fly"
    assert doc["route_stage"]["corridors"] == []
    xs = np.array(doc["path"])[:, 0]
    assert np.all(np.diff(xs) >= -1e-9)  # a forward path, never a loop
    # the straight line, through the wall where it stands; the unseeded run's own best kept
    np.testing.assert_allclose(np.array(doc["path"])[:, 1:], [[30.0, 0.5]] * len(xs), atol=1e-9)
    assert any(v["constraint"] == "no_fly" and abs(v["x"] - WALL_X) < 4 for v in doc["violations"])
    assert doc["route_stage"]["blocked"]["unseeded_run"]["violation"] > 0
    assert doc["evaluations"] == 1000


@pytest.mark.parametrize("heading", [0, 135, 200, 290])
def test_corridors_in_any_direction_reach_the_goal_without_going_back(heading):
    u = np.array([np.cos(np.radians(heading)), np.sin(np.radians(heading))])
    s, g = np.array([50, 30]) - 25 * u, np.array([50, 30]) + 25 * u
    doc = walled().model_dump(mode="json")
    doc["no_fly_zones"] = [{"x": 50 + 3 * u[1], "y": 30 - 3 * u[0], "radius": 6}]
    doc["start"] = {"x": s[0], "y": s[1], "z": 0.5}
    doc["goal"] = {"x": g[0], "y": g[1], "z": 0.5}
    stage = route_seeds(PathProblem(Scenario.model_validate(doc)))
    assert len(stage.corridors) >= 2  # one on each side of the zone
    for line in stage.corridors:
        assert np.allclose(line[0], s) and np.allclose(line[-1], g)
        assert np.all(np.diff(line @ u) >= -1e-9)


def test_pulled_taut_a_zigzag_in_the_open_is_one_straight_leg_and_a_wall_is_never_cut():
    grid = build_grid(walled(gaps=[11.5]))
    zigzag = np.array([[10, 30], [15, 32], [20, 28], [25, 32], [30, 30]], float)
    assert np.array_equal(pull_taut(zigzag, grid), zigzag[[0, -1]])
    # round the wall through the gap: no shortcut may cross a wall cell
    line = np.array([[10, 30], [45, 11.5], [55, 11.5], [90, 30]], float)
    taut = pull_taut(line, grid)
    length = [np.hypot(*np.diff(p, axis=0).T).sum() for p in (line, taut)]
    assert len(taut) < len(line) and length[1] < length[0]
    for a, b in zip(taut[:-1], taut[1:], strict=True):
        t = np.linspace(0, 1, 400)[:, None]
        for x, y in a + t * (b - a):
            assert not grid.wall[grid.index(x, y)]


def test_the_taut_pull_reads_a_point_on_a_cell_boundary_in_the_cell_grid_index_gives():
    # 0.5 lies on the boundary of columns 99 and 100 of a 0.005 grid, and 0.5 // 0.005 is 99
    # while floor(0.5 / 0.005) is 100: only column 99 is costly, so the straight shortcut at
    # x = 0.5 costs more than the bend through the free column and must not be taken
    n = 200
    density = np.zeros((n, n))
    density[:, 99] = 1.0
    walls = np.zeros((n, n), bool)
    grid = Grid(0.0, 0.0, 1.0 / n, (n, n), walls, walls.copy(), density)
    assert grid.index(0.5, 0.1)[1] == 99
    line = np.array([[0.5, 0.1], [0.5025, 0.5025], [0.5, 0.9]])
    assert np.array_equal(pull_taut(line, grid), line)


def test_the_fit_keeps_the_seed_out_of_the_zone_the_corridor_rounds():
    # a zone of radius 6 on the straight line; the corridor's corner touches its edge, which
    # the smoothing fit would cut into without the repair
    doc = walled().model_dump(mode="json")
    doc["no_fly_zones"] = [{"x": 50, "y": 30, "radius": 6}]
    problem = PathProblem(Scenario.model_validate(doc))
    corner = np.array([[10, 30], [50, 36.2], [90, 30]], float)
    bare = fit_control_points(problem, corner, RouteOptions(repairs=0))
    fitted = fit_control_points(problem, corner)
    no_fly = TERMS.index("no_fly")
    assert problem.terms(bare[None])[0][no_fly] > 0  # the case is real
    assert problem.terms(fitted[None])[0][no_fly] == 0


def test_the_tube_takes_the_detour_the_penalty_put_in_a_corridor_out():
    # an open 100 x 100 grid; the penalised search's path bumps 10 cells up and back down
    n = 100
    walls = np.zeros((n, n), bool)
    grid = Grid(0.0, 0.0, 1.0 / n, (n, n), walls, walls.copy(), np.zeros((n, n)))
    graph = build_graph(grid, np.array([1.0, 0.0]))
    i = np.arange(10, 91)
    j = 50 + np.clip(10 - np.abs(i - 50), 0, None)  # 45 degrees up from i = 40, down to i = 60
    bump = (j * n + i).tolist()
    s, g = bump[0], bump[-1]
    cost = lambda nodes: graph.weight[graph.edges(np.array(nodes))].sum()  # noqa: E731
    assert cost(bump) == pytest.approx(0.6 + 0.2 * np.sqrt(2))  # 60 cells straight, 20 diagonal
    wide = _within_tube(graph, grid, bump, 0.15, s, g)  # the tube holds the straight line
    assert cost(wide) == pytest.approx(0.8)
    assert np.all(np.array(wide) // n == 50)
    narrow = _within_tube(graph, grid, bump, 0.05, s, g)  # it does not: a lower bump
    assert cost(wide) < cost(narrow) < cost(bump)
    # at i = 50 the cells within 5 of the bump's sides (j - i = +-10) have (60 - j) / sqrt(2)
    # <= 5, so j >= 53, and the cheapest path keeps to the tube's lower edge
    assert (np.array(narrow) // n).max() == 53


def test_the_penalised_corridors_stay_and_the_straightened_join_them():
    # the shipped scenario: the fourth corridor of the penalised search keeps clear of the
    # second's band all the way and climbs to y = 552 before the goal; straightened, it meets
    # the goal from y = 518 (the best path known, 1017.6, flies that way)
    scenario = load_scenario("paper-table3")
    plain = find_corridors(scenario, RouteOptions(tube=0.0))
    both = find_corridors(scenario)
    for c in plain.corridors:
        assert any(np.array_equal(c, d) for d in both.corridors)
    extra = [d for d in both.corridors if not any(np.array_equal(c, d) for c in plain.corridors)]
    fourth = plain.corridors[3]
    straightened = min(extra, key=lambda d: _mean_distance(d, fourth))
    assert _mean_distance(straightened, fourth) < 0.04 * 1000  # within the tube
    length = lambda c: np.hypot(*np.diff(c, axis=0).T).sum()  # noqa: E731
    assert length(straightened) < length(fourth) - 25  # 1025.9 against 1053.5
    assert length(straightened) < min(map(length, plain.corridors))


def test_near_tied_corridors_are_settled_by_a_race_and_it_is_deterministic():
    # two gaps mirrored about the start-goal line, which sits on the grid's mirror line too,
    # so the corridors through them tie (three of them, with the straightened one through the
    # upper gap: a budget of 12 000 leaves room for their races)
    doc = walled(gaps=[11.5, 41.5]).model_dump(mode="json")
    doc["start"]["y"] = doc["goal"]["y"] = 26.5
    scenario = Scenario.model_validate(doc)
    a = make_plan(scenario, seed=3, max_fe=12000)
    b = make_plan(scenario, seed=3, max_fe=12000)
    raced = a["route_stage"]["raced"]
    assert raced == b["route_stage"]["raced"] and a["cost"] == b["cost"]
    assert len(raced) >= 2
    best = min(raced, key=lambda r: (r["violation"], r["cost"]))
    assert a["route_stage"]["chosen"] == best["corridor"]
    assert a["evaluations"] == 12000 and a["route_stage"]["evaluations"] >= 2 * RACE_FE


def test_a_warp_spreads_the_targets_inside_a_threat_by_its_factor():
    line = np.array([[0.0, 0.0], [30.0, 0.0]])
    threat = np.array([[15.0, 0.0, 5.0]])  # the line is inside it from x = 10 to 20
    uu = np.linspace(0.0, 1.0, 401)
    plain = _warped_targets(line, threat, 1.0, uu)
    np.testing.assert_allclose(plain[:, 0], 30 * uu, atol=1e-9)
    # with warp 2 the 10 km inside cost the parameter of 5 km: the parameter spans 25 "km"
    warped = _warped_targets(line, threat, 2.0, uu)[:, 0]
    np.testing.assert_allclose(
        np.interp([10 / 25, 15 / 25, 1.0], uu, warped), [10, 20, 30], atol=0.02
    )
    step = np.diff(warped)
    inside, outside = (warped[1:] > 11) & (warped[1:] < 19), warped[1:] < 9
    np.testing.assert_allclose(step[inside].mean() / step[outside].mean(), 2.0, rtol=1e-3)


def warped_radar_cost_per_km(spacing: str) -> list[float]:
    """The radar cost per km flown inside the radar of the plain and the warped (3) fit."""
    # the only gap in the wall is defended, so the corridor must cross the radar
    scenario = walled(gaps=[31.5], radars=[(WALL_X, 31.5, 7.0)], spacing=spacing)
    problem = PathProblem(scenario)
    line = find_corridors(scenario).corridors[0]
    radar = TERMS.index("radar")
    fits = [fit_control_points(problem, line, warp=w)[None] for w in (1, 3)]
    inside = [problem.exposure(problem.curve(x)[0][0])["radar"] for x in fits]
    return [problem.terms(x)[0][radar] / km for x, km in zip(fits, inside, strict=True)]


def test_a_warped_seed_crosses_a_threat_in_fewer_legs_and_pays_less_when_legs_are_even_in_u():
    plain, warped = warped_radar_cost_per_km("parameter")
    assert warped < 0.8 * plain


def test_a_warped_seed_pays_for_its_ground_when_samples_are_even_along_the_curve():
    # the two fits cross the radar 11.9 and 11.4 km, and not at the same distances from its
    # centre, so the cost per km differs a little
    plain, warped = warped_radar_cost_per_km("arc")
    assert warped == pytest.approx(plain, rel=0.1)


def test_the_corridor_population_holds_every_warp_cheapest_first_and_follows_the_seed():
    problem = PathProblem(walled(gaps=[31.5], radars=[(WALL_X, 31.5, 7.0)]))
    seeding = seed_run(problem, seed=2, max_fe=1000, copies=5)
    stage = seeding.stage
    f, _ = problem.evaluate(stage.variants[seeding.chosen])
    assert np.all(np.diff(f) >= 0) and stage.variants.shape[1] == len(RouteOptions().warps)
    x0 = seeding.x0
    assert x0.shape == (5, problem.dim)
    np.testing.assert_array_equal(x0[:3], stage.variants[seeding.chosen])
    np.testing.assert_array_equal(stage.seeds[seeding.chosen], x0[0])
    assert seeding.evaluations == stage.variants.shape[0] * stage.variants.shape[1]
    again = corridor_population(problem, stage, seeding.chosen, 2, 5)
    other = corridor_population(problem, stage, seeding.chosen, 3, 5)
    np.testing.assert_array_equal(again, x0)
    assert not np.array_equal(other[3:], x0[3:]) and np.array_equal(other[:3], x0[:3])
    # too few copies for every warp: the cheapest and moved copies of it
    two = corridor_population(problem, stage, seeding.chosen, 2, 2)
    np.testing.assert_array_equal(two[0], x0[0])
    # a budget too small for every warp evaluates the first warp's seeds only
    assert seed_run(problem, seed=2, max_fe=4).evaluations <= 2


def test_a_fit_that_doubles_back_is_moved_into_decoding_order():
    # axis x: projections 0, 3, 1, 4 -> the least-squares increasing ones are 0, 2, 2, 4
    pts = np.array([[0.0, 0.0], [3.0, 1.0], [1.0, 2.0], [4.0, 3.0]])
    moved = _in_decoding_order(pts, np.array([1.0, 0.0]), 0.0)
    np.testing.assert_allclose(moved, [[0, 0], [2, 1], [2, 2], [4, 3]])
    # with a gap of 0.3 the steps are 0.075 apart: 0, 1.9625, 2.0375, 4
    moved = _in_decoding_order(pts, np.array([1.0, 0.0]), 0.3)
    np.testing.assert_allclose(moved[:, 0], [0, 1.9625, 2.0375, 4.0])
    # along a diagonal axis only the along-axis part moves
    axis = np.array([1.0, 1.0]) / np.sqrt(2)
    rng = np.random.default_rng(5)
    pts = rng.uniform(0, 10, (12, 2))
    moved = _in_decoding_order(pts, axis, 0.5)
    assert np.all(np.diff(moved @ axis) > 0)
    np.testing.assert_allclose((moved - pts) @ np.array([1.0, -1.0]), 0.0, atol=1e-12)


def test_fitted_seeds_are_the_curves_the_run_decodes():
    # random corridors that wander back and forth along the start-goal axis: the fit is
    # already in the problem's decoding order, so decoding changes nothing
    problem = PathProblem(load_scenario("paper-table3"))
    rng = np.random.default_rng(3)
    for _ in range(20):
        inner = rng.uniform([50, 20], [980, 580], (6, 2))
        line = np.vstack([problem.start[:2], inner, problem.goal[:2]])
        for warp in (1.0, 3.0):
            x = fit_control_points(problem, line, RouteOptions(), warp)
            np.testing.assert_array_equal(problem.canonical(x[None])[0], x)


def test_a_corridor_that_leaves_the_start_backwards_keeps_its_fit():
    # a generated scenario (benchmarks/suite/generate.py --offset 900): the cheapest route runs
    # round two artillery circles and leaves the start sideways and back along the axis.  The
    # fit's points decoded in another order cut 783 m into a circle (artillery cost 22 051), the
    # corridor lost the choice, and runs ended 11-126 % above the best known (17 584 with the
    # samples even in the parameter, 17 553 with them even along the curve).  The tangent
    # corridor, which may now run back from the start, takes the same way round (seed 18 511
    # against the grid corridor's 21 678) and wins
    problem = PathProblem(Scenario.model_validate_json((FIXTURES / "metres-902.json").read_text()))
    stage = route_seeds(problem)
    assert problem.terms(stage.variants[0])[:, 1].min() < 5000  # artillery
    result, seeding = seeded_minimize(problem, "gbso-cr", seed=1, max_fe=20000)
    assert seeding.chosen in (0, stage.tangent)
    assert result.feasible and result.cost < 17553.2 * 1.01


def test_warped_seeds_in_decoding_order_do_not_cut_zones():
    # a generated scenario (offset 400) whose warped seeds, decoded in another order than
    # fitted, cut deep into no-fly zones (violations 29 and 46) and cost least of all
    problem = PathProblem(Scenario.model_validate_json((FIXTURES / "dense-401.json").read_text()))
    seeding = seed_run(problem, seed=1, max_fe=20000)
    k, w, d = seeding.stage.variants.shape
    f, v = (a.reshape(k, w) for a in problem.evaluate(seeding.stage.variants.reshape(-1, d)))
    assert v.max() < 1.0
    assert seeding.chosen == int(np.argmin(f.min(axis=1))) and v[seeding.chosen, 0] == 0.0


def test_a_threat_free_gap_narrower_than_the_grid_is_found_by_the_tangent_corridor(monkeypatch):
    # a generated scenario (benchmarks/suite/generate.py --offset 1500): the best path known
    # (573.3, GBSO at 200 000 FEs) flies threat-free between a no-fly zone and two threat
    # circles through a gap of 1.3 km; the grid's walls and 5 km cells close it, and a run
    # from the grid's corridors ends round the far end of the wall, 11.5 % off.  (With the
    # samples even in the parameter the best known was 578.1 and the runs' mean within 1 % of
    # it; with them even along the curve seeds 1-5 end 1.0-3.1 % above 573.3.)
    best = 573.29
    scenario = Scenario.model_validate_json((FIXTURES / "defended-1502.json").read_text())
    problem = PathProblem(scenario)
    stage = find_corridors(scenario)
    assert stage.tangent == len(stage.corridors) - 1
    line = stage.corridors[stage.tangent]
    zones = np.array([[z.x, z.y, z.radius] for z in scenario.no_fly_zones])
    threats = np.array([[t.x, t.y, t.radius] for t in (*scenario.radars, *scenario.artillery)])
    for circles in (zones, threats):
        d = np.hypot(line[:, None, 0] - circles[:, 0], line[:, None, 1] - circles[:, 1])
        assert (d - circles[:, 2]).min() > 0.0
    assert stage.graph_costs[-1] * 1.05 < min(stage.graph_costs[:-1])
    costs = []
    for seed in (1, 2, 3):
        result, seeding = seeded_minimize(problem, "gbso-cr", seed=seed, max_fe=20000)
        assert seeding.chosen == stage.tangent
        assert result.feasible and result.cost < best * 1.02
        # through the gap, grazing the circles beside it at most (seed 3 flies 3.4 km inside
        # a radar to save 6 km; it was threat-free with the samples even in the parameter)
        inside = problem.exposure(problem.curve(result.x[None])[0][0])
        assert inside["radar"] + inside["artillery"] < 5.0
        costs.append(result.cost)
    assert np.mean(costs) < best * 1.015
    grid_only = replace(planning.ROUTE_OPTIONS, tangent_circles=0)
    monkeypatch.setattr(planning, "ROUTE_OPTIONS", grid_only)
    assert seeded_minimize(problem, "gbso-cr", seed=1, max_fe=20000)[0].cost > best * 1.05


def test_a_tangent_corridor_that_leaves_the_start_backwards_joins():
    # a generated scenario (benchmarks/suite/generate.py --offset 3400): the threat-free way
    # climbs over an artillery circle whose top lies 5.6 km behind the start along the axis, a
    # cell and more; the grid, whose edges never go back, cuts the circle (graph cost 1055
    # against 704), and every run took the way west round the threats, 5.6 % above the best
    # path known (704.12, SHADE at 200 000 FEs), until the ends' legs could run back
    scenario = Scenario.model_validate_json((FIXTURES / "dir-S-3401.json").read_text())
    problem = PathProblem(scenario)
    stage = find_corridors(scenario)
    assert stage.tangent == len(stage.corridors) - 1
    line = stage.corridors[stage.tangent]
    axis = (line[-1] - line[0]) / np.linalg.norm(line[-1] - line[0])
    assert (line[1] - line[0]) @ axis < -5.0  # the first leg runs back
    assert stage.graph_costs[-1] == pytest.approx(703.9, abs=0.1)
    for seed in (1, 2):
        result, _ = seeded_minimize(problem, "gbso-cr", seed=seed, max_fe=20000)
        assert result.feasible and result.cost < 704.12 * 1.005


def test_a_boxed_start_whose_ways_round_leave_the_bounds_has_no_tangent_corridor():
    # boxed-2's threat-free way (1100 long) turns back round the box beyond the area's edge,
    # where no control point can go
    suite = Path(__file__).parents[2] / "benchmarks" / "suite" / "scenarios"
    assert find_corridors(load_scenario(suite / "boxed-2.json")).tangent is None


def test_the_u_turn_round_a_boxed_start_joins_and_wins():
    # boxed-1: artillery below and west of the start, a radar east of it; the threat-free way
    # runs back round the western artillery circle, 996.4 long for the best path known (SHADE,
    # 200 000 FEs), where the grid's corridors cut the circles (1066 refined)
    suite = Path(__file__).parents[2] / "benchmarks" / "suite" / "scenarios"
    scenario = load_scenario(suite / "boxed-1.json")
    stage = find_corridors(scenario)
    assert stage.tangent == len(stage.corridors) - 1
    line = stage.corridors[stage.tangent]
    axis = (line[-1] - line[0]) / np.linalg.norm(line[-1] - line[0])
    along = (line - line[0]) @ axis
    assert along.min() < -50.0 and np.all(np.diff(along[np.argmin(along) :]) > -1e-6)
    b = scenario.bounds
    assert b.x[0] <= line[:, 0].min() and b.y[0] <= line[:, 1].min()
    result, seeding = seeded_minimize(PathProblem(scenario), "gbso-cr", seed=1, max_fe=20000)
    assert seeding.chosen == stage.tangent
    assert result.feasible and result.cost < 996.4 * 1.005


def test_a_sided_push_moves_a_point_out_on_its_target_side():
    # a circle of radius 1 at the origin; the curve's point (0, 0.5) is north of the centre,
    # its target (0, -2) south of it: the radial move goes north, the sided one south
    circle, floor = np.array([[0.0, 0.0, 1.0]]), np.array([[1.0]])
    curve, target = np.array([[0.0, 0.5]]), np.array([[0.0, -2.0]])
    np.testing.assert_allclose(_push_out(curve, circle, floor, target, 0), [[0.0, 0.5]])
    np.testing.assert_allclose(_push_out(curve, circle, floor, target, 1), [[0.0, -0.5]])
    np.testing.assert_allclose(_push_out(np.array([[0.0, 2.0]]), circle, floor, target, 1), 0)


def test_a_fit_that_crosses_over_a_zone_is_kept_to_its_corridor_side():
    # a generated scenario (benchmarks/suite/generate.py --offset 1700): a wall of no-fly
    # zones with a defended gap, a radar and an artillery circle across it; the corridor through
    # the gap was fitted straight over the zone beside it (839.5, no threat cost, no-fly 38.8),
    # the cheapest seed, and every run refined it through the threats to 1289-1302, 44 % above
    # the best known path (890.2, round the end of the wall)
    scenario = Scenario.model_validate_json((FIXTURES / "defended-1701.json").read_text())
    problem = PathProblem(scenario)
    stage = route_seeds(problem)
    at_wall = [c[np.argmin(np.abs(c[:, 0] - 490.0)), 1] for c in stage.corridors]
    through = [k for k, y in enumerate(at_wall) if 264.5 < y < 383.5]  # between two zones
    assert len(through) == 1  # the case is real: one corridor takes the defended gap
    terms = problem.terms(stage.variants[through[0]])
    assert (terms[:, :2].sum(1) > 0).all()  # every fit of it shows the threats it meets
    rest = problem.evaluate(np.delete(stage.variants, through, axis=0)[:, 0])[0]
    assert terms[:, :3].sum(1).min() > rest.min()
    result, seeding = seeded_minimize(problem, "gbso-cr", seed=1, max_fe=20000)
    assert seeding.chosen not in through
    assert result.feasible and result.cost < 890.2 * 1.01


def test_a_neighbours_tangent_corridor_whose_fit_breaks_the_constraints_is_not_chosen():
    # defended-1502's tangent corridor: its fit grazes a zone (violation 0.8) and, exact, it
    # is chosen; from the nearest-neighbour tangents (forced here with tangent_circles=1) a fit
    # that breaks the constraints is dropped from the choice and the race
    scenario = Scenario.model_validate_json((FIXTURES / "defended-1502.json").read_text())
    problem = PathProblem(scenario)
    exact = seed_run(problem, 1, 20000, options=planning.ROUTE_OPTIONS)
    assert exact.stage.tangent_exact and exact.chosen == exact.stage.tangent
    assert problem.evaluate(exact.stage.seeds[exact.chosen][None])[1][0] > 0
    options = replace(planning.ROUTE_OPTIONS, tangent_circles=1, tangent_neighbours=64)
    near = seed_run(problem, 1, 20000, options=options)
    assert len(near.stage.corridors) == len(exact.stage.corridors)  # it was found, then dropped
    assert near.stage.tangent is None and near.chosen != len(near.stage.corridors) - 1
    assert np.isinf(near.seed_costs[-1])
