import json
import subprocess
import sys

import pytest
from uavplan.planner.plandoc import flown_feasible

from .conftest import flat_scenario


def uavplan(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "uavplan", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def test_plan_writes_the_plan_document_and_plot(tmp_path):
    out, png = tmp_path / "plan.json", tmp_path / "plan.png"
    r = uavplan("plan", "--max-fe", "3000", "--seed", "2", "--out", str(out), "--plot", str(png))
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["evaluations"] == 3000 and doc["algorithm"] == "gbso-cr" and doc["seed"] == 2
    assert len(doc["path"]) == 100 and len(doc["control_points"]) == 15
    assert doc["path"][0] == doc["control_points"][0] == [100, 50, 0.15]
    assert doc["path"][-1] == pytest.approx([950, 500, 0.15])
    assert doc["cost"] == pytest.approx(sum(doc["terms"].values()))
    assert doc["violation"] == pytest.approx(sum(doc["constraints"].values()))
    assert doc["feasible"] == (doc["violation"] == 0)
    assert set(doc["exposure"]) == {"radar", "artillery"}
    assert [h[0] for h in doc["history"]] == sorted(h[0] for h in doc["history"])
    assert png.stat().st_size > 10_000
    line = r.stderr.strip().splitlines()[-1]
    t, e = doc["terms"], doc["exposure"]

    def fig(v):
        return "0" if v == 0 else f"{v:.1f}"

    assert (
        f"paper-table3: cost {doc['cost']:.1f} (radar {fig(t['radar'])}, "
        f"artillery {fig(t['artillery'])}, length {fig(t['length'])}), "
        f"exposure radar {fig(e['radar'])} km, artillery {fig(e['artillery'])} km, feasible, "
        "3000 FEs in "
    ) in line, line


def test_same_seed_gives_the_same_plan(tmp_path):
    docs = []
    for name in ("a.json", "b.json"):
        assert uavplan("plan", "--max-fe", "1000", "--out", str(tmp_path / name)).returncode == 0
        doc = json.loads((tmp_path / name).read_text())
        doc.pop("runtime_s")
        doc["route_stage"].pop("runtime_s")
        docs.append(doc)
    assert docs[0] == docs[1]


@pytest.mark.parametrize(
    "content, words",
    [
        ("{not json", ["not valid JSON"]),
        (
            json.dumps(
                flat_scenario(
                    start={"x": 0, "y": 0, "z": 1}, no_fly_zones=[{"x": 0, "y": 0, "radius": 2}]
                )
            ),
            ["start", "no_fly_zones[0]"],
        ),
        (
            json.dumps(flat_scenario(path={"control_points": 10**6, "samples": 100})),
            ["path.control_points"],
        ),
        (json.dumps(flat_scenario()).replace('"z": 1}', '"z": NaN}', 1), ["start.z"]),
        (json.dumps(flat_scenario(goal={"x": -5, "y": 0, "z": 1})), ["goal", "is the start"]),
        (json.dumps(flat_scenario(goal={"x": -5.5, "y": 0, "z": 1})), ["goal", "terrain cell"]),
    ],
)
def test_bad_scenario_exits_2_with_one_line_and_no_traceback(tmp_path, content, words):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    r = uavplan("plan", str(bad), "--out", str(tmp_path / "never.json"))
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert all(w in r.stderr for w in words), r.stderr
    assert not (tmp_path / "never.json").exists()


def test_missing_file_and_absurd_budget_are_one_line_errors(tmp_path):
    r = uavplan("plan", str(tmp_path / "nope.json"))
    assert r.returncode == 2 and "cannot read" in r.stderr and "Traceback" not in r.stderr
    for budget in ("0", "1e9", "100000000000"):
        r = uavplan("plan", "--max-fe", budget)
        assert r.returncode == 2 and "--max-fe" in r.stderr and "Traceback" not in r.stderr


def test_a_feasible_plan_is_never_printed_beside_no_feasible_path(tmp_path, paper_dict):
    """A zone whose edge lies 1 m from the start, across the way to the goal: grown on the
    route grid it closes every forward way, but the unseeded run still finds a feasible path,
    and the stage's message must not contradict it."""
    start = paper_dict["start"]
    goal = paper_dict["goal"]
    dx, dy = goal["x"] - start["x"], goal["y"] - start["y"]
    norm = (dx * dx + dy * dy) ** 0.5
    centre = {"x": start["x"] + 20.001 * dx / norm, "y": start["y"] + 20.001 * dy / norm}
    paper_dict["no_fly_zones"].append({**centre, "radius": 20.0})
    path, out = tmp_path / "near.json", tmp_path / "plan.json"
    path.write_text(json.dumps(paper_dict))
    r = uavplan("plan", str(path), "--max-fe", "4000", "--out", str(out))
    doc = json.loads(out.read_text())
    assert doc["feasible"] and doc["route_stage"]["blocked"], r.stderr
    assert "no feasible path" not in r.stderr
    assert r.returncode == (0 if flown_feasible(doc) else 1)  # the flown check decides
    assert "the unseeded run found a way" in doc["route_stage"]["blocked"]["message"]
