"""Rude input, live: strict types, duplicate keys, media types, unbounded numbers, odd names
and paths, and the methods HTTP defines. Never a 5xx; every 4xx names what is wrong."""

from __future__ import annotations

import copy
import json
from urllib.parse import unquote

import httpx
import pytest
from uavplan.service.routes.export import attachment

from tests.service.service_live import running_server

ORIGIN = {"lat": 47.1, "lon": 8.2, "alt": 420.0}
JSON = {"Content-Type": "application/json"}


def _locs(r) -> list:
    return [e["loc"] for e in r.json()["detail"]]


@pytest.fixture(scope="module")
def small_plan(server, paper_scenario) -> dict:
    body = {"scenario": paper_scenario, "max_fe": 1000}
    r = httpx.post(server.url + "/plan", json=body, timeout=60)
    assert r.status_code == 200, r.text
    return r.json()


@pytest.mark.parametrize(
    "path,value",
    [
        ("max_fe", "100"),  # a string for a number
        ("seed", True),  # a boolean for an integer
        ("max_fe", 100.0),  # a float for an integer
        ("scenario.path.samples", False),
        ("scenario.start.x", "100"),
        ("scenario.radars.0.radius", True),
    ],
)
def test_strict_types(client, paper_scenario, path, value):
    body = {"scenario": copy.deepcopy(paper_scenario), "max_fe": 1000}
    *head, last = path.split(".")
    node = body
    for key in head:
        node = node[int(key)] if key.isdigit() else node[key]
    node[last] = value
    r = client.post("/plan", json=body)
    assert r.status_code == 422, r.text
    expected = ["body", *(int(p) if p.isdigit() else p for p in path.split("."))]
    assert expected in _locs(r)


def test_duplicate_keys_are_refused(client, paper_scenario):
    text = json.dumps({"scenario": paper_scenario, "seed": 1})
    r = client.post("/plan", content=text[:-1] + ', "seed": 2}', headers=JSON)
    assert r.status_code == 422 and "duplicate key 'seed'" in r.text
    nested = text.replace('"samples": ', '"samples": 50, "samples": ', 1)
    r = client.post("/plan", content=nested, headers=JSON)
    assert r.status_code == 422 and "duplicate key 'samples'" in r.text


@pytest.mark.parametrize("route", ["/plan", "/jobs/plan", "/export", "/jobs/validate"])
@pytest.mark.parametrize(
    "media", [None, "text/plain", "application/x-www-form-urlencoded", "application/jsonx"]
)
def test_only_json_is_read(client, paper_scenario, route, media):
    headers = {"Content-Type": media} if media else {}
    r = client.post(route, content=json.dumps({"scenario": paper_scenario}), headers=headers)
    assert r.status_code == 415, r.text
    assert "application/json" in r.json()["detail"]
    ok = client.post(
        "/plan",
        content=json.dumps({"scenario": paper_scenario, "max_fe": 500}),
        headers={"Content-Type": "Application/JSON; charset=utf-8"},
    )
    assert ok.status_code == 200, ok.text


@pytest.mark.parametrize(
    "field,value", [("acceptance_radius_m", 1e308), ("tolerance_m", 1e308), ("max_items", 10**9)]
)
def test_export_options_are_bounded(client, small_plan, field, value):
    r = client.post("/export", json={"plan": small_plan, "origin": ORIGIN, field: value})
    assert r.status_code == 422 and ["body", field] in _locs(r), r.text


def test_non_finite_bound_is_blamed_on_the_bound(client, paper_scenario):
    text = json.dumps({"scenario": paper_scenario, "max_fe": 500})
    text = text.replace('"x": [0.0, 1000.0]', '"x": [0, Infinity]', 1)
    assert "Infinity" in text
    r = client.post("/plan", content=text, headers=JSON)
    assert r.status_code == 422, r.text
    assert ["body", "scenario", "bounds", "x", 1] in _locs(r)
    assert not any("terrain" in loc for loc in _locs(r))


def test_unicode_scenario_name_in_the_attachment(client, small_plan):
    plan = {**small_plan, "scenario": {**small_plan["scenario"], "name": "中文"}}
    r = client.post("/export", json={"plan": plan, "origin": ORIGIN})
    assert r.status_code == 200, r.text
    disposition = r.headers["content-disposition"]
    assert disposition.isascii()
    fallback, encoded = disposition.split("; ")[1:]
    assert fallback == 'filename="__.waypoints"'
    assert encoded == "filename*=UTF-8''%E4%B8%AD%E6%96%87.waypoints"


def test_attachment_header_for_any_name():
    for name in ['中文 "航线".plan', "a\\b%c;d\x7f.plan", "plain.waypoints", "é" * 300]:
        header = attachment(name)
        assert header.isascii() and "\x7f" not in header
        head, fallback, encoded = header.split("; ")
        assert head == "attachment" and fallback.count('"') == 2  # no quote inside
        assert unquote(encoded.removeprefix("filename*=UTF-8''")) == name


@pytest.mark.parametrize("path", ["/static/%00", "/static/a%00b.js", "/static/%01", "/static/%7F"])
def test_static_paths_with_control_characters_are_404(client, path):
    assert client.get(path).status_code == 404


def test_options_lists_every_method_of_a_path(client):
    r = client.options("/jobs/some-id")
    assert r.status_code == 204
    assert set(r.headers["allow"].split(", ")) == {"GET", "HEAD", "DELETE", "OPTIONS"}
    assert set(client.options("/plan").headers["allow"].split(", ")) == {"POST", "OPTIONS"}
    r = client.put("/jobs/some-id")
    assert r.status_code == 405 and "DELETE" in r.headers["allow"]
    assert client.options("/nowhere").status_code == 404


def test_head_is_get_without_the_body(client):
    get, head = client.get("/health"), client.head("/health")
    assert head.status_code == get.status_code == 200
    assert head.content == b"" and head.headers["content-type"] == "application/json"
    assert client.head("/scenarios/paper-table3").status_code == 200
    assert client.head("/scenarios/nowhere").status_code == 404


def test_empty_api_key_is_a_start_up_error(tmp_path):
    with pytest.raises(BaseException, match="exited 2"), running_server(tmp_path, api_key=""):
        pass
    log = next(tmp_path.glob("server-*.log")).read_text()
    assert "UAVPLAN_API_KEY: is empty" in log and "Traceback" not in log


def test_a_grid_of_strings_is_refused_in_a_short_body(client, paper_scenario):
    scenario = copy.deepcopy(paper_scenario)
    rows = [["x"] * 60 for _ in range(100)]  # 6000 bad cells: one error each
    scenario["terrain"] = {"type": "grid", "cell": 10.0, "origin": [0.0, 0.0], "heights": rows}
    r = client.post("/plan", json={"scenario": scenario})
    assert r.status_code == 422 and len(r.content) < 10_000
    detail = r.json()["detail"]
    assert detail[0]["loc"][:3] == ["body", "scenario", "terrain"]
    assert detail[-1]["msg"].startswith("and ") and detail[-1]["msg"].endswith(" more errors")


def test_export_of_a_plan_short_of_control_points_names_the_plans_field(client, small_plan):
    plan = copy.deepcopy(small_plan)
    del plan["control_points"][3]
    r = client.post("/export", json={"plan": plan, "origin": ORIGIN})
    assert r.status_code == 422, r.text
    (error,) = r.json()["detail"]
    assert error["loc"] == ["body", "plan", "control_points"]
    assert "the plan has" in error["msg"]


def test_a_validation_job_for_a_plan_short_of_control_points_is_refused_at_once(client, small_plan):
    plan = copy.deepcopy(small_plan)
    del plan["control_points"][3]
    r = client.post("/jobs/validate", json={"plan": plan})
    assert r.status_code == 422, r.text
    (error,) = r.json()["detail"]
    assert error["loc"] == ["body", "plan", "control_points"] and "the plan has" in error["msg"]


def test_an_origin_without_its_height_is_refused(client, small_plan):
    r = client.post("/export", json={"plan": small_plan, "origin": {"lat": 47.0, "lon": 8.0}})
    assert r.status_code == 422 and ["body", "origin", "alt"] in _locs(r)


@pytest.mark.parametrize(
    "options,field,words",
    [
        ({"tolerance_m": 0.001}, "tolerance_m", "finer than"),
        ({"max_items": 4, "tolerance_m": 0.5}, "max_items", "raise max_items"),
    ],
)
def test_exporter_errors_name_the_requests_fields(client, small_plan, options, field, words):
    r = client.post("/export", json={"plan": small_plan, "origin": ORIGIN, **options})
    assert r.status_code == 422, r.text
    (error,) = r.json()["detail"]
    assert error["loc"] == ["body", field] and words in error["msg"], error
    assert "--" not in error["msg"]
