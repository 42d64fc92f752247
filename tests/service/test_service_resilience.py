"""A client that hangs up, and a worker process that dies: the service recovers from both."""

from __future__ import annotations

import time

import httpx
import psutil
import pytest

from tests.service.service_live import follow_job, submit_job, wait_idle


def _slow_body(scenario: dict) -> dict:
    """1000 samples and 100000 FEs: a run of about 9 s on 2 cores (0.09 s per 1000 FEs)."""
    return {
        "scenario": {**scenario, "path": {**scenario["path"], "samples": 1000}},
        "max_fe": 100000,
    }


def test_client_that_hangs_up_frees_its_worker(client, server, paper_scenario):
    wait_idle(client)
    with pytest.raises(httpx.ReadTimeout):
        httpx.post(server.url + "/plan", json=_slow_body(paper_scenario), timeout=1.0)
    hung_up = time.monotonic()
    wait_idle(client, timeout_s=5)
    assert time.monotonic() - hung_up < 2


def _worker_processes(server_pid: int) -> list[psutil.Process]:
    """The pool's workers: the server's spawned children (the resource tracker is not one)."""
    return [
        p
        for p in psutil.Process(server_pid).children()
        if any("spawn_main" in part for part in p.cmdline())
    ]


def test_killed_worker_fails_its_job_and_the_pool_recovers(client, server, paper_scenario):
    wait_idle(client)
    job = submit_job(client, paper_scenario, 100000)
    deadline = time.monotonic() + 30
    while client.get(f"/jobs/{job['id']}").json()["state"] != "running":
        assert time.monotonic() < deadline
        time.sleep(0.01)
    workers = _worker_processes(server.proc.pid)
    assert len(workers) == 2
    for worker in workers:
        worker.kill()
    status = follow_job(client, job["id"])[1]
    assert status["state"] == "failed" and "worker process died" in status["error"]
    r = client.post("/plan", json={"scenario": paper_scenario, "max_fe": 2000})
    assert r.status_code == 200, r.text
    assert len(_worker_processes(server.proc.pid)) >= 1
