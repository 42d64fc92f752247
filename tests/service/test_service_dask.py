"""UAVPLAN_DASK_ADDRESS: the same service, its tasks run on a (local, real) Dask cluster."""

from __future__ import annotations

import time

import pytest

from tests.service.service_live import make_client, running_server

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def dask_server(tmp_path_factory):
    cluster = distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=True, dashboard_address=":0"
    )
    try:
        folder = tmp_path_factory.mktemp("dask")
        with running_server(folder, dask_address=cluster.scheduler_address, workers=2) as s:
            yield s
    finally:
        cluster.close()


def test_plans_and_jobs_run_on_the_cluster(dask_server, checker, paper_scenario):
    with make_client(dask_server, checker) as client:
        health = client.get("/health").json()
        assert health["backend"] == "dask" and health["status"] == "ok"
        assert health["workers"] == health["workers_alive"] == health["workers_ready"] == 1
        r = client.post("/plan", json={"scenario": paper_scenario, "max_fe": 5000, "seed": 2})
        assert r.status_code == 200 and r.json()["evaluations"] == 5000

        job = client.post("/jobs/plan", json={"scenario": paper_scenario, "max_fe": 60000})
        assert job.status_code == 202
        states, deadline = [], time.monotonic() + 60
        while time.monotonic() < deadline:
            status = client.get(job.json()["url"]).json()
            if not states or states[-1] != status["state"]:
                states.append(status["state"])
            if status["state"] in ("done", "failed", "cancelled"):
                break
            time.sleep(0.01)
        assert states[-2:] == ["running", "done"] and status["progress"]["total"] == 60000
        assert status["result"]["evaluations"] == 60000


def test_cancel_on_the_cluster(dask_server, checker, paper_scenario):
    with make_client(dask_server, checker) as client:
        job = client.post("/jobs/plan", json={"scenario": paper_scenario, "max_fe": 100000})
        deadline = time.monotonic() + 30
        while client.get(job.json()["url"]).json()["state"] != "running":
            assert time.monotonic() < deadline
            time.sleep(0.01)
        assert client.delete(job.json()["url"]).json()["state"] == "cancelled"
        time.sleep(0.5)
        assert client.get("/health").json()["in_flight"] == 0
        r = client.post("/plan", json={"scenario": paper_scenario, "max_fe": 2000})
        assert r.status_code == 200
