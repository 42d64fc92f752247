"""The plan document's ``violations``: where the path breaks each constraint."""

import math

import numpy as np
import pytest
from scipy.interpolate import BSpline
from uavplan.planner.path import clamped_knots
from uavplan.planner.planning import make_plan
from uavplan.planner.problem import CONSTRAINT_TERMS, TERMS, PathProblem
from uavplan.planner.scenario import load_scenario, parse_scenario
from uavplan.planner.violations import find_violations, path_violations, stretches

from .conftest import flat_scenario

LINE = [[-2, 0.1, 1], [-1, 0.1, 1], [0, 0.1, 1], [1, 0.1, 2], [2, 0.1, 2]]


def violations(problem, pos, constraint):
    pos = np.asarray(pos, float)
    found = path_violations(problem, pos, np.ones_like(pos), np.zeros_like(pos))
    return [v for v in found if v["constraint"] == constraint]


def test_stretches_are_the_runs_of_broken_entries():
    broken = np.array([0, 1, 1, 0, 0, 1, 0, 1], bool)
    assert stretches(broken) == [(1, 2), (5, 5), (7, 7)]
    assert stretches(np.zeros(4, bool)) == []


def test_a_ridge_between_two_samples_is_located_where_the_leg_enters_it():
    # cells of 0.25; the ridge [0.5, 0.75) x [0, 0.25) under the leg from sample 2 to sample 3,
    # which climbs from z 1 to 2: lowest over the ridge where it enters, at x 0.5, z 1.5
    heights = np.zeros((80, 80))
    heights[40, 42] = 1.7
    grid = {"type": "grid", "origin": [-10, -10], "cell": 0.25, "heights": heights.tolist()}
    p = PathProblem(parse_scenario(flat_scenario(terrain=grid)))
    (v,) = violations(p, LINE, "terrain")
    assert (v["i_start"], v["i_end"]) == (2, 3)
    assert (v["x"], v["y"], v["z"]) == pytest.approx((0.5, 0.1, 1.5))
    assert v["amount"] == pytest.approx(1.7 + 0.1 - 1.5)


def test_a_zone_clipped_by_two_legs_is_one_stretch_at_the_nearest_point():
    p = PathProblem(parse_scenario(flat_scenario(no_fly_zones=[{"x": 0, "y": 0.5, "radius": 0.5}])))
    # legs 1 (x -1..0) and 2 (x 0..1) both pass 0.4 from the centre, nearest at (0, 0.1)
    (v,) = violations(p, LINE, "no_fly")
    assert (v["i_start"], v["i_end"]) == (1, 3)
    assert (v["x"], v["y"]) == pytest.approx((0, 0.1))
    assert v["amount"] == pytest.approx(2 * 0.1)


def test_steep_legs_are_reported_with_their_excess_angle():
    p = PathProblem(parse_scenario(flat_scenario()))  # 30 degrees
    (v,) = violations(p, LINE, "climb")  # the leg from sample 2 to 3 climbs 45 degrees
    assert (v["i_start"], v["i_end"]) == (2, 3)
    assert (v["x"], v["z"]) == pytest.approx((0.5, 1.5))
    assert v["amount"] == pytest.approx(math.radians(15))


def test_amounts_add_up_to_the_constraint_terms_on_random_paths():
    p = PathProblem(load_scenario("valley"))
    X = p.sample(30, np.random.default_rng(5))
    terms = p.terms(X)
    seen = set()
    for x, row in zip(X, terms, strict=True):
        found = find_violations(p, x)
        pos = p.curve(x[None])[0][0]
        for name in CONSTRAINT_TERMS:
            mine = [v for v in found if v["constraint"] == name]
            total = sum(v["amount"] for v in mine)
            assert total == pytest.approx(row[TERMS.index(name)], rel=1e-9, abs=1e-12), name
            seen |= {name} if mine else set()
        ctrl = p.control_points(x[None])[0]
        for v in found:
            assert 0 <= v["i_start"] <= v["i_end"] < len(pos)
            point = np.array([v["x"], v["y"], v["z"]])
            # a leg's worst point is on the leg (in the stretch's box); a sample's, or a span's
            # peak between two samples (curvature, climb), is on the curve within the stretch
            lo = pos[v["i_start"] : v["i_end"] + 1].min(0)
            hi = pos[v["i_start"] : v["i_end"] + 1].max(0)
            on_leg = np.all(lo - 1e-9 <= point) and np.all(point <= hi + 1e-9)
            params = p.sample_parameters(ctrl)
            u = np.linspace(params[v["i_start"]], params[v["i_end"]], 20001)
            curve = BSpline(clamped_knots(p.n_free + 2, 3), ctrl, 3)(u)
            step = np.linalg.norm(np.diff(curve, axis=0), axis=1).max()
            step = max(step, 1e-9 * abs(point).max())  # a one-sample stretch
            on_curve = np.linalg.norm(curve - point, axis=1).min() <= step
            if v["constraint"] == "curvature":
                assert on_curve
            elif v["constraint"] == "climb":
                assert on_leg or on_curve
            else:
                assert on_leg
    assert seen == set(CONSTRAINT_TERMS)


def test_a_feasible_plan_has_no_violations_and_an_infeasible_one_has_some():
    doc = make_plan(load_scenario(), "gbso-cr", seed=1, max_fe=3000)
    assert doc["feasible"] and doc["violations"] == []
    doc = make_plan(load_scenario(), "de", seed=1, max_fe=300, init="random")
    assert not doc["feasible"]
    assert {v["constraint"] for v in doc["violations"]} == {
        k for k, value in doc["constraints"].items() if value > 0
    }
