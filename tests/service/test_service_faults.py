"""Fault injection against live servers: its children SIGKILLed under load, SIGTERM under
load and with a trickling client, slow and hanging-up clients, a thousand slow connections.

Each test that kills or stops a server has its own. Every socket here is on loopback and
closed by the test itself."""

from __future__ import annotations

import signal
import socket
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import psutil
import pytest

from tests.service.service_live import running_server
from tests.service.test_service_resilience import _kind

pytestmark = pytest.mark.slow

# The targets (a plan answers 200 within 20 s of a kill) are figures, printed here and by
# benchmarks/service_resilience.py; this bound only catches a pool that does not recover,
# whatever else the machine is running (a replacement worker imports and warms up first).
RECOVERY_S = 60


def _body(scenario: dict, samples=400, max_fe=20000) -> dict:
    """About 1 s of planning on this 2-core machine."""
    return {
        "scenario": {**scenario, "path": {**scenario["path"], "samples": samples}},
        "max_fe": max_fe,
    }


def _children(server, kind: str) -> list[psutil.Process]:
    return [p for p in psutil.Process(server.proc.pid).children() if _kind(p) == kind]


def _health(url: str) -> tuple[int, dict]:
    r = httpx.get(url + "/health", timeout=5)
    return r.status_code, r.json()


def _wait(predicate, timeout_s: float, what: str):
    deadline = time.monotonic() + timeout_s
    while not (value := predicate()):
        assert time.monotonic() < deadline, f"not within {timeout_s} s: {what}"
        time.sleep(0.05)
    return value


def _post_plans(url: str, bodies: list[dict]) -> list[httpx.Response]:
    with ThreadPoolExecutor(len(bodies)) as ex:
        return list(ex.map(lambda b: httpx.post(url + "/plan", json=b, timeout=120), bodies))


@pytest.fixture(scope="module")
def victim(tmp_path_factory):
    with running_server(tmp_path_factory.mktemp("faults"), workers=2, queue_size=8) as s:
        yield s


@pytest.fixture(scope="module")
def scenario(victim) -> dict:
    return httpx.get(victim.url + "/scenarios/paper-table3").json()


def test_every_child_is_a_worker_or_the_resource_tracker(victim):
    kinds = [_kind(p) for p in psutil.Process(victim.proc.pid).children()]
    assert sorted(kinds) == ["tracker", "worker", "worker"], kinds  # no Manager process


def test_worker_killed_under_four_plans_fails_at_most_its_own(victim, scenario):
    """The dead worker's task is retried once, so none fails; the other three never notice."""
    bodies = [{**_body(scenario), "seed": seed} for seed in range(4)]
    with ThreadPoolExecutor(1) as ex:
        answers = ex.submit(_post_plans, victim.url, bodies)
        _wait(lambda: _health(victim.url)[1]["running"] == 2, 30, "two plans running")
        _children(victim, "worker")[0].kill()
        killed = time.monotonic()
        codes = [r.status_code for r in answers.result()]
    assert set(codes) <= {200, 503} and codes.count(503) <= 1, codes
    assert codes.count(200) >= 3
    recovered = _first_plan(victim.url, scenario, killed)
    print(f"worker killed under 4 plans: codes {codes}; a new plan 200 {recovered:.1f} s on")
    assert recovered < RECOVERY_S
    _wait(lambda: _health(victim.url)[1]["status"] == "ok", RECOVERY_S, "health ok again")


def _first_plan(url: str, scenario: dict, since: float) -> float:
    """Seconds from ``since`` until a small POST /plan answers 200 (a queued plan waits for
    a replacement worker, so one request is enough)."""
    r = httpx.post(url + "/plan", json=_body(scenario, max_fe=1000), timeout=60)
    assert r.status_code == 200, r.text
    return time.monotonic() - since


def test_health_is_never_ok_while_plans_would_fail(victim, scenario):
    """Kill every worker: /health goes 503 at once, and whenever it says ok, a plan succeeds."""
    for worker in _children(victim, "worker"):
        worker.kill()
    killed = time.monotonic()
    status, health = _wait(
        lambda: (h := _health(victim.url))[0] == 503 and h, 2, "health 503 after the kill"
    )
    assert health["status"] == "unavailable" and health["workers_ready"] == 0
    ready_at = float("nan")
    with ThreadPoolExecutor(1) as ex:
        planned = ex.submit(_first_plan, victim.url, scenario, killed)
        while not planned.done():
            status, health = _health(victim.url)
            assert (status == 200) == (health["workers_ready"] > 0), health
            if status == 200:
                ready_at = time.monotonic() - killed
                break
            time.sleep(0.05)
        recovered = planned.result()
    print(f"all workers killed: /health 200 {ready_at:.1f} s on, a plan 200 {recovered:.1f} s on")
    assert recovered < RECOVERY_S
    r = httpx.post(victim.url + "/plan", json=_body(scenario, max_fe=1000), timeout=60)
    assert r.status_code == 200, "/health said the pool serves, yet a plan failed"
    assert _health(victim.url)[1]["workers_replaced"] >= 2


def test_resource_tracker_killed_under_load_is_replaced(victim, scenario):
    (tracker,) = _children(victim, "tracker")
    with ThreadPoolExecutor(1) as ex:
        answers = ex.submit(_post_plans, victim.url, [_body(scenario)] * 3)
        _wait(lambda: _health(victim.url)[1]["running"] >= 1, 30, "a plan running")
        tracker.kill()
        killed = time.monotonic()
        assert [r.status_code for r in answers.result()] == [200] * 3
    print(f"resource tracker killed under 3 plans: all 200, {time.monotonic() - killed:.1f} s")
    new = _wait(lambda: _children(victim, "tracker"), 5, "a new resource tracker")
    assert new[0].pid != tracker.pid
    for worker in _children(victim, "worker"):  # replacements are spawned with the new one
        worker.kill()
    recovered = _first_plan(victim.url, scenario, time.monotonic())
    print(f"tracker killed, then the workers: a plan 200 {recovered:.1f} s after the workers")
    assert recovered < RECOVERY_S
    _wait(lambda: _health(victim.url)[1]["status"] == "ok", RECOVERY_S, "health ok again")


def _trickle(port: int, stop: threading.Event, interval_s: float = 0.5) -> socket.socket:
    """A client that sends a POST's headers, then its body one byte at a time."""
    sock = socket.create_connection(("127.0.0.1", port))
    sock.sendall(
        b"POST /plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        b"Content-Length: 100000\r\n\r\n{"
    )

    def drip():
        while not stop.wait(interval_s):
            try:
                sock.sendall(b" ")
            except OSError:
                return

    threading.Thread(target=drip, daemon=True).start()
    return sock


def _port(server) -> int:
    return int(server.url.rsplit(":", 1)[1])


def test_sigterm_finishes_plans_in_flight_then_exits_despite_a_trickling_client(
    tmp_path, paper_scenario
):
    stop = threading.Event()
    settings = dict(workers=2, shutdown_timeout_s=10, body_timeout_s=60)
    with running_server(tmp_path, allow_503=True, **settings) as s:  # the trickler's 503
        sock = _trickle(_port(s), stop)
        try:
            with ThreadPoolExecutor(1) as ex:
                bodies = [_body(paper_scenario, max_fe=3000)] * 3
                answers = ex.submit(_post_plans, s.url, bodies)
                _wait(lambda: _health(s.url)[1]["running"] == 2, 30, "two plans running")
                s.proc.send_signal(signal.SIGTERM)
                signalled = time.monotonic()
                codes = [r.status_code for r in answers.result()]
            s.proc.wait(timeout=20)
            gone = time.monotonic() - signalled
        finally:
            stop.set()
            sock.close()
    assert codes == [200] * 3, codes
    print(f"SIGTERM with 3 plans in flight and a trickling client: gone {gone:.1f} s on")
    assert gone < 10 + 5  # the graceful window, then cancelling and stopping the workers


def test_slow_body_gets_408_and_a_hang_up_is_one_info_line(tmp_path):
    stop = threading.Event()
    with running_server(tmp_path, workers=1, body_timeout_s=1.5, warm_up=False) as s:
        sock = _trickle(_port(s), stop, interval_s=0.2)
        try:
            sock.settimeout(10)
            answer = b""
            while chunk := sock.recv(4096):
                answer += chunk
        finally:
            stop.set()
            sock.close()
        assert answer.startswith(b"HTTP/1.1 408 ") and b"UAVPLAN_BODY_TIMEOUT_S" in answer
        hang_up = socket.create_connection(("127.0.0.1", _port(s)))
        hang_up.sendall(
            b"POST /plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            b'Content-Length: 5000\r\n\r\n{"scenario": '
        )
        time.sleep(0.3)
        hang_up.close()
        _wait(lambda: "hung up" in s.log_text(), 5, f"the hang-up logged:\n{s.log_text()}")
    log = s.log_text()
    assert log.count("hung up during POST /plan") == 1
    assert "internal error" not in log and "Traceback" not in log


def test_a_thousand_slow_connections_are_closed_and_others_served(tmp_path, paper_scenario):
    """1000 clients that never finish their headers: each is closed at the header timeout,
    and a real request meanwhile is served."""
    with running_server(tmp_path, workers=1, header_timeout_s=3, warm_up=False) as s:
        socks = []
        try:
            for _ in range(1000):
                sock = socket.create_connection(("127.0.0.1", _port(s)))
                sock.sendall(b"POST /plan HTTP/1.1\r\nHost: x\r\n")  # and nothing more
                socks.append(sock)
            opened = time.monotonic()
            r = httpx.post(s.url + "/plan", json=_body(paper_scenario, max_fe=500), timeout=60)
            assert r.status_code == 200
            closed = 0
            for sock in socks:
                sock.settimeout(max(0.1, opened + 3 + 10 - time.monotonic()))
                try:
                    while sock.recv(4096):
                        pass
                    closed += 1
                except (TimeoutError, OSError):
                    pass
            elapsed = time.monotonic() - opened
        finally:
            for sock in socks:
                sock.close()
        print(f"1000 slow connections: {closed} closed by the server {elapsed:.1f} s on")
        assert closed == 1000
        assert httpx.get(s.url + "/health").status_code == 200
