"""``uavplan validate`` and ``uavplan aircraft`` through the real CLI entry point."""

import json

import pytest

from tests.validator.conftest import step_climb_plan
from uavplan.cli import main


@pytest.fixture
def plan_file(tmp_path, gentle_plan):
    path = tmp_path / "plan.json"
    path.write_text(gentle_plan.model_dump_json())
    return path


def one_line_error(capsys, needle):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert needle in err
    return err


def test_validate_writes_the_report(plan_file, tmp_path, capsys):
    out = tmp_path / "report.json"
    argv = ["validate", str(plan_file), "--aircraft", "aerosonde", "--origin", "47.4,8.5,400"]
    assert main([*argv, "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    assert report["aircraft"] == "aerosonde" and report["flyable"]
    assert "flyable" in capsys.readouterr().err


def test_validate_to_stdout_and_exit_1_when_not_flyable(tmp_path, capsys):
    path = tmp_path / "climb.json"
    path.write_text(step_climb_plan(300.0).model_dump_json())
    assert main(["validate", str(path), "--aircraft", "aerosonde"]) == 1
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    assert not report["flyable"] and "climb" in captured.err


def test_validate_above_the_aircraft_ceiling_is_not_flyable_exit_1(plan_file, tmp_path, capsys):
    out = tmp_path / "report.json"
    argv = ["validate", str(plan_file), "--origin", "47,8,9000", "--out", str(out)]
    assert main(argv) == 1
    one_line_error(capsys, "NOT flyable (untrimmed: JSBSim cannot trim c172x")
    assert json.loads(out.read_text())["flyable"] is False


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--aircraft", "concorde"], "concorde"),
        (["--origin", "91,8,0"], "latitude"),
        (["--origin", "north"], "origin"),
        (["--wind", "270"], "wind"),
        (["--wind", "270/55"], "wind: speed"),
        (["--wind", "400/5"], "wind: direction"),
        (["--turbulence", "storm"], "turbulence"),
        # an empty value is a mistake, not the default (these used to fly the default)
        (["--origin="], "origin: empty"),
        (["--wind="], "wind: empty"),
        (["--turbulence", ""], "turbulence: empty"),
        (["--aircraft", ""], "aircraft: empty"),
    ],
)
def test_validate_bad_options(plan_file, capsys, extra, needle):
    assert main(["validate", str(plan_file), *extra]) == 2
    one_line_error(capsys, needle)


def test_validate_bad_plan_files(tmp_path, capsys):
    assert main(["validate", str(tmp_path / "missing.json")]) == 2
    one_line_error(capsys, "missing.json")
    broken = tmp_path / "broken.json"
    broken.write_text('{"scenario": {}}')
    assert main(["validate", str(broken)]) == 2
    one_line_error(capsys, "scenario")


def test_aircraft_json(capsys):
    assert main(["aircraft", "aerosonde", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    probed = doc["probed"]
    assert doc["name"] == "aerosonde"
    assert probed["turn"]["formula_radius_m"] > 0 and probed["max_climb_deg"] > 0
    assert abs(probed["turn"]["formula_error_pct"]) < 5


def test_aircraft_text_and_unknown(capsys):
    assert main(["aircraft", "c172x"]) == 0
    text = capsys.readouterr().out
    assert "V^2/(g tan phi)" in text and "max climb" in text
    assert text.count("envelope") == 3 and "against the book" in text
    assert main(["aircraft", "nope"]) == 2
    one_line_error(capsys, "nope")


def test_validate_in_wind_echoes_the_conditions(plan_file, tmp_path):
    out = tmp_path / "report.json"
    argv = ["validate", str(plan_file), "--aircraft", "aerosonde", "--wind", "180/8"]
    assert main([*argv, "--turbulence", "light", "--out", str(out)]) in (0, 1)
    report = json.loads(out.read_text())
    assert report["conditions"] == {
        "wind_from_deg": 180.0,
        "wind_speed_ms": 8.0,
        "turbulence": "light",
    }
