"""The whole paper experiment: 5 algorithms x 25 runs x 20 000 FEs on paper-table3 with
``--workers 2`` (target: <= 120 s wall time on the 2-core machine).  Prints the wall time and
the Table 5 it produced.

    python benchmarks/experiment_full.py [--out DIR] [--workers N] [--runs R]

The output folder is emptied first, so nothing is resumed and the time is the full run.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

from uavplan.planner.experiment import executor_for, run_experiment, table5_markdown
from uavplan.planner.optimizers import ALGORITHMS
from uavplan.planner.scenario import load_scenario


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(Path(tempfile.gettempdir()) / "uavplan-experiment"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--runs", type=int, default=25)
    parser.add_argument("--max-fe", type=int, default=20000)
    args = parser.parse_args()
    out = Path(args.out)
    shutil.rmtree(out / "runs", ignore_errors=True)
    t0 = time.perf_counter()
    with executor_for(args.workers, None) as executor:
        results = run_experiment(
            load_scenario(), list(ALGORITHMS), args.runs, args.max_fe, out, executor
        )
    wall = time.perf_counter() - t0
    runs = len(ALGORITHMS) * args.runs
    print(
        f"{runs} runs x {args.max_fe} FEs with --workers {args.workers}: wall time {wall:.1f} s "
        f"(target <= 120 s); outputs in {out}"
    )
    for name, per in results["algorithms"].items():
        s = per["summary"]
        print(
            f"  {name:8s} cost {s['cost']['mean']:8.1f} +- {s['cost']['std']:7.2f}   "
            f"runtime {s['runtime_s']['mean']:.3f} s   feasible runs {per['feasible_runs']}/"
            f"{args.runs}   min {min(per['costs']):.1f}"
        )
    print()
    print(table5_markdown(results), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
