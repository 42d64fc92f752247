"""Mission upload over MAVLink 2 to a loopback vehicle (tests/mission/vehicle_emulator.py), read
back with MISSION_REQUEST_LIST and compared item by item."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from functools import cache
from pathlib import Path

import pytest
from uavplan.mission.mavlink import (
    VehicleError,
    connect,
    download_items,
    export_mission,
    item_from_message,
    read_mission_file,
    upload_file,
    upload_items,
)
from uavplan.planner.errors import UserError

from tests.mission.test_waypoints import ORIGIN, paper_plan
from tests.mission.vehicle_emulator import VehicleEmulator

pytestmark = pytest.mark.timeout(120)

FAST = {"timeout": 0.25, "retries": 8}


@cache
def _exported(fmt: str, tolerance: float | None) -> str:
    return export_mission(paper_plan(), ORIGIN, fmt, tolerance_m=tolerance)[0]


def mission_file(tmp_path, fmt="plan", tolerance=None):
    path = tmp_path / ("uavplan.mission.plan" if fmt == "plan" else "uavplan.mission.waypoints")
    path.write_text(_exported(fmt, tolerance))
    return path


def same_items(sent, received):
    assert len(received) == len(sent)
    for seq, (a, b) in enumerate(zip(sent, received, strict=True)):
        assert (b.command, b.frame, b.autocontinue) == (a.command, a.frame, a.autocontinue), seq
        assert b.params == pytest.approx(a.params, abs=1e-4), seq
        assert (b.lat, b.lon) == pytest.approx((a.lat, a.lon), abs=1.5e-7), seq  # int 1e7 degrees
        assert b.alt == pytest.approx(a.alt, abs=1e-3), seq


def read_back(vehicle, kind):
    link = connect(vehicle.url, **FAST)
    try:
        return download_items(link, kind)
    finally:
        link.conn.close()


def test_plan_file_uploads_mission_and_fence_and_reads_back(tmp_path):
    path = mission_file(tmp_path)
    content = read_mission_file(path)
    with VehicleEmulator() as vehicle:
        sent = upload_file(path, vehicle.url, report=lambda line: None, **FAST)
        assert sent == {"mission": len(content["mission"]), "fence": 2}
        assert vehicle.acks_sent == [(0, 0), (1, 0)]  # MAV_MISSION_ACCEPTED, mission then fence
        same_items(content["mission"], read_back(vehicle, "mission"))
        fence = read_back(vehicle, "fence")
    same_items(content["fence"], fence)
    assert [f.command for f in fence] == [5004, 5004]  # MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
    radii = [f.params[0] for f in fence]  # the zones' 100 and 60 km, as autopilots read them
    assert 0.95 * 100000 < radii[0] <= 100000 and 0.95 * 60000 < radii[1] <= 60000


def test_waypoints_file_uploads_the_mission_only(tmp_path):
    path = mission_file(tmp_path, "wpl")
    content = read_mission_file(path)
    assert list(content) == ["mission"]
    with VehicleEmulator() as vehicle:
        assert upload_file(path, vehicle.url, report=lambda line: None, **FAST) == {
            "mission": len(content["mission"])
        }
        same_items(content["mission"], read_back(vehicle, "mission"))
        assert vehicle.stores[1] == []


def test_lost_packets_are_retried(tmp_path):
    path = mission_file(tmp_path, tolerance=800.0)  # a short mission keeps this quick
    content = read_mission_file(path)
    assert 10 < len(content["mission"]) < 50
    with VehicleEmulator(drop_rate=0.25, seed=7) as vehicle:
        upload_file(path, vehicle.url, report=lambda line: None, **FAST)
        assert vehicle.dropped >= 3
        vehicle.drop_rate = 0.0
        same_items(content["mission"], read_back(vehicle, "mission"))
        same_items(content["fence"], read_back(vehicle, "fence"))


def test_refusal_is_reported_with_its_reason(tmp_path):
    path = mission_file(tmp_path)
    with VehicleEmulator(capacity=50) as vehicle:
        with pytest.raises(VehicleError, match="refused.*MAV_MISSION_NO_SPACE"):
            upload_file(path, vehicle.url, report=lambda line: None, **FAST)
        assert vehicle.stores[0] == []


def test_silent_vehicle_is_reported():
    with VehicleEmulator(silent=True) as vehicle:
        started = time.monotonic()
        with pytest.raises(VehicleError, match="no heartbeat"):
            connect(vehicle.url, **FAST)
        assert time.monotonic() - started < 5


def test_vehicle_that_ignores_the_mission_protocol_is_reported(tmp_path):
    items = read_mission_file(mission_file(tmp_path))["mission"]
    with VehicleEmulator(mute=True) as vehicle:
        link = connect(vehicle.url, timeout=0.2, retries=2)
        with pytest.raises(VehicleError, match="no answer.*MISSION_COUNT.*2 re-sends"):
            upload_items(link, items)
        link.conn.close()


def test_nobody_listening_is_reported():
    with VehicleEmulator() as vehicle:
        url = vehicle.url
    with pytest.raises(VehicleError, match="no heartbeat"):
        connect(url, **FAST)


@pytest.mark.parametrize("url", ["uavplan.mission.plan", "http://127.0.0.1:80", ""])
def test_bad_connection_string_is_refused(url):
    with pytest.raises(UserError, match="connect"):
        connect(url)


def test_unreadable_mission_file_is_refused(tmp_path):
    bad = tmp_path / "bad.plan"
    bad.write_text('{"fileType": "Plan", "mission": {"items": []}}')
    with pytest.raises(UserError, match="plannedHomePosition"):
        read_mission_file(bad)
    bad.write_text("QGC WPL 110\n0\t1\t0\t16\n")
    with pytest.raises(UserError, match="invalid waypoint line"):
        read_mission_file(bad)
    bad.write_text("hello\n")
    with pytest.raises(UserError, match="neither"):
        read_mission_file(bad)


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "uavplan", *args], capture_output=True, text=True, timeout=60
    )


def test_cli_upload_reports_success_and_refusal(tmp_path):
    path = mission_file(tmp_path)
    with VehicleEmulator() as vehicle:
        run = _cli("upload", str(path), "--connect", vehicle.url, "--timeout", "1")
        assert run.returncode == 0, run.stderr
        assert "mission:" in run.stderr and "fence: 2 items accepted" in run.stderr
    with VehicleEmulator(capacity=10) as vehicle:
        run = _cli("upload", str(path), "--connect", vehicle.url, "--timeout", "1")
        assert run.returncode == 1
        assert run.stderr.count("\n") == 1 and "MAV_MISSION_NO_SPACE" in run.stderr


def stored(vehicle, mission_type=0):
    return [item_from_message(m) for m in vehicle.stores[mission_type]]


# in [dev]; looked for beside this Python too, for a virtual environment that is not activated
MAVPROXY = shutil.which("mavproxy.py") or shutil.which(
    "mavproxy.py", path=str(Path(sys.executable).parent)
)


@pytest.mark.slow
@pytest.mark.skipif(MAVPROXY is None, reason="MAVProxy is not installed (pip install -e '.[dev]')")
def test_mavproxy_loads_our_waypoints_file_into_the_vehicle(tmp_path):
    """A ground station no one here wrote: MAVProxy's ``wp load`` of our .waypoints file."""
    path = mission_file(tmp_path, "wpl")
    expected = read_mission_file(path)["mission"]
    with VehicleEmulator() as vehicle:
        gcs = subprocess.Popen(
            [
                MAVPROXY,
                f"--master={vehicle.url}",
                "--no-state",
                "--default-modules=wp",
                "--mav20",
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            cwd=tmp_path,
        )
        try:
            assert vehicle.heard_gcs.wait(30)
            deadline = time.monotonic() + 40
            while not vehicle.stores[0] and time.monotonic() < deadline:
                time.sleep(2)  # MAVProxy loads its modules after it has seen the vehicle
                gcs.stdin.write(f"wp load {path}\n")
                gcs.stdin.flush()
            gcs.stdin.write("exit\n")
            gcs.stdin.flush()
            output = gcs.communicate(timeout=20)[0]
        finally:
            if gcs.poll() is None:
                gcs.kill()
        assert f"Loaded {len(expected)} waypoints" in output
        assert (0, 0) in vehicle.acks_sent
        same_items(expected, stored(vehicle))


def test_a_plan_document_or_scenario_given_as_a_mission_file_is_named(tmp_path):
    plan = tmp_path / "plan.json"
    plan.write_text(paper_plan().model_dump_json())
    with pytest.raises(UserError, match="is a uavplan plan document, not a mission file"):
        read_mission_file(plan)
    scenario = tmp_path / "scenario.json"
    scenario.write_text(paper_plan().scenario.model_dump_json())
    with pytest.raises(UserError, match="is a uavplan scenario, not a mission file"):
        read_mission_file(scenario)
