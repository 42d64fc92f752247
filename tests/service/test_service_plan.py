"""POST /plan against a live server: real plans, bad input, concurrency, a flood."""

from __future__ import annotations

import copy
import json
from concurrent.futures import ThreadPoolExecutor

import pytest
from uavplan.planner.planning import make_plan
from uavplan.planner.scenario import load_scenario


def test_health_and_scenarios(client, paper_scenario):
    health = client.get("/health").json()
    assert health["status"] == "ok" and health["backend"] == "local"
    assert health["capacity"] == 10
    assert "paper-table3" in client.get("/scenarios").json()["scenarios"]
    assert paper_scenario["name"] == "paper-table3"
    r = client.get("/scenarios/no-such-place")
    assert r.status_code == 404 and "no-such-place" in r.json()["detail"]


def test_plan_on_shipped_scenario_is_feasible_and_is_the_planners(client, paper_scenario):
    r = client.post("/plan", json={"scenario": paper_scenario, "seed": 3, "max_fe": 20000})
    assert r.status_code == 200, r.text
    doc = r.json()
    assert doc["feasible"] is True and doc["violation"] == 0.0
    assert doc["evaluations"] == 20000 and doc["algorithm"] == "gbso-cr" and doc["seed"] == 3
    assert len(doc["path"]) == paper_scenario["path"]["samples"]
    start, goal = paper_scenario["start"], paper_scenario["goal"]
    assert doc["path"][0] == pytest.approx([start["x"], start["y"], start["z"]])
    assert doc["path"][-1] == pytest.approx([goal["x"], goal["y"], goal["z"]])
    local = make_plan(load_scenario("paper-table3"), seed=3, max_fe=20000)
    assert doc["cost"] == pytest.approx(local["cost"], rel=1e-9)


def test_other_algorithm_and_defaults(client, paper_scenario):
    r = client.post("/plan", json={"scenario": paper_scenario, "algorithm": "de", "max_fe": 3000})
    assert r.status_code == 200, r.text
    assert r.json()["algorithm"] == "de" and r.json()["seed"] == 1
    assert r.json()["evaluations"] == 3000


def _with(scenario: dict, path: str, value) -> dict:
    """A copy of the request body with ``path`` (dotted, from the body's root) set to value."""
    body = {"scenario": copy.deepcopy(scenario), "max_fe": 1000}
    *head, last = path.split(".")
    node = body
    for key in head:
        node = node[int(key)] if isinstance(node, list) else node[key]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return body


# (case, body edit, the loc the 422 must name)
BAD_FIELDS = [
    ("wrong type seed", "seed", "three", ["body", "seed"]),
    ("fractional seed", "seed", 1.5, ["body", "seed"]),
    ("negative seed", "seed", -1, ["body", "seed"]),
    ("wrong type x", "scenario.start.x", "far", ["body", "scenario", "start", "x"]),
    ("start outside bounds", "scenario.start.x", 2000, ["body", "scenario", "start", "x"]),
    ("goal below bounds", "scenario.goal.y", -5, ["body", "scenario", "goal", "y"]),
    (
        "goal in no-fly zone",
        "scenario.goal",
        {"x": 350, "y": 500, "z": 0.4},
        ["body", "scenario", "goal"],
    ),
    (
        "negative radius",
        "scenario.radars.0.radius",
        -80,
        ["body", "scenario", "radars", 0, "radius"],
    ),
    (
        "zero radius",
        "scenario.no_fly_zones.1.radius",
        0,
        ["body", "scenario", "no_fly_zones", 1, "radius"],
    ),
    (
        "zero control points",
        "scenario.path.control_points",
        0,
        ["body", "scenario", "path", "control_points"],
    ),
    (
        "absurd control points",
        "scenario.path.control_points",
        100000,
        ["body", "scenario", "path", "control_points"],
    ),
    (
        "too many control points for the service",
        "scenario.path.control_points",
        150,
        ["body", "scenario", "path", "control_points"],
    ),
    ("too few samples", "scenario.path.samples", 2, ["body", "scenario", "path", "samples"]),
    ("absurd samples", "scenario.path.samples", 10**9, ["body", "scenario", "path", "samples"]),
    (
        "too many samples for the service",
        "scenario.path.samples",
        4000,
        ["body", "scenario", "path", "samples"],
    ),
    ("absurd max_fe", "max_fe", 10**12, ["body", "max_fe"]),
    ("zero max_fe", "max_fe", 0, ["body", "max_fe"]),
    ("unknown algorithm", "algorithm", "simulated-annealing", ["body", "algorithm"]),
    ("unknown field", "colour", "red", ["body", "colour"]),
    (
        "too many threats",
        "scenario.radars",
        [{"x": 1, "y": 1, "radius": 1}] * 101,
        ["body", "scenario", "radars"],
    ),
    ("terrain too fine", "scenario.terrain.cell", 0.4, ["body", "scenario", "terrain", "cell"]),
    ("bad unit", "scenario.unit", "furlong", ["body", "scenario", "unit"]),
    (
        "goal at the start",
        "scenario.goal",
        {"x": 100, "y": 50, "z": 0.15},
        ["body", "scenario", "goal"],
    ),
    (
        "goal within a cell of the start",
        "scenario.goal",
        {"x": 100.5, "y": 50.5, "z": 0.3},
        ["body", "scenario", "goal"],
    ),
    (
        "unknown threat distance",
        "scenario.path.threat_distance",
        "centre",
        ["body", "scenario", "path", "threat_distance"],
    ),
]


@pytest.mark.parametrize("case,path,value,loc", BAD_FIELDS, ids=[c[0] for c in BAD_FIELDS])
def test_bad_field_is_422_naming_it(client, paper_scenario, case, path, value, loc):
    r = client.post("/plan", json=_with(paper_scenario, path, value))
    assert r.status_code == 422, r.text
    locs = [e["loc"] for e in r.json()["detail"]]
    assert loc in locs, f"{case}: expected {loc} among {locs}"
    assert client.get("/health").status_code == 200


def _text_with(scenario: dict, old: str, new: str) -> str:
    text = json.dumps({"scenario": scenario, "max_fe": 1000})
    assert old in text
    return text.replace(old, new, 1)


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_non_finite_numbers_in_json_text_are_422(client, paper_scenario, literal):
    text = _text_with(paper_scenario, '"radius": 80.0', f'"radius": {literal}')
    r = client.post("/plan", content=text, headers={"Content-Type": "application/json"})
    assert r.status_code == 422, r.text
    assert ["body", "scenario", "radars", 0, "radius"] in [e["loc"] for e in r.json()["detail"]]
    text = _text_with(paper_scenario, '"max_fe": 1000', f'"max_fe": {literal}')
    r = client.post("/plan", content=text, headers={"Content-Type": "application/json"})
    assert r.status_code == 422 and ["body", "max_fe"] in [e["loc"] for e in r.json()["detail"]]


@pytest.mark.parametrize(
    "body,expect",
    [
        ("{bad json", "malformed JSON"),
        ("", "malformed JSON"),
        (b"\xff\xfe{", "malformed JSON"),
        ("[1, 2, 3]", "should be an object"),
        ('"just a string"', "should be an object"),
        ("[" * 100000, "malformed JSON"),
        ('{"algorithm": "gbso-cr"}', "Field required"),
    ],
    ids=["malformed", "empty", "not-utf8", "array", "string", "deep-nesting", "no-scenario"],
)
def test_unreadable_bodies_are_422(client, body, expect):
    r = client.post("/plan", content=body, headers={"Content-Type": "application/json"})
    assert r.status_code == 422, r.text
    assert expect in r.text
    if expect == "Field required":
        assert ["body", "scenario"] in [e["loc"] for e in r.json()["detail"]]
    assert client.get("/health").status_code == 200


def test_oversized_body_is_413_with_or_without_content_length(client, paper_scenario):
    big = {"scenario": paper_scenario, "padding": "x" * (2 << 20)}
    r = client.post("/plan", json=big)
    assert r.status_code == 413 and "limit" in r.json()["detail"]

    def chunks():
        data = json.dumps(big).encode()
        for i in range(0, len(data), 65536):
            yield data[i : i + 65536]

    r = client.post("/plan", content=chunks(), headers={"Content-Type": "application/json"})
    assert r.status_code == 413
    assert client.get("/health").status_code == 200


def test_eight_concurrent_plans_all_succeed(client, paper_scenario):
    def plan(seed):
        return client.post("/plan", json={"scenario": paper_scenario, "seed": seed})

    with ThreadPoolExecutor(8) as ex:
        responses = list(ex.map(plan, range(8)))
    assert [r.status_code for r in responses] == [200] * 8
    docs = [r.json() for r in responses]
    assert [d["seed"] for d in docs] == list(range(8))
    assert all(d["evaluations"] == 20000 for d in docs)
    assert len({d["cost"] for d in docs}) > 1  # different seeds, different runs


def test_flood_beyond_pool_and_queue_gets_429_and_no_5xx(client, paper_scenario):
    body = {"scenario": paper_scenario, "max_fe": 40000}
    with ThreadPoolExecutor(24) as ex:
        responses = list(ex.map(lambda _: client.post("/plan", json=body), range(24)))
    codes = [r.status_code for r in responses]
    assert set(codes) <= {200, 429}, codes
    assert codes.count(429) >= 1 and codes.count(200) >= 10, codes
    for r in responses:
        if r.status_code == 429:
            assert int(r.headers["Retry-After"]) >= 1
    assert client.get("/health").json()["in_flight"] == 0
    assert client.post("/plan", json={**body, "max_fe": 1000}).status_code == 200


@pytest.mark.parametrize(
    "path,value,words",
    [
        ("scenario.no_fly_zones.0.y", 1e308, "less than or equal to"),  # would overflow a square
        ("scenario.radars.1.weight", 1e308, "less than or equal to"),  # would make the cost inf
    ],
    ids=["overflowing-zone", "overflowing-cost"],
)
def test_absurd_magnitudes_are_422_not_500(client, paper_scenario, path, value, words):
    r = client.post("/plan", json=_with(paper_scenario, path, value))
    assert r.status_code == 422, r.text
    field = [int(p) if p.isdigit() else p for p in path.split(".")]
    assert words in r.text and r.json()["detail"][0]["loc"] == ["body", *field]
