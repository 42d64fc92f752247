"""Bad input through the installed ``uavplan`` console script: exit 2, one line, no traceback."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = shutil.which("uavplan", path=str(Path(sys.executable).parent)) or shutil.which("uavplan")
pytestmark = pytest.mark.skipif(SCRIPT is None, reason="no uavplan console script")


def run(*args, cwd):
    return subprocess.run(
        [SCRIPT, *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=120
    )


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("files")
    png = folder / "plan.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe")
    plan = folder / "plan.json"
    r = run("plan", "--max-fe", "500", "--out", plan, cwd=folder)
    assert r.returncode in (0, 1), r.stderr
    doc = json.loads(plan.read_text())["scenario"]
    (folder / "scenario.json").write_text(json.dumps(doc))
    text = json.dumps(doc)
    (folder / "duplicate.json").write_text(
        text.replace('"unit": "km"', '"unit": "km", "unit": "m"')
    )
    (folder / "string.json").write_text(text.replace('"x": 100', '"x": "100"', 1))
    (folder / "boolean.json").write_text(text.replace('"weight": 1.0', '"weight": true', 1))
    return folder


BAD = {
    "negative seed": ["plan", "--seed", "-1"],
    "seed not a number": ["plan", "--seed", "one"],
    "plot not a png": ["plan", "--max-fe", "100", "--plot", "x.xyz"],
    "absurd budget": ["plan", "--max-fe", "100000000000"],
    "zero budget": ["plan", "--max-fe", "0"],
    "unknown algorithm": ["plan", "--algorithm", "pso"],
    "plan a png": ["plan", "plan.png"],
    "plan a plan": ["plan", "plan.json"],
    "plan a missing file": ["plan", "nope.json"],
    "plan a folder": ["plan", "."],
    "duplicate key": ["plan", "duplicate.json"],
    "string for a number": ["plan", "string.json"],
    "boolean for a number": ["plan", "boolean.json"],
    "validate a png": ["validate", "plan.png"],
    "validate a scenario": ["validate", "scenario.json"],
    "export a png": ["export", "plan.png", "--origin", "47,8,400"],
    "export a scenario": ["export", "scenario.json", "--origin", "47,8,400"],
    "experiment unknown algorithm": ["experiment", "--algorithms", "gbso-cr", "pso"],
    "experiment zero runs": ["experiment", "--runs", "0"],
    "experiment a plan": ["experiment", "plan.json", "--runs", "1"],
    "serve on port 0": ["serve", "--port", "0"],
    "unknown command": ["fly"],
    "aircraft unknown": ["aircraft", "cessna-999"],
}


@pytest.mark.parametrize("args", BAD.values(), ids=BAD.keys())
def test_bad_input_is_one_line_and_exit_2(files, args):
    r = run(*args, cwd=files)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert len(lines) == 1 and "error" in lines[0], r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_plot_name_is_checked_before_the_plan_is_written(files):
    r = run("plan", "--max-fe", "100", "--out", "fresh.json", "--plot", "x.xyz", cwd=files)
    assert r.returncode == 2 and not (files / "fresh.json").exists()


def test_a_run_that_cannot_write_its_plot_leaves_an_existing_plan_file_alone(files):
    (files / "precious.json").write_text('{"precious": true}')
    r = run("plan", "--max-fe", "100", "--out", "precious.json", "--plot", "no/p.png", cwd=files)
    assert r.returncode == 2 and "--plot" in r.stderr and "no folder" in r.stderr
    assert (files / "precious.json").read_text() == '{"precious": true}'


def test_a_plan_is_not_written_over_its_own_scenario(files):
    (files / "same.json").write_text((files / "scenario.json").read_text())
    r = run("plan", "same.json", "--max-fe", "100", "--out", "same.json", cwd=files)
    assert r.returncode == 2 and "is the input file itself" in r.stderr
    assert (files / "same.json").read_text() == (files / "scenario.json").read_text()


def test_infeasible_plan_exits_1_and_still_writes_the_document(files):
    # 25 FEs are one random population: no path of it clears the shipped scenario's limits
    r = run(
        "plan",
        "--algorithm",
        "de",
        "--init",
        "random",
        "--max-fe",
        "25",
        "--out",
        "bad.json",
        cwd=files,
    )
    doc = json.loads((files / "bad.json").read_text())
    assert not doc["feasible"] and r.returncode == 1 and "INFEASIBLE" in r.stderr


@pytest.mark.parametrize("budget", ["1", "2", "3"])
def test_the_smallest_budgets_plan(files, budget):
    r = run("plan", "--max-fe", budget, "--out", f"tiny{budget}.json", cwd=files)
    doc = json.loads((files / f"tiny{budget}.json").read_text())
    assert r.returncode in (0, 1) and "Traceback" not in r.stderr
    assert doc["evaluations"] == int(budget)


def test_experiment_refuses_to_replace_another_budget(files):
    args = ["experiment", "--runs", "1", "--algorithms", "ga", "--out", "exp"]
    assert run(*args, "--max-fe", "200", cwd=files).returncode == 0
    r = run(*args, "--max-fe", "300", cwd=files)
    assert r.returncode == 2 and "--overwrite" in r.stderr
    assert json.loads((files / "exp" / "results.json").read_text())["max_fe"] == 200
    assert run(*args, "--max-fe", "300", "--overwrite", cwd=files).returncode == 0
    assert json.loads((files / "exp" / "results.json").read_text())["max_fe"] == 300


def test_python_m_uavplan_is_the_console_script():
    r = subprocess.run(
        [sys.executable, "-m", "uavplan", "--help"], capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0 and "Exit status" in r.stdout and "DESIGN" not in r.stdout


def test_serve_on_a_port_in_use_is_one_line_and_exit_2(files):
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        r = run("serve", "--port", port, cwd=files)
    assert r.returncode == 2 and "Address already in use" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
