"""Jobs against a live server: queued -> running -> done, progress, cancel, unknown ids."""

from __future__ import annotations

import time

import pytest

from tests.service.service_live import follow_job, submit_job, wait_idle


def test_job_goes_queued_running_done(client, paper_scenario):
    wait_idle(client)
    blockers = [submit_job(client, paper_scenario, 60000, seed) for seed in (1, 2)]  # both workers
    job = submit_job(client, paper_scenario, 60000, seed=5)
    assert job["state"] == "queued" and job["kind"] == "plan"
    states, status, progress = follow_job(client, job["id"])
    assert states == ["queued", "running", "done"], states
    assert status["error"] is None
    assert status["created_at"] <= status["started_at"] <= status["finished_at"]
    plan = status["result"]
    assert plan["evaluations"] == 60000 and plan["seed"] == 5
    assert progress and all(p["total"] == 60000 and 0 < p["done"] <= 60000 for p in progress)
    assert [p["done"] for p in progress] == sorted(p["done"] for p in progress)
    for b in blockers:
        assert follow_job(client, b["id"])[1]["state"] == "done"


def test_cancel_queued_and_running_jobs(client, paper_scenario):
    wait_idle(client)
    running = [submit_job(client, paper_scenario, 100000, seed) for seed in (1, 2)]
    queued = submit_job(client, paper_scenario, 100000, seed=3)
    deadline = time.monotonic() + 30
    while client.get(f"/jobs/{running[0]['id']}").json()["state"] != "running":
        assert time.monotonic() < deadline
        time.sleep(0.01)
    for job in (queued, *running):
        r = client.delete(f"/jobs/{job['id']}")
        assert r.status_code == 200 and r.json()["state"] == "cancelled"
    t0 = time.monotonic()
    wait_idle(client)
    assert time.monotonic() - t0 < 5, "cancelled jobs kept the workers busy"
    for job in (queued, *running):
        assert client.get(f"/jobs/{job['id']}").json()["state"] == "cancelled"
    # DELETE on a finished job forgets it
    assert client.delete(f"/jobs/{queued['id']}").status_code == 200
    assert client.get(f"/jobs/{queued['id']}").status_code == 404


def test_unknown_job_is_404(client):
    assert client.get("/jobs/does-not-exist").status_code == 404
    assert client.delete("/jobs/does-not-exist").status_code == 404


def test_bad_job_body_is_422(client, paper_scenario):
    r = client.post("/jobs/plan", json={"scenario": paper_scenario, "algorithm": "nope"})
    assert r.status_code == 422
    assert ["body", "algorithm"] in [e["loc"] for e in r.json()["detail"]]


def test_experiment_job_gives_results_json(client, paper_scenario):
    from uavplan.planner.experiment import run_one

    body = {"scenario": paper_scenario, "algorithms": ["gbso-cr", "de"], "runs": 2, "max_fe": 2000}
    job = client.post("/jobs/experiment", json=body)
    assert job.status_code == 202 and job.json()["kind"] == "experiment"
    states, status, progress = follow_job(client, job.json()["id"])
    assert status["state"] == "done", status["error"]
    results = status["result"]
    assert results["reference"] == "gbso-cr" and results["runs"] == 2
    assert results["algorithms"]["gbso-cr"]["vs_reference"] is None
    assert set(results["algorithms"]["de"]["vs_reference"]) == {
        "cost",
        "runtime_s",
        "feasible_rate",
    }
    assert results["algorithms"]["de"]["costs"][1] == run_one(paper_scenario, "de", 2, 2000)["cost"]


@pytest.mark.parametrize(
    "edit,loc",
    [
        ({"runs": 0}, ["body", "runs"]),
        ({"runs": 1000}, ["body", "runs"]),
        ({"algorithms": ["de", "de"]}, ["body", "algorithms"]),
        ({"algorithms": ["de", "sa"]}, ["body", "algorithms", 1]),
        ({"algorithms": []}, ["body", "algorithms"]),
    ],
    ids=["no-runs", "too-much-work", "twice", "unknown", "none"],
)
def test_bad_experiment_is_422(client, paper_scenario, edit, loc):
    r = client.post("/jobs/experiment", json={"scenario": paper_scenario, **edit})
    assert r.status_code == 422
    assert loc in [e["loc"] for e in r.json()["detail"]], r.text
