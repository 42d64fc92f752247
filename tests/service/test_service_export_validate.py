"""POST /export (MAVLink mission files) and POST /jobs/validate (JSBSim flights), live."""

from __future__ import annotations

import json
import time

import pytest
from pymavlink import mavwp
from uavplan.mission.geo import GeoFrame, Origin
from uavplan.planner.scenario import parse_scenario
from uavplan.validator.synthetic import flat_scenario, hand_plan

ORIGIN = {"lat": 47.1, "lon": 8.2, "alt": 420.0}


@pytest.fixture(scope="module")
def planned(server, paper_scenario) -> dict:
    import httpx

    r = httpx.post(
        server.url + "/plan", json={"scenario": paper_scenario, "max_fe": 5000}, timeout=60
    )
    assert r.status_code == 200, r.text
    return r.json()


def test_export_wpl_is_read_back_by_pymavlink(client, planned, tmp_path):
    r = client.post("/export", json={"plan": planned, "origin": ORIGIN})
    assert r.status_code == 200, r.text
    assert r.headers["content-type"].startswith("text/plain")
    assert r.headers["content-disposition"] == (
        "attachment; filename=\"paper-table3.waypoints\"; filename*=UTF-8''paper-table3.waypoints"
    )
    path = tmp_path / "uavplan.mission.waypoints"
    path.write_text(r.text)
    loader = mavwp.MAVWPLoader()
    count = loader.load(str(path))
    assert count >= 3 and count == loader.count()
    start = planned["scenario"]["start"]  # home is the start, 100 km east, 50 km north
    frame = GeoFrame.for_scenario(Origin(**ORIGIN), parse_scenario(planned["scenario"]))
    lat, lon = frame.to_geodetic(start["x"] * 1000, start["y"] * 1000)
    assert (loader.wp(0).x, loader.wp(0).y) == pytest.approx((lat, lon), abs=1e-5)


def test_export_qgc_plan_has_the_no_fly_fence(client, planned):
    body = {"plan": planned, "origin": ORIGIN, "format": "plan", "end": "loiter"}
    r = client.post("/export", json=body)
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "application/json"
    doc = r.json()
    assert doc["fileType"] == "Plan" and doc["mission"]["items"]
    assert len(doc["geoFence"]["circles"]) == len(planned["scenario"]["no_fly_zones"])


def test_export_whose_return_home_crosses_a_zone_is_409_unless_forced(client, planned):
    """The paper plan's straight line home from the goal runs through no-fly zone 1."""
    body = {"plan": planned, "origin": ORIGIN, "format": "plan", "end": "rtl"}
    r = client.post("/export", json=body)
    assert r.status_code == 409, r.text
    assert "end rtl" in r.json()["detail"] and "no_fly_zones[1]" in r.json()["detail"]
    r = client.post("/export", json={**body, "force": True})
    assert r.status_code == 200, r.text
    assert r.json()["mission"]["items"][-1]["command"] == 20


@pytest.mark.parametrize(
    "edit,loc",
    [
        ({"origin": {**ORIGIN, "lat": 95}}, ["body", "origin", "lat"]),
        ({"origin": None}, ["body", "origin"]),
        ({"format": "kmz"}, ["body", "format"]),
        ({"max_items": 2}, ["body", "max_items"]),
        ({"tolerance_m": -3}, ["body", "tolerance_m"]),
        ({"end": "crash"}, ["body", "end"]),
        ({"aircraft": "concorde"}, ["body", "aircraft"]),
    ],
    ids=["latitude", "no-origin", "format", "max-items", "tolerance", "end", "aircraft"],
)
def test_bad_export_request_is_422(client, planned, edit, loc):
    r = client.post("/export", json={"plan": planned, "origin": ORIGIN, **edit})
    assert r.status_code == 422, r.text
    assert loc in [e["loc"] for e in r.json()["detail"]], r.text


def test_export_of_a_broken_plan_is_422(client, planned):
    broken = {**planned, "path": planned["path"][:10]}
    r = client.post("/export", json={"plan": broken, "origin": ORIGIN})
    assert r.status_code == 422
    assert ["body", "plan", "path"] in [e["loc"] for e in r.json()["detail"]], r.text


def _short_flight() -> dict:
    scenario = flat_scenario(4000, (500, 500, 300), (3500, 3500, 300), 2, max_curvature=0.001)
    return hand_plan(scenario, [(1500, 1500, 300), (2500, 2500, 300)]).model_dump(mode="json")


def test_validation_job_flies_the_plan(client):
    conditions = {"wind_from_deg": 90.0, "wind_speed_ms": 5.0, "turbulence": "light"}
    body = {"plan": _short_flight(), "aircraft": "c172x", "origin": ORIGIN, **conditions}
    r = client.post("/jobs/validate", json=body)
    assert r.status_code == 202, r.text
    assert r.json()["kind"] == "validate"
    deadline, states = time.monotonic() + 120, []
    while time.monotonic() < deadline:
        status = client.get(r.json()["url"]).json()
        if not states or states[-1] != status["state"]:
            states.append(status["state"])
        if status["state"] in ("done", "failed", "cancelled"):
            break
        time.sleep(0.02)
    assert status["state"] == "done", status["error"]
    assert states[-2:] == ["running", "done"]
    report = status["result"]
    assert report["aircraft"] == "c172x" and isinstance(report["flyable"], bool)
    assert report["duration_s"] > 30 and len(report["track"]) > 10
    assert report["conditions"] == conditions
    assert "mission" not in report
    json.dumps(report, allow_nan=False)


def test_validation_job_flies_the_exported_mission(client):
    body = {"plan": _short_flight(), "aircraft": "c172x", "origin": ORIGIN, "mission": True}
    r = client.post("/jobs/validate", json=body)
    assert r.status_code == 202, r.text
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        status = client.get(r.json()["url"]).json()
        if status["state"] in ("done", "failed", "cancelled"):
            break
        time.sleep(0.05)
    assert status["state"] == "done", status["error"]
    mission = status["result"]["mission"]
    assert mission["waypoints"] >= 1 and mission["end_action"] == "loiter"
    assert mission["acceptance_radius_m"] == 50.0


@pytest.mark.parametrize(
    "edit,loc",
    [
        ({"aircraft": "concorde"}, ["body", "aircraft"]),
        ({"origin": {"lat": 1}}, ["body", "origin", "lon"]),
        ({"wind_speed_ms": 41}, ["body", "wind_speed_ms"]),
        ({"wind_from_deg": -1}, ["body", "wind_from_deg"]),
        ({"turbulence": "storm"}, ["body", "turbulence"]),
        ({"mission": "yes please"}, ["body", "mission"]),
    ],
)
def test_bad_validation_request_is_422(client, edit, loc):
    r = client.post("/jobs/validate", json={"plan": _short_flight(), **edit})
    assert r.status_code == 422
    assert loc in [e["loc"] for e in r.json()["detail"]], r.text
