"""A server with an API key, one worker, no queue and a short request timeout."""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest

from tests.service.service_live import API_KEY, make_client, running_server, wait_idle


@pytest.fixture(scope="module")
def strict(tmp_path_factory):
    settings = dict(
        api_key=API_KEY, workers=1, queue_size=0, request_timeout_s=0.5, job_timeout_s=1.5
    )
    with running_server(tmp_path_factory.mktemp("strict"), **settings) as s:
        yield s


@pytest.fixture
def authed(strict, checker):
    with make_client(strict, checker, API_KEY) as c:
        yield c


@pytest.fixture
def anonymous(strict, checker):
    with make_client(strict, checker) as c:
        yield c


@pytest.mark.parametrize(
    "method,path",
    [
        ("GET", "/scenarios"),
        ("GET", "/scenarios/paper-table3"),
        ("POST", "/plan"),
        ("POST", "/jobs/plan"),
        ("GET", "/jobs/x"),
        ("DELETE", "/jobs/x"),
        ("GET", "/openapi.json"),
        ("GET", "/docs"),
        ("GET", "/nowhere"),
    ],
)
def test_every_endpoint_but_health_needs_the_key(strict, anonymous, method, path):
    assert anonymous.get("/health").status_code == 200
    r = anonymous.request(method, path, json={})
    assert r.status_code == 401 and r.headers["WWW-Authenticate"] == "Bearer"
    wrong = {"Authorization": "Bearer not-the-key"}
    assert anonymous.request(method, path, json={}, headers=wrong).status_code == 401
    assert anonymous.request(method, path, headers={"Authorization": API_KEY}).status_code == 401


def test_the_page_is_open_but_not_a_way_around_the_key(anonymous):
    assert anonymous.get("/").status_code != 401  # the page asks for the key itself
    sneaky = anonymous.get("/static/../openapi.json")
    assert sneaky.status_code in (401, 404) and "paths" not in sneaky.text


def test_the_key_opens_the_api(authed):
    assert authed.get("/scenarios").status_code == 200
    lower = {"Authorization": f"bearer {API_KEY}"}  # the scheme is case-insensitive (RFC 7235)
    assert authed.get("/scenarios", headers=lower).status_code == 200
    spec = authed.get("/openapi.json").json()
    assert spec["components"]["securitySchemes"]["bearer"]["scheme"] == "bearer"
    assert spec["paths"]["/health"]["get"]["security"] == []


def test_slow_plan_times_out_with_504_and_frees_the_worker(authed):
    scenario = authed.get("/scenarios/paper-table3").json()
    r = authed.post("/plan", json={"scenario": scenario, "max_fe": 100000})
    assert r.status_code == 504 and "UAVPLAN_REQUEST_TIMEOUT_S" in r.json()["detail"]
    deadline = time.monotonic() + 5
    while authed.get("/health").json()["in_flight"]:
        assert time.monotonic() < deadline, "the timed-out plan kept its worker"
        time.sleep(0.05)
    quick = {"scenario": scenario, "max_fe": 200, "init": "random"}  # well within the 0.5 s
    assert authed.post("/plan", json=quick).status_code == 200


def test_full_pool_answers_429_at_once(authed, strict):
    scenario = authed.get("/scenarios/paper-table3").json()
    job = authed.post("/jobs/plan", json={"scenario": scenario, "max_fe": 100000})
    assert job.status_code == 202
    with ThreadPoolExecutor(4) as ex:
        t0 = time.monotonic()
        answers = list(
            ex.map(lambda _: authed.post("/plan", json={"scenario": scenario}), range(4))
        )
        elapsed = time.monotonic() - t0
    assert [a.status_code for a in answers] == [429] * 4
    assert elapsed < 1.0, "a full pool must refuse, not wait"
    assert authed.delete(f"/jobs/{job.json()['id']}").json()["state"] == "cancelled"


def test_job_past_its_deadline_fails_and_frees_the_worker(authed):
    scenario = authed.get("/scenarios/paper-table3").json()
    scenario["path"]["samples"] = 1000  # about 9 s of work
    wait_idle(authed)
    job = authed.post("/jobs/plan", json={"scenario": scenario, "max_fe": 100000}).json()
    time.sleep(2.0)
    status = authed.get(job["url"]).json()
    assert status["state"] == "failed" and "UAVPLAN_JOB_TIMEOUT_S" in status["error"]
    deadline = time.monotonic() + 2
    while authed.get("/health").json()["in_flight"]:
        assert time.monotonic() < deadline, "the expired job kept its worker"
        time.sleep(0.05)


def test_server_refuses_bad_settings(tmp_path):
    with pytest.raises(BaseException, match="exited 2"), running_server(tmp_path, workers="many"):
        pass
    log = next(tmp_path.glob("server-*.log")).read_text()
    assert "UAVPLAN_WORKERS" in log and "Traceback" not in log


def test_health_is_open_without_key(strict):
    assert httpx.get(strict.url + "/health").json()["status"] == "ok"
