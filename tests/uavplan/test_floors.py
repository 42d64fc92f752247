"""The house: each package imports only the floors below it."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FLOORS = ["planner", "aircraft", "mission", "validator", "service", "uavplan"]


def imported_packages(folder: Path) -> set[str]:
    found = set()
    for source in folder.rglob("*.py"):
        for node in ast.walk(ast.parse(source.read_text())):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module and not node.level:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            for name in names:
                parts = name.split(".")
                if parts[0] == "uavplan" and len(parts) > 1 and parts[1] in FLOORS:
                    found.add(parts[1])
                elif parts[0] in FLOORS:
                    found.add(parts[0])
    return found


@pytest.mark.parametrize("floor", FLOORS)
def test_no_package_imports_a_floor_above_it(floor):
    above = set(FLOORS[FLOORS.index(floor) + 1 :])
    assert not imported_packages(ROOT / floor) & above


def test_every_import_is_namespaced():
    """Installed names are uavplan.*: nothing imports a bare top-level ``planner`` and the like."""
    bare = set()
    for floor in FLOORS[:-1]:
        for source in (ROOT / floor).rglob("*.py"):
            for node in ast.walk(ast.parse(source.read_text())):
                if isinstance(node, ast.ImportFrom) and node.module and not node.level:
                    if node.module.split(".")[0] in FLOORS[:-1]:
                        bare.add(f"{source.relative_to(ROOT)}: {node.module}")
    assert not bare


def test_the_top_floor_is_seen_to_drive_the_others():
    assert {"planner", "mission", "validator", "service"} <= imported_packages(ROOT / "uavplan")
