"""Mutated requests, seeded: whatever a client sends, the answer is never a 5xx."""

from __future__ import annotations

import copy
import json
import random
from concurrent.futures import ThreadPoolExecutor

from tests.service.service_live import wait_idle

ODD_VALUES = [
    None,
    True,
    False,
    0,
    1,
    -1,
    7,
    3.5,
    -1e-300,
    1e308,
    -1e308,
    2**70,
    -(2**70),
    "",
    "x",
    "1e3",
    "x" * 5000,
    [],
    [0],
    [[]],
    [1, 2, 3],
    {},
    {"x": 1},
    {"type": "grid"},
]
NON_FINITE = ["NaN", "Infinity", "-Infinity", "1e999"]


def _slots(node, path=()):
    """Every (path, value) in a JSON document."""
    yield path, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _slots(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _slots(v, (*path, i))


def _mutate(body: dict, rng: random.Random) -> str:
    body = copy.deepcopy(body)
    path, _ = rng.choice([s for s in _slots(body) if s[0]])
    parent = body
    for key in path[:-1]:
        parent = parent[key]
    kind = rng.random()
    if kind < 0.2 and isinstance(parent, dict):
        del parent[path[-1]]
        return json.dumps(body)
    if kind < 0.35:
        parent[path[-1]] = "__NONFINITE__"
        return json.dumps(body).replace('"__NONFINITE__"', rng.choice(NON_FINITE))
    parent[path[-1]] = copy.deepcopy(rng.choice(ODD_VALUES))
    return json.dumps(body)


def test_mutated_requests_never_get_a_5xx(client, paper_scenario):
    rng = random.Random(20261212)
    base = {"scenario": paper_scenario, "algorithm": "gbso-cr", "seed": 1, "max_fe": 1000}
    bodies = [_mutate(base, rng) for _ in range(150)]
    for route in ("/plan", "/jobs/plan"):

        def send(text, route=route):
            headers = {"Content-Type": "application/json"}
            return client.post(route, content=text, headers=headers)

        with ThreadPoolExecutor(4) as ex:
            codes = [r.status_code for r in ex.map(send, bodies)]
        assert all(c < 500 for c in codes), codes
        assert codes.count(422) > 50, codes  # most mutations are invalid...
        assert {200, 202} & set(codes), codes  # ...and some are still fine
    assert client.get("/health").status_code == 200


def test_mutated_export_requests_never_get_a_5xx(client, paper_scenario):
    wait_idle(client, timeout_s=120)  # the jobs of the test before may still hold the pool
    r = client.post("/plan", json={"scenario": paper_scenario, "max_fe": 2000})
    assert r.status_code == 200, r.text
    plan = r.json()
    base = {
        "plan": plan,
        "origin": {"lat": 47.0, "lon": 8.0, "alt": 400.0},
        "format": "plan",
        "max_items": 200,
        "end": "loiter",
    }
    rng = random.Random(7)
    # mutate the small fields often, not only the plan's hundreds of path numbers
    slim = {**base, "plan": {k: v for k, v in plan.items() if k not in ("path", "history")}}
    bodies = [_mutate(base, rng) for _ in range(60)]
    for _ in range(90):
        mutated = json.loads(_mutate(slim, rng))
        if isinstance(mutated.get("plan"), dict):
            mutated["plan"] |= {k: plan[k] for k in ("path", "history")}
        bodies.append(json.dumps(mutated))

    def send(text):
        return client.post("/export", content=text, headers={"Content-Type": "application/json"})

    with ThreadPoolExecutor(4) as ex:
        codes = [r.status_code for r in ex.map(send, bodies)]
    assert all(c < 500 for c in codes), codes
    assert codes.count(422) > 50 and 200 in codes, codes
