"""Probe every aircraft's limits in JSBSim and print them against V^2/(g tan phi).

python benchmarks/aircraft_probe.py           # print
python benchmarks/aircraft_probe.py --write   # also store them in aircraft/<name>.json "probed"

Besides the limits at 300 m, the envelope at sea level, 1500 m and 3000 m, and where the profile
names a book figure (``book_climb``), the climb rate at the book's speed against the book.
"""

from __future__ import annotations

import json
import sys
import time

from uavplan.aircraft import FOLDER, profile_names
from uavplan.validator.probe import probe_aircraft

KEEP = (
    "min_turn_radius_m",
    "max_climb_deg",
    "max_dive_deg",
    "turn",
    "climb",
    "dive",
    "altitude_m",
    "jsbsim_version",
    "envelope",
    "book_climb",
)


def main() -> None:
    write = "--write" in sys.argv[1:]
    for name in profile_names():
        t = time.perf_counter()
        probed = probe_aircraft(name, envelope=True)
        wall = time.perf_counter() - t
        turn = probed["turn"]
        print(
            f"{name}: R_min {probed['min_turn_radius_m']} m (V {turn['airspeed_mps']} m/s, "
            f"bank {turn['bank_deg']} deg; V^2/(g tan phi) {turn['formula_radius_m']} m, "
            f"{turn['formula_error_pct']:+.2f} %), climb {probed['max_climb_deg']} deg, "
            f"dive {probed['max_dive_deg']} deg  [{wall:.1f} s wall]"
        )
        for row in probed["envelope"]:
            print(
                f"  {row['altitude_m']:>6.0f} m: R_min {row['min_turn_radius_m']} m, climb "
                f"{row['max_climb_deg']} deg ({row['climb_rate_fpm']} ft/min), dive "
                f"{row['max_dive_deg']} deg"
            )
        if "book_climb" in probed:
            book = probed["book_climb"]
            print(
                f"  book: {book['rate_fpm']} ft/min at {book['airspeed_mps']} m/s, "
                f"{book['altitude_m']:.0f} m, against {book['book_rate_fpm']} ft/min "
                f"({book['error_pct']:+.1f} %)"
            )
        if write:
            path = FOLDER / f"{name}.json"
            profile = json.loads(path.read_text())
            profile["probed"] = {k: probed[k] for k in KEEP if k in probed}
            path.write_text(json.dumps(profile, indent=2) + "\n")


if __name__ == "__main__":
    main()
