"""POST /export's refusal, notes and map formats, and POST /geodetic, against a live server."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest
from uavplan.mission.geo import GeoFrame, Origin
from uavplan.planner.scenario import parse_scenario

from tests.mission.test_waypoints import infeasible_plan, paper_plan

ORIGIN = {"lat": -33.9, "lon": 151.2, "alt": 10.0}


@pytest.fixture(scope="module")
def feasible() -> dict:
    return paper_plan().model_dump(mode="json")


@pytest.fixture(scope="module")
def infeasible() -> dict:
    return infeasible_plan().model_dump(mode="json")


def notes(r) -> list[str]:
    value = json.loads(r.headers["X-Uavplan-Notes"])
    assert isinstance(value, list) and all(isinstance(n, str) for n in value)
    return value


def test_an_infeasible_plan_is_refused_with_409_in_one_line(client, infeasible):
    r = client.post("/export", json={"plan": infeasible, "origin": ORIGIN})
    assert r.status_code == 409
    detail = r.json()["detail"]
    assert "plan: infeasible" in detail and "force" in detail and "\n" not in detail


def test_force_exports_it_and_the_notes_say_so(client, infeasible):
    r = client.post("/export", json={"plan": infeasible, "origin": ORIGIN, "force": True})
    assert r.status_code == 200, r.text
    assert r.text.startswith("QGC WPL 110")
    assert any("exported by force although plan: infeasible" in n for n in notes(r))


def test_a_feasible_plan_has_no_notes_and_a_loosened_tolerance_one(client, feasible):
    def plan_notes(r):  # the fence's note (its circles as autopilots read them) aside
        return [n for n in notes(r) if not n.startswith("fence: ")]

    r = client.post("/export", json={"plan": feasible, "origin": ORIGIN})
    assert r.status_code == 200 and plan_notes(r) == []
    r = client.post("/export", json={"plan": feasible, "origin": ORIGIN, "max_items": 30})
    assert r.status_code == 200
    (note,) = plan_notes(r)
    assert "tolerance loosened" in note


@pytest.mark.parametrize(
    ("fmt", "media", "suffix"),
    [
        ("kml", "application/vnd.google-earth.kml+xml", ".kml"),
        ("geojson", "application/geo+json", ".geojson"),
    ],
)
def test_map_formats(client, feasible, fmt, media, suffix):
    r = client.post("/export", json={"plan": feasible, "origin": ORIGIN, "format": fmt})
    assert r.status_code == 200, r.text
    assert r.headers["content-type"].startswith(media)
    assert f'{suffix}"; filename*=' in r.headers["content-disposition"]
    if fmt == "kml":
        names = [
            el.text for el in ET.fromstring(r.content).iter("{http://www.opengis.net/kml/2.2}name")
        ]
        assert "no-fly zones" in names and "threats" in names
    else:
        kinds = {f["properties"]["kind"] for f in r.json()["features"]}
        assert kinds >= {"path", "home", "takeoff", "waypoint", "radar", "artillery", "no_fly"}


def test_geodetic_uses_the_exporters_projection(client, paper_scenario):
    points = [[0, 0], [100, 50], [950, 500], [1000, 600], [-20.5, 700]]
    body = {"origin": ORIGIN, "unit": "km", "bounds": paper_scenario["bounds"], "points": points}
    r = client.post("/geodetic", json=body)
    assert r.status_code == 200, r.text
    frame = GeoFrame.for_scenario(Origin(**ORIGIN), parse_scenario(paper_scenario))
    for (x, y), (lat, lon) in zip(points, r.json()["points"], strict=True):
        assert (lat, lon) == pytest.approx(frame.to_geodetic(x * 1000, y * 1000), abs=1e-9)
    assert r.json()["points"][0] == pytest.approx([ORIGIN["lat"], ORIGIN["lon"]])


def test_geodetic_in_metres(client):
    bounds = {"x": [0, 5000], "y": [0, 3000], "z": [0, 500]}
    body = {"origin": ORIGIN, "unit": "m", "bounds": bounds, "points": [[2500, 1500]]}
    r = client.post("/geodetic", json=body)
    assert r.status_code == 200
    frame = GeoFrame.for_bounds(Origin(**ORIGIN), (0, 5000), (0, 3000))
    assert r.json()["points"][0] == pytest.approx(frame.to_geodetic(2500, 1500), abs=1e-9)


@pytest.mark.parametrize(
    ("change", "word"),
    [
        ({"origin": {"lat": 95, "lon": 0, "alt": 0}}, "lat"),
        ({"origin": {"lat": 86, "lon": 0, "alt": 0}}, "pole"),
        ({"unit": "mi"}, "unit"),
        ({"points": [[1, 2, 3]]}, "points"),
        ({"points": [[0, 0]] * 10_001}, "points"),
        ({"bounds": {"x": [5, 1], "y": [0, 1], "z": [0, 1]}}, "bounds"),
    ],
)
def test_geodetic_bad_input_is_422_naming_the_field(client, paper_scenario, change, word):
    body = {"origin": ORIGIN, "unit": "km", "bounds": paper_scenario["bounds"], "points": [[1, 1]]}
    r = client.post("/geodetic", json=body | change)
    assert r.status_code == 422, r.text
    assert word in json.dumps(r.json()["detail"])
