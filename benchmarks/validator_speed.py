"""Validator speed: simulated seconds per wall-clock second, for both aircraft.

python benchmarks/validator_speed.py          # valley (Aerosonde), 150 km of paper (c172x)
python benchmarks/validator_speed.py --paper  # and the whole paper plan (~7 h simulated)
"""

from __future__ import annotations

import sys
import time

import numpy as np
from uavplan.planner.plandoc import parse_plan
from uavplan.planner.planning import make_plan
from uavplan.planner.scenario import load_scenario
from uavplan.validator import validate_plan
from uavplan.validator.synthetic import hand_plan


def timed(plan, aircraft: str, label: str) -> dict:
    t, cpu = time.perf_counter(), time.process_time()
    report = validate_plan(plan, aircraft)
    wall, cpu = time.perf_counter() - t, time.process_time() - cpu
    sim = report["duration_s"]
    kinds = sorted({v["limit"] for v in report["violations"]})
    print(
        f"{label:<30} {aircraft:<9} {sim:>7.0f} sim s {wall:>6.1f} wall s {sim / wall:>5.0f}x "
        f"real time ({sim / cpu:.0f}x per CPU s)  flyable={report['flyable']} "
        f"end={report['end']} violations={kinds}"
    )
    return report


def paper_prefix(paper: dict, km: float):
    """The first ``km`` of the paper scenario as a straight plan at cruise height."""
    sc = dict(paper["scenario"])
    start = np.array([sc["start"]["x"], sc["start"]["y"], sc["start"]["z"]])
    axis = np.array([sc["goal"]["x"], sc["goal"]["y"], 0.0]) - start * [1, 1, 0]
    axis /= np.linalg.norm(axis)
    goal = start + axis * km
    goal[2] = start[2]
    sc["goal"] = dict(zip("xyz", goal.tolist(), strict=True))
    sc["path"] = {"control_points": 3, "samples": 100}
    free = [start + (goal - start) * f for f in (0.25, 0.5, 0.75)]
    return hand_plan(sc, free)


def main() -> None:
    paper = make_plan(load_scenario("paper-table3"), seed=1)
    valley = make_plan(load_scenario("valley"), seed=1)
    timed(parse_plan(valley), "aerosonde", "valley plan")
    timed(paper_prefix(paper, 150.0), "c172x", "paper scenario, first 150 km")
    if "--paper" in sys.argv[1:]:
        timed(parse_plan(paper), "c172x", "paper plan (seed 1, 20000 FEs)")


if __name__ == "__main__":
    main()
