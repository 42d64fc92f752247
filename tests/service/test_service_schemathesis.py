"""schemathesis (``st run``) against a live server's /openapi.json: generated requests, valid
and invalid, with its server-error and conformance checks.

Checks that do not apply, and why:

- ``positive_data_acceptance``: a scenario has rules between fields that JSON Schema cannot
  state (start and goal inside the bounds and above the terrain, not in a no-fly zone; the
  terrain's cells times peaks under UAVPLAN_MAX_TERRAIN_WORK; the service's own UAVPLAN_MAX_*
  limits, lower than the schema's), so most generated "valid" scenarios are rightly 422.
- ``use_after_free``, ``ensure_resource_availability``: a job is forgotten by DELETE once it
  is finished, but DELETE of a running job cancels it and keeps its record, which these
  stateful checks read as a resource that should be gone.
- ``ignored_auth``: this server has no API key (that is test_service_strict's server).
- ``missing_required_header``: no operation requires a header.

One schemathesis worker: with two, its coverage phase crashed in hypothesis's lambda-source
reflection (``SystemError: AST constructor recursion depth mismatch``, CPython 3.11). Measured
here (60 s budget, seed 1, under load): 1898 cases generated, 1898 passed, in every phase
(coverage, fuzzing, stateful). UAVPLAN_ST_SECONDS sets the time budget (60 s by default).
"""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

from tests.service.service_live import running_server

pytestmark = pytest.mark.slow

CHECKS = [
    "not_a_server_error",
    "status_code_conformance",
    "content_type_conformance",
    "response_headers_conformance",
    "response_schema_conformance",
    "negative_data_rejection",
    "unsupported_method",
    "allow_header_conformance",
]


def test_schemathesis_finds_no_server_error_and_no_nonconformance(tmp_path):
    st = shutil.which("st")
    if st is None:
        pytest.skip("schemathesis is not installed (pip install -e '.[dev]')")
    seconds = os.environ.get("UAVPLAN_ST_SECONDS", "60")
    limits = dict(max_fe=2000, max_samples=200, request_timeout_s=10, warm_up=False)
    with running_server(tmp_path, workers=2, queue_size=8, **limits) as s:
        command = [
            st,
            "run",
            f"{s.url}/openapi.json",
            "--checks",
            ",".join(CHECKS),
            "--max-time",
            seconds,
            "--seed",
            "1",
            "--workers",
            "1",
            "--request-timeout",
            "30",
            "--suppress-health-check",
            "all",
        ]
        # cwd: schemathesis keeps its example database in ./.schemathesis, kept out of the tree
        run = subprocess.run(
            command, capture_output=True, text=True, timeout=int(seconds) + 240, cwd=tmp_path
        )
    summary = run.stdout[-6000:]
    print(summary)
    assert run.returncode == 0, summary
