"""The scenario suite's generator (benchmarks/suite/generate.py)."""

import importlib.util
import json
from pathlib import Path

import pytest
from uavplan.planner.scenario import Scenario

SUITE = Path(__file__).parents[2] / "benchmarks" / "suite"
_spec = importlib.util.spec_from_file_location("suite_generate", SUITE / "generate.py")
generate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(generate)


def _ends_clear(scenario: Scenario) -> bool:
    t, clear = scenario.terrain_map, scenario.uav.min_clearance
    return all(p.z >= float(t.height(p.x, p.y)) + clear for p in (scenario.start, scenario.goal))


def test_the_committed_sets_are_what_the_generator_draws():
    for folder, offset in ((generate.OUT, 0), (generate.HOLDOUT, generate.HOLDOUT_OFFSET)):
        for kind, seed in generate.suite(offset):
            doc = generate.scenario_doc(kind, seed)
            committed = (folder / f"{doc['name']}.json").read_text()
            assert committed == json.dumps(doc, indent=1) + "\n", doc["name"]


def test_hills_under_an_end_are_drawn_again_rather_than_burying_it():
    # boxed-702 (a fresh set at offset 700) put its goal on ground 0.50 high under a ceiling
    # of 0.5: capped at 0.495, it was 0.027 below the clearance and the scenario invalid
    scenario = Scenario.model_validate(generate.scenario_doc("boxed", 702))
    assert _ends_clear(scenario)


@pytest.mark.parametrize("kind", ["dir-E", "boxed", "line", "defended"])
def test_every_seed_gives_a_valid_scenario_whose_ends_clear_the_terrain(kind):
    for seed in range(700, 760):
        assert _ends_clear(Scenario.model_validate(generate.scenario_doc(kind, seed)))
