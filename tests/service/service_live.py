"""Live-server helpers: ``uavplan serve`` in a subprocess, and an httpx client that checks
every response it gets against the server's own OpenAPI document."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import httpx
import pytest
from jsonschema import Draft202012Validator

ROOT = Path(__file__).resolve().parents[2]
API_KEY = "test-key-0123"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, url: str, log: Path, proc: subprocess.Popen):
        self.url, self.log, self.proc = url, log, proc

    def log_text(self) -> str:
        return self.log.read_text(errors="replace")


@contextmanager
def running_server(tmp_path: Path, allow_503: bool = False, **settings):
    """Start ``uavplan serve`` with ``UAVPLAN_*`` settings; wait for /health; stop it after.
    Its log must hold no traceback, and no 500-503 answer but /health's (and 503s at all
    where ``allow_503``: the shutdown cutting a request off)."""
    port = free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("UAVPLAN_")}
    env.update({f"UAVPLAN_{k.upper()}": str(v) for k, v in settings.items()})
    env["PYTHONUNBUFFERED"] = "1"  # the log is read while the server runs
    log = tmp_path / f"server-{port}.log"
    with log.open("w") as out:
        cmd = [sys.executable, "-m", "uavplan", "serve", "--port", str(port)]
        proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=out, stderr=subprocess.STDOUT)
    server = Server(f"http://127.0.0.1:{port}", log, proc)
    try:
        _wait_healthy(server)
        yield server
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    text = server.log_text()
    assert "Traceback" not in text, f"server logged a traceback:\n{text[-4000:]}"
    answers = "\n".join(line for line in text.splitlines() if "GET /health " not in line)
    bad = r'" 50[0-2] ' if allow_503 else r'" 50[0-3] '
    assert not re.search(bad, answers), f"answered 500-503:\n{text[-4000:]}"


def _wait_healthy(server: Server, timeout_s: float = 180.0) -> None:
    """Until a worker is ready: spawned, imported and warmed up (a minute on a loaded machine)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if server.proc.poll() is not None:
            pytest.fail(f"server exited {server.proc.returncode}:\n{server.log_text()}")
        try:
            if httpx.get(server.url + "/health", timeout=1).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.1)
    pytest.fail(f"server not healthy within {timeout_s} s:\n{server.log_text()}")


class OpenAPIChecker:
    """Every response must be declared for its route and status, and match the declared schema."""

    def __init__(self, spec: dict):
        self.spec = spec
        self.routes = [
            (re.compile("^" + re.sub(r"\{[^/]+\}", "[^/]+", path) + "$"), ops)
            for path, ops in spec["paths"].items()
        ]

    def operation(self, method: str, path: str) -> dict | None:
        for pattern, ops in self.routes:
            if pattern.match(path) and method in ops:
                return ops[method]
        return None

    def check(self, response: httpx.Response) -> None:
        request = response.request
        op = self.operation(request.method.lower(), request.url.path)
        if op is None:  # a path outside the API (/docs, /openapi.json, or unknown)
            assert response.status_code < 500, response.text
            return
        declared = op["responses"].get(str(response.status_code))
        assert declared is not None, (
            f"{request.method} {request.url.path} answered {response.status_code}, which its "
            f"OpenAPI entry does not declare: {response.text[:500]}"
        )
        for header in declared.get("headers", {}):
            assert header in response.headers, f"declared header {header} missing"
        content = declared.get("content", {})
        media = response.headers.get("content-type", "").split(";")[0].strip()
        if not content:
            return
        assert media in content, f"{request.url.path}: {media!r} is not among {list(content)}"
        schema = content[media].get("schema")
        if media == "application/json" and schema is not None:
            root = {**schema, "components": self.spec["components"]}
            errors = list(Draft202012Validator(root).iter_errors(response.json()))
            assert not errors, f"{request.method} {request.url.path} {response.status_code}: " + (
                "; ".join(f"{list(e.absolute_path)}: {e.message}" for e in errors[:5])
            )


def make_client(server: Server, checker: OpenAPIChecker, api_key: str | None = None):
    def hook(response: httpx.Response) -> None:
        response.read()
        checker.check(response)

    headers = {"Authorization": f"Bearer {api_key}"} if api_key else {}
    return httpx.Client(
        base_url=server.url, headers=headers, timeout=120, event_hooks={"response": [hook]}
    )


def submit_job(client, scenario, max_fe, seed=1) -> dict:
    r = client.post("/jobs/plan", json={"scenario": scenario, "max_fe": max_fe, "seed": seed})
    assert r.status_code == 202, r.text
    assert r.headers["Location"] == r.json()["url"] == f"/jobs/{r.json()['id']}"
    return r.json()


def follow_job(client, job_id, timeout_s=60.0) -> tuple[list[str], dict, list[dict]]:
    """Poll a job until it finishes: the states seen in order, the last status, progress seen."""
    states, progress, deadline = [], [], time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        status = client.get(f"/jobs/{job_id}").json()
        if not states or states[-1] != status["state"]:
            states.append(status["state"])
        if status["progress"]:
            progress.append(status["progress"])
        if status["state"] in ("done", "failed", "cancelled"):
            return states, status, progress
        time.sleep(0.01)
    pytest.fail(f"job {job_id} did not finish: {states}")


def wait_idle(client, timeout_s=30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while client.get("/health").json()["in_flight"] and time.monotonic() < deadline:
        time.sleep(0.05)
    assert client.get("/health").json()["in_flight"] == 0
