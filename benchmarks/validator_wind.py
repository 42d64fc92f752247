"""The shipped plans flown in wind with light turbulence: the verdict and the speed.

python benchmarks/validator_wind.py            # valley plan (Aerosonde) and paper plan (c172x)
python benchmarks/validator_wind.py --valley   # the valley plan only (seconds, not minutes)

Each plan is the CLI's default (``uavplan plan SCENARIO``: GBSO-CR, seed 1, the default budget;
the valley planned with the Aerosonde's limits), flown in still air and in 10 and 20 m/s from
the west (a tailwind: both plans run east) and from the north (a crosswind), with light
turbulence.
"""

from __future__ import annotations

import sys
import time

from uavplan.planner.planning import make_plan
from uavplan.planner.scenario import load_scenario
from uavplan.validator import Conditions, validate_plan

from uavplan.commands import with_aircraft_limits

WINDS = ((0.0, 0.0), (270.0, 10.0), (0.0, 10.0), (270.0, 20.0), (0.0, 20.0))


def row(label: str, plan, aircraft: str, conditions: Conditions) -> None:
    wall, cpu = time.perf_counter(), time.process_time()
    r = validate_plan(plan, aircraft, conditions=conditions)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    kinds = ", ".join(sorted({v["limit"] for v in r["violations"]})) or "-"
    e = r["errors"]
    store = r.get("fuel") or r.get("energy")
    unit = "kg" if "fuel" in r else "Wh"
    used, left, reserve = (store[f"{k}_{unit.lower()}"] for k in ("used", "remaining", "reserve"))
    print(
        f"| {label} | {aircraft} | {conditions.wind_from_deg:.0f}/{conditions.wind_speed_ms:.0f} "
        f"{conditions.turbulence} | {'yes' if r['flyable'] else 'no'} | {kinds} | "
        f"{r['duration_s']:.0f} | {e['cross_track_max_m']} / {e['altitude_max_m']} | "
        f"{used:.1f} / {left:.1f} / {reserve:.1f} {unit} | {r['duration_s'] / wall:.0f}x "
        f"({r['duration_s'] / cpu:.0f}x per CPU s) |",
        flush=True,
    )


def main() -> None:
    print(
        "| plan | aircraft | wind | flyable | violations | flight s | cross / alt max m "
        "| used / left / reserve | speed |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    valley = make_plan(with_aircraft_limits(load_scenario("valley"), "aerosonde"), seed=1)
    for wind in WINDS:
        row("valley", valley, "aerosonde", Conditions(*wind, "light"))
    if "--valley" in sys.argv[1:]:
        return
    paper = make_plan(load_scenario("paper-table3"), seed=1)
    for wind in WINDS:
        row("paper", paper, "c172x", Conditions(*wind, "light"))


if __name__ == "__main__":
    main()
