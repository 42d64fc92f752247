"""GBSO-CR quality and speed on the shipped scenario and on transformed copies of it.

    python benchmarks/gbso_cr_quality.py [--runs 25] [--max-fe 20000]

Prints, per scenario: mean and std of the best cost over the seeds, how many runs are feasible,
seconds per run and function evaluations per second. The variants (mirrored, shifted, with the
threats moved) check that nothing is tuned to the shipped file.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from uavplan.planner.optimizers import minimize
from uavplan.planner.problem import PathProblem
from uavplan.planner.scenario import parse_scenario, shipped_scenarios


def variants(doc: dict) -> dict[str, dict]:
    (x0, x1) = doc["bounds"]["x"]

    def mirror(d):
        d = json.loads(json.dumps(d))
        for key in ("radars", "artillery", "no_fly_zones"):
            for c in d[key]:
                c["x"] = x0 + x1 - c["x"]
        for p in d["terrain"]["peaks"]:
            p["x"] = x0 + x1 - p["x"]
        for end in ("start", "goal"):
            d[end]["x"] = x0 + x1 - d[end]["x"]
        d["name"] += "-mirrored"
        return d

    def shifted(d):
        d = json.loads(json.dumps(d))
        for key in ("radars", "artillery", "no_fly_zones", "start", "goal"):
            for c in d[key] if isinstance(d[key], list) else [d[key]]:
                c["x"] += 2000
                c["y"] -= 300
        for p in d["terrain"]["peaks"]:
            p["x"] += 2000
            p["y"] -= 300
        d["bounds"]["x"] = [v + 2000 for v in d["bounds"]["x"]]
        d["bounds"]["y"] = [v - 300 for v in d["bounds"]["y"]]
        d["name"] += "-shifted"
        return d

    def moved(d):
        d = json.loads(json.dumps(d))
        d["no_fly_zones"][1]["y"] = 380  # the second zone moves north of the direct line
        d["radars"][2]["y"] = 300
        d["name"] += "-threats-moved"
        return d

    return {v["name"]: v for v in (doc, mirror(doc), shifted(doc), moved(doc))}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=25)
    ap.add_argument("--max-fe", type=int, default=20000)
    ap.add_argument("--algorithm", default="gbso-cr")
    ap.add_argument("--only-shipped", action="store_true")
    args = ap.parse_args()
    doc = json.loads(shipped_scenarios()["paper-table3"].read_text())
    docs = {doc["name"]: doc} if args.only_shipped else variants(doc)
    for name, d in docs.items():
        problem = PathProblem(parse_scenario(d))
        minimize(problem, args.algorithm, seed=0, max_fe=500)  # compile the kernels first
        t0 = time.perf_counter()
        runs = [
            minimize(problem, args.algorithm, seed=s, max_fe=args.max_fe) for s in range(args.runs)
        ]
        wall = time.perf_counter() - t0
        cost = np.array([r.cost for r in runs])
        feasible = sum(r.feasible for r in runs)
        print(
            f"{name:32s} {args.algorithm}: cost mean {cost.mean():8.2f} std {cost.std():7.2f} "
            f"min {cost.min():8.2f} max {cost.max():8.2f} feasible {feasible}/{args.runs}  "
            f"{wall / args.runs:.3f} s/run  {args.runs * args.max_fe / wall:,.0f} FE/s"
        )


if __name__ == "__main__":
    main()
