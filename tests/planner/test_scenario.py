import json
import math
import subprocess
import sys

import pytest
from uavplan.planner.errors import UserError
from uavplan.planner.scenario import MAX_SAMPLES, load_scenario, parse_scenario

from .conftest import flat_scenario


def test_shipped_paper_scenario_has_design_values():
    s = load_scenario()
    assert s.name == "paper-table3" and s.unit == "km"
    assert (s.start.x, s.start.y, s.start.z) == (100, 50, 0.15)
    assert (s.goal.x, s.goal.y, s.goal.z) == (950, 500, 0.15)
    assert [(r.x, r.y, r.radius) for r in s.radars] == [
        (260, 370, 80),
        (450, 90, 80),
        (800, 230, 100),
    ]
    assert [(a.x, a.y, a.radius) for a in s.artillery] == [(305, 196, 100), (800, 400, 80)]
    assert [(z.x, z.y, z.radius) for z in s.no_fly_zones] == [(350, 500, 100), (600, 300, 60)]
    assert len(s.terrain.peaks) == 7 and s.terrain.cell == 1.0
    assert math.isclose(s.uav.max_curvature, 1 / 30, rel_tol=1e-5)
    assert (s.path.control_points, s.path.samples) == (13, 100)


def _error(doc) -> str:
    with pytest.raises(UserError) as info:
        parse_scenario(doc)
    return str(info.value)


@pytest.mark.parametrize(
    "change, field",
    [
        ({"start": {"x": -50, "y": 0, "z": 1}}, "start.x"),
        ({"goal": {"x": 5, "y": 0, "z": 99}}, "goal.z"),
        ({"start": {"x": -5, "y": 0, "z": 0.05}}, "start.z"),  # under terrain + clearance
        ({"no_fly_zones": [{"x": -5, "y": 0, "radius": 1}]}, "start"),
        ({"radars": [{"x": 0, "y": 0, "radius": -1}]}, "radars.0.radius"),
        ({"artillery": [{"x": 0, "y": 0, "radius": 0}]}, "artillery.0.radius"),
        ({"bounds": {"x": [5, -5], "y": [-10, 10], "z": [0, 10]}}, "bounds.x"),
        ({"path": {"control_points": 0, "samples": 5}}, "path.control_points"),
        ({"path": {"control_points": 3, "samples": 3}}, "path.samples"),
        ({"path": {"control_points": 3, "samples": MAX_SAMPLES + 1}}, "path.samples"),
        ({"unit": "miles"}, "unit"),
        (
            {"uav": {"max_curvature": 0.5, "max_climb_deg": 95, "min_clearance": 0.1}},
            "uav.max_climb_deg",
        ),
        (
            {"terrain": {"type": "grid", "origin": [0, 0], "cell": 1, "heights": [[1, 2], [3]]}},
            "terrain.heights",
        ),
        (
            {"terrain": {"type": "grid", "origin": [0, 0], "cell": 1, "heights": []}},
            "terrain.heights",
        ),
        ({"terrain": {"type": "peaks", "cell": 1e-6, "peaks": []}}, "terrain.cell"),
        ({"surprise": 1}, "surprise"),
        ({"path": {"threat_distance": "closest"}}, "path.threat_distance"),
        ({"goal": {"x": -5, "y": 0, "z": 1}}, "goal: (-5.0, 0.0, 1.0) is the start"),
        ({"goal": {"x": -4.5, "y": 0.5, "z": 3}}, "closer than one terrain cell"),
        ({"goal": {"x": -5, "y": 0, "z": 4}}, "goal: (-5.0, 0.0) is 0 km from start"),
    ],
)
def test_bad_input_names_the_field(change, field):
    assert field in _error(flat_scenario(**change))


def test_missing_field_is_named():
    doc = flat_scenario()
    del doc["uav"]
    assert "uav" in _error(doc)


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity"])
def test_nan_and_infinity_in_json_text_are_refused(literal):
    text = json.dumps(flat_scenario()).replace('"x": -5,', f'"x": {literal},', 1)
    assert "start.x" in _error(text)


def test_nan_in_python_dict_is_refused():
    assert "radars.0.x" in _error(flat_scenario(radars=[{"x": float("nan"), "y": 0, "radius": 1}]))


def test_schema_command_prints_json_schema():
    out = subprocess.run(
        [sys.executable, "-m", "uavplan", "schema"], capture_output=True, text=True, check=True
    ).stdout
    schema = json.loads(out)
    assert {"bounds", "start", "goal", "terrain", "uav"} <= set(schema["properties"])


@pytest.mark.parametrize(
    "change, field",
    [
        ({"no_fly_zones": [{"x": 0, "y": 1e308, "radius": 1}]}, "no_fly_zones.0.y"),
        ({"radars": [{"x": 0, "y": 0, "radius": 1, "weight": 1e308}]}, "radars.0.weight"),
        ({"bounds": {"x": [-1e300, 10], "y": [-10, 10], "z": [0, 10]}}, "bounds.x"),
    ],
)
def test_absurd_magnitudes_are_refused_by_field(change, field):
    assert field in _error(flat_scenario(**change))


def test_ends_one_cell_apart_are_a_mission():
    doc = flat_scenario(goal={"x": -4, "y": 0, "z": 1})  # cell 1.0
    assert parse_scenario(doc).goal.x == -4
    assert parse_scenario(
        flat_scenario(path={"threat_distance": "sample"})
    ).path.threat_distance == ("sample")


def test_many_bad_cells_make_one_short_error():
    doc = json.loads(load_scenario().model_dump_json())
    doc["terrain"] = {
        "type": "grid",
        "cell": 10.0,
        "origin": [0.0, 0.0],
        "heights": [["x"] * 60] * 100,
    }
    with pytest.raises(UserError) as err:
        parse_scenario(doc)
    text = str(err.value)
    assert (
        len(text) < 1000 and text.count("terrain.heights") == 5 and "and 5995 more errors" in text
    )


def test_a_terrain_grid_wholly_outside_the_bounds_is_refused():
    doc = json.loads(load_scenario().model_dump_json())
    doc["terrain"] = {
        "type": "grid",
        "cell": 10.0,
        "origin": [5000.0, 5000.0],
        "heights": [[0.0] * 3] * 2,
    }
    with pytest.raises(UserError, match=r"terrain.origin: the grid covers x \[5000, 5030\]"):
        parse_scenario(doc)
    doc["terrain"]["origin"] = [995.0, 595.0]  # overlapping a corner: taken as given
    assert parse_scenario(doc).terrain.origin == (995.0, 595.0)
