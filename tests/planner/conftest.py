import copy
import json

import pytest
from uavplan.planner.scenario import shipped_scenarios


@pytest.fixture
def paper_dict():
    return json.loads(shipped_scenarios()["paper-table3"].read_text())


def flat_scenario(**overrides):
    """A small scenario on flat ground in km, with nothing in it unless overridden."""
    doc = {
        "name": "flat",
        "unit": "km",
        "bounds": {"x": [-10, 10], "y": [-10, 10], "z": [0, 10]},
        "start": {"x": -5, "y": 0, "z": 1},
        "goal": {"x": 5, "y": 0, "z": 1},
        "terrain": {
            "type": "grid",
            "origin": [-10, -10],
            "cell": 1.0,
            "heights": [[0.0] * 20 for _ in range(20)],
        },
        "radars": [],
        "artillery": [],
        "no_fly_zones": [],
        "uav": {"max_curvature": 0.5, "max_climb_deg": 30, "min_clearance": 0.1},
        "path": {"control_points": 3, "samples": 5},
    }
    out = copy.deepcopy(doc)
    out.update(overrides)
    return out
