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
    """The pool's workers: the server's live spawned children (the resource tracker is not
    one)."""
    return [p for p in psutil.Process(server_pid).children() if _kind(p) == "worker"]


def _kind(process: psutil.Process) -> str | None:
    """worker, tracker (multiprocessing's resource tracker), or None: gone, or a zombie."""
    try:
        if process.status() == psutil.STATUS_ZOMBIE:
            return None
        command = " ".join(process.cmdline())
    except psutil.Error:
        return None
    if "resource_tracker" in command:
        return "tracker"
    return "worker" if "spawn_main" in command else "other"


def _wait_health(client, predicate, timeout_s=30.0) -> dict:
    deadline = time.monotonic() + timeout_s
    while not predicate(health := client.get("/health").json()):
        assert time.monotonic() < deadline, f"health never became as wanted: {health}"
        time.sleep(0.05)
    return health


def test_job_whose_workers_die_twice_fails_and_the_pool_recovers(client, server, paper_scenario):
    """The first death is retried (transparently), the second fails the job."""
    wait_idle(client)
    replaced0 = client.get("/health").json()["workers_replaced"]
    slow = _slow_body(paper_scenario)  # long enough to be killed twice, even on a quiet machine
    job = submit_job(client, slow["scenario"], slow["max_fe"])
    killed: set[int] = set()
    for _ in range(2):
        # the job (or its retry) runs; or both deaths came in the first round, when the retry
        # went to the other worker killed with it
        health = _wait_health(client, lambda h: h["running"] == 1 or not h["jobs_unfinished"])
        if not health["jobs_unfinished"]:
            break
        workers = _worker_processes(server.proc.pid)
        assert not killed & {w.pid for w in workers}  # the replacements, not the dying
        for worker in workers:
            worker.kill()
            killed.add(worker.pid)
        psutil.wait_procs(workers, timeout=5)
        noticed = replaced0 + len(killed)
        _wait_health(client, lambda h: h["workers_replaced"] >= noticed)  # noqa: B023
    status = follow_job(client, job["id"])[1]
    assert status["state"] == "failed" and "worker process died" in status["error"], status
    assert "retried" in status["error"]
    r = client.post("/plan", json={"scenario": paper_scenario, "max_fe": 2000})
    assert r.status_code == 200, r.text
    health = _wait_health(client, lambda h: h["status"] == "ok")
    assert health["workers_alive"] == len(_worker_processes(server.proc.pid)) == 2
