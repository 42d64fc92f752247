"""The plan document's numbers agree with each other and with an independent re-computation:
a path that flies inside a threat circle always pays for it (docs/design.md section 3)."""

import json

import numpy as np
import pytest
from uavplan.planner.optimizers import ALGORITHMS
from uavplan.planner.planning import make_plan
from uavplan.planner.problem import TERMS, PathProblem
from uavplan.planner.scenario import parse_scenario, shipped_scenarios

from .reference_terms import recompute


def assert_consistent(doc: dict) -> None:
    for kind in ("radar", "artillery"):
        if doc["exposure"][kind] > 1e-9:
            assert doc["terms"][kind] > 0, (kind, doc["exposure"][kind])
    expected = recompute(doc)
    got = {**doc["terms"], **doc["constraints"]}
    for name in TERMS:
        assert got[name] == pytest.approx(expected[name], rel=0.01, abs=1e-9), name


def random_scenario(rng: np.random.Generator, reading: str = "segment") -> dict:
    """A scenario in km with hills, threats and zones drawn at random, start and goal valid."""
    lx, ly = rng.uniform(50, 400, size=2)

    def circles(n, weighted):
        out = []
        for _ in range(n):
            c = {"x": rng.uniform(0, lx), "y": rng.uniform(0, ly)}
            c["radius"] = rng.uniform(0.05, 0.25) * min(lx, ly)
            if weighted:
                c["weight"] = rng.uniform(0.2, 3)
            out.append(c)
        return out

    start = {"x": 0.05 * lx, "y": rng.uniform(0, ly), "z": 0.9}
    goal = {"x": 0.95 * lx, "y": rng.uniform(0, ly), "z": 0.9}
    zones = [
        z
        for z in circles(int(rng.integers(0, 3)), False)
        if all(np.hypot(z["x"] - e["x"], z["y"] - e["y"]) > z["radius"] for e in (start, goal))
    ]
    peaks = [
        {
            "x": rng.uniform(0, lx),
            "y": rng.uniform(0, ly),
            "height": rng.uniform(0.1, 0.6),
            "sx": rng.uniform(0.05, 0.2) * lx,
            "sy": rng.uniform(0.05, 0.2) * ly,
        }
        for _ in range(int(rng.integers(1, 6)))
    ]
    return {
        "name": "random",
        "unit": "km",
        "bounds": {"x": [0, lx], "y": [0, ly], "z": [0, 1.0]},
        "start": start,
        "goal": goal,
        "terrain": {"type": "peaks", "cell": min(lx, ly) / 80, "peaks": peaks},
        "radars": circles(int(rng.integers(1, 5)), True),
        "artillery": circles(int(rng.integers(1, 4)), True),
        "no_fly_zones": zones,
        "uav": {"max_curvature": 0.5, "max_climb_deg": 30, "min_clearance": 0.02},
        "path": {
            "control_points": int(rng.integers(3, 14)),
            "samples": int(rng.integers(20, 150)),
            "threat_distance": reading,
        },
    }


@pytest.mark.parametrize("name", sorted(shipped_scenarios()))
@pytest.mark.parametrize("algorithm", sorted(ALGORITHMS))
def test_every_algorithms_best_path_on_the_shipped_scenarios(name, algorithm):
    scenario = parse_scenario(json.loads(shipped_scenarios()[name].read_text()))
    doc = make_plan(scenario, algorithm, seed=1, max_fe=20000)
    assert_consistent(doc)


def test_best_paths_on_random_scenarios():
    rng = np.random.default_rng(11)
    for trial in range(10):
        scenario = parse_scenario(random_scenario(rng))
        algorithm = sorted(ALGORITHMS)[trial % len(ALGORITHMS)]
        init = ("routes", "random")[trial % 2]
        assert_consistent(make_plan(scenario, algorithm, seed=trial, max_fe=3000, init=init))


def test_random_paths_pay_for_every_circle_they_enter():
    rng = np.random.default_rng(12)
    entered = 0
    for _ in range(8):
        problem = PathProblem(parse_scenario(random_scenario(rng)))
        X = problem.sample(40, rng)
        t = problem.terms(X)
        paths = problem.curve(X)[0]
        for row, path in zip(t, paths, strict=True):
            for k, (kind, exposure) in enumerate(problem.exposure(path).items()):
                entered += exposure > 0
                assert row[k] > 0 or exposure == 0, (kind, exposure)
    assert entered > 100  # the check was exercised


def test_the_sample_reading_agrees_with_its_recomputation():
    rng = np.random.default_rng(13)
    for trial in range(4):
        doc = make_plan(parse_scenario(random_scenario(rng, "sample")), "ga", trial, 3000)
        expected = recompute(doc)
        for kind in ("radar", "artillery"):
            assert doc["terms"][kind] == pytest.approx(expected[kind], rel=0.01, abs=1e-9)
