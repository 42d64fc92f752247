"""Quality of every optimizer on paper-table3 at 20 000 FEs over seeds 1..R: mean, median, std,
best, feasible runs, runtime.

    python benchmarks/rivals_quality.py [--runs 10] [--workers 2] [--algorithms ga,shade]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np


def one_run(algorithm: str, seed: int, max_fe: int):
    from uavplan.planner.optimizers import minimize
    from uavplan.planner.problem import PathProblem
    from uavplan.planner.scenario import load_scenario

    r = minimize(PathProblem(load_scenario()), algorithm, seed=seed, max_fe=max_fe)
    return r.cost, r.violation, r.feasible_rate, r.runtime_s


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--max-fe", type=int, default=20000)
    parser.add_argument("--algorithms", default="gbso-cr,gbso,ga,de,shade")
    args = parser.parse_args()
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    names = args.algorithms.split(",")
    seeds = range(1, args.runs + 1)
    spawn = multiprocessing.get_context("spawn")  # fresh numpy that reads the BLAS setting
    from uavplan.planner.threads import pool_initializer

    with ProcessPoolExecutor(args.workers, spawn, pool_initializer(args.workers)) as pool:
        futures = {(a, s): pool.submit(one_run, a, s, args.max_fe) for a in names for s in seeds}
        rows = {k: f.result() for k, f in futures.items()}
    print(f"paper-table3, {args.max_fe} FEs, seeds 1..{args.runs}")
    for a in names:
        cost, viol, frate, rt = np.array([rows[a, s] for s in seeds]).T
        print(
            f"  {a:8s} mean {cost.mean():8.1f}  median {np.median(cost):8.1f}  "
            f"std {cost.std(ddof=1) if len(cost) > 1 else 0:7.2f}  best {cost.min():8.1f}  "
            f"feasible {int((viol == 0).sum())}/{len(cost)}  f_rate {frate.mean():.3f}  "
            f"runtime {rt.mean():.3f} s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
