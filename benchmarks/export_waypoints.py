"""Waypoint counts, maximum deviation and export time of the MAVLink export, per shipped scenario.

    python benchmarks/export_waypoints.py [--max-fe 20000] [--seed 1] [SCENARIO ...]

Plans each scenario with GBSO-CR, then exports it at the default tolerance (half the 50 m
acceptance radius) and at a few others.  The deviation is the largest 3D distance between the
planned spline and the straight legs of the mission.
"""

from __future__ import annotations

import argparse
import time

from uavplan.mission.geo import DEFAULT_ORIGIN
from uavplan.mission.mavlink import export_with_mission
from uavplan.planner.plandoc import parse_plan
from uavplan.planner.planning import make_plan
from uavplan.planner.scenario import load_scenario, shipped_scenarios

TOLERANCES_M = (None, 5.0, 10.0, 50.0, 100.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", default=sorted(shipped_scenarios()))
    parser.add_argument("--max-fe", type=int, default=20000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    print(
        f"{'scenario':<16}{'tolerance m':>12}{'waypoints':>10}{'items':>7}"
        f"{'max dev m':>11}{'export s':>10}  feasible  notes"
    )
    for name in args.scenarios:
        plan = parse_plan(make_plan(load_scenario(name), seed=args.seed, max_fe=args.max_fe))
        for tolerance in TOLERANCES_M:
            started = time.perf_counter()
            _, _, _, mission = export_with_mission(
                plan, DEFAULT_ORIGIN, "wpl", tolerance_m=tolerance
            )
            elapsed = time.perf_counter() - started
            print(
                f"{name:<16}{mission.tolerance_m:>12.1f}{mission.waypoints:>10}"
                f"{len(mission.items):>7}{mission.max_deviation_m:>11.2f}{elapsed:>10.3f}"
                f"  {str(plan.feasible):<8}  {'; '.join(mission.notes)}"
            )


if __name__ == "__main__":
    main()
