"""POST /export refuses a plan whose flown spline breaks a no-fly zone between its samples."""

from __future__ import annotations

from tests.planner.test_flown import arch

ORIGIN = {"lat": 47.0, "lon": 8.0, "alt": 400.0}


def test_a_spline_entering_a_zone_is_refused_with_409_naming_it(client):
    plan = arch().model_dump(mode="json")
    r = client.post("/export", json={"plan": plan, "origin": ORIGIN})
    assert r.status_code == 409
    detail = r.json()["detail"]
    assert "its flown spline enters no_fly_zones[0] by 2 km at (50, 75)" in detail
    assert "force" in detail and "\n" not in detail


def test_an_old_document_without_the_check_is_checked_afresh(client):
    plan = arch().model_dump(mode="json")
    del plan["flown_check"]
    r = client.post("/export", json={"plan": plan, "origin": ORIGIN})
    assert r.status_code == 409 and "no_fly_zones[0] by 2 km" in r.json()["detail"]


def test_force_exports_it_and_the_notes_say_so(client):
    plan = arch().model_dump(mode="json")
    r = client.post("/export", json={"plan": plan, "origin": ORIGIN, "force": True})
    assert r.status_code == 200, r.text
    assert r.text.startswith("QGC WPL 110")
    assert "exported by force although plan: its flown spline" in r.headers["X-Uavplan-Notes"]
