"""Warm plan time, route stage included: ``make_plan`` on one scenario, seeded and unseeded.

    python benchmarks/plan_time.py [SCENARIO] [--runs 10] [--max-fe 20000]

Prints, for ``init=routes`` and ``init=random``, the wall and CPU seconds of whole ``make_plan``
calls (after one warm-up call: numba compiled, terrain rasterised), best and median over the
runs (seeds 1..runs, the two initialisations alternating), and the route stage's own share.
CPU time is this process's own, so it is less inflated than wall time on a shared machine.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from uavplan.planner.planning import make_plan  # noqa: E402
from uavplan.planner.scenario import load_scenario  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default="paper-table3")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--max-fe", type=int, default=20000)
    args = ap.parse_args()
    scenario = load_scenario(args.scenario)
    inits = ("routes", "random")
    wall, cpu, stage, costs = ({i: [] for i in inits} for _ in range(4))
    for init in inits:
        make_plan(scenario, seed=0, max_fe=2000, init=init)  # warm-up
    # the two alternate, seed by seed, so that a noisy spell on a shared machine hits both alike
    for seed in range(1, args.runs + 1):
        for init in inits:
            t0, c0 = time.perf_counter(), time.process_time()
            doc = make_plan(scenario, seed=seed, max_fe=args.max_fe, init=init)
            wall[init].append(time.perf_counter() - t0)
            cpu[init].append(time.process_time() - c0)
            costs[init].append(doc["cost"])
            if doc["route_stage"]:
                stage[init].append(doc["route_stage"]["runtime_s"])
    for init in inits:
        share = f", route stage median {np.median(stage[init]):.3f} s" if stage[init] else ""
        print(
            f"{scenario.name} init={init:6s} {args.max_fe} FEs: wall best {min(wall[init]):.3f} "
            f"median {np.median(wall[init]):.3f} s, CPU best {min(cpu[init]):.3f} median "
            f"{np.median(cpu[init]):.3f} s{share}; cost mean {np.mean(costs[init]):.2f}"
        )


if __name__ == "__main__":
    main()
