"""Markers given by module: ``quick`` is the subset for a fast check while working
(``python -m pytest -m quick``, under 30 s): the hand-computed planner cases and the properties,
with no JSBSim flight, server, browser or subprocess."""

import pytest

QUICK_MODULES = {
    "tests/planner/test_epsilon.py",
    "tests/planner/test_terrain.py",
    "tests/planner/test_problem.py",
    "tests/planner/test_gbso_cr.py",
    "tests/planner/test_optimizers.py",
    "tests/planner/test_scenario.py",
    "tests/validator/test_aircraft.py",
    "tests/service/test_service_openapi.py",
}


def pytest_collection_modifyitems(config, items):
    root = config.rootpath
    for item in items:
        module = item.path.relative_to(root).as_posix()
        if module in QUICK_MODULES and not item.get_closest_marker("slow"):
            item.add_marker(pytest.mark.quick)
