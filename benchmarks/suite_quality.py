"""Quality on the scenario suite (benchmarks/suite): gap of each run to the best cost known.

    python benchmarks/suite_quality.py                     # seeded GBSO-CR, 20 000 FEs, seeds 1-5
    python benchmarks/suite_quality.py --init random       # the paper's random initialisation
    python benchmarks/suite_quality.py --best-known --seeds 3   # refresh the table: every
                                                    # algorithm (--specs), 10x the budget
    python benchmarks/suite_quality.py --dir DIR    # another set (generate.py --offset N --out
                                                    # DIR), its table in DIR/best_known.json

Prints, per scenario, the mean, median and worst gap ``(cost - best) / best`` over the seeds and
how many runs are feasible, then the suite's figures: the median scenario's mean gap, the worst
scenario mean, the worst run, runs more than 2 % / 5 % off, feasible runs.  An infeasible run
counts as an infinite gap.  The ``arc`` columns read every run and the best-known path
again with their samples evenly spaced by arc length (see ``report``): the paper's cost is
the measure, this reading says how much of a gap is the parameterisation of the curve.

``benchmarks/suite/best_known.json`` holds, per scenario, the best feasible cost any run has
reached, with who reached it and the decision vector; any run of this script that beats it
writes the new best there (so the table is refreshed whenever any run beats it).  On loading,
every stored vector is evaluated again: an entry whose cost no longer matches (the problem
changed) is reported and dropped.

Runs go to ``--workers`` spawned processes (one BLAS thread each); each run's time includes
the route stage.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from multiprocessing import get_context
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
SUITE = HERE / "suite"
# scenario folder and best-known table of each set
SETS = {
    "suite": (SUITE / "scenarios", SUITE / "best_known.json"),
    "holdout": (SUITE / "holdout", SUITE / "holdout_best_known.json"),
}
ALGORITHMS = ("gbso-cr", "gbso", "ga", "de", "shade")


def scenario_names(holdout: bool = False) -> list[str]:
    sys.path.insert(0, str(SUITE))
    from generate import HOLDOUT_OFFSET, suite

    return [f"{k}-{s}" for k, s in suite(HOLDOUT_OFFSET if holdout else 0)]


def run(name, algorithm, init, seed, max_fe, copies, cells, folder, route, seeded, race, polish):
    """One run in a worker: the best cost, violation, FEs and time (route stage included)."""
    from uavplan.planner import planning
    from uavplan.planner.problem import PathProblem
    from uavplan.planner.scenario import Scenario

    scenario = Scenario.model_validate_json((Path(folder) / f"{name}.json").read_text())
    problem = PathProblem(scenario)
    problem.evaluate(problem.sample(1, np.random.default_rng(0)))  # JIT warm-up
    planning.SEED_COPIES = copies
    planning.ROUTE_OPTIONS = replace(planning.ROUTE_OPTIONS, cells=cells, **route)
    if seeded:
        planning.SEEDED_OPTIONS = seeded
    planning.RACE_TIE, planning.RACE_FE = race
    planning.POLISH_SHARE = polish
    t0 = time.perf_counter()
    r, _ = planning.seeded_minimize(problem, algorithm, seed, max_fe, init=init)
    return {
        "name": name,
        "algorithm": algorithm,
        "init": init,
        "seed": seed,
        "max_fe": max_fe,
        "cost": r.cost,
        "violation": r.violation,
        "evaluations": r.evaluations,
        "wall_s": time.perf_counter() - t0,
        "x": r.x.tolist(),
    }


def load_best(names: list[str], folder: str, best_file: Path) -> dict:
    """The stored table, each entry checked by evaluating its vector again."""
    table = json.loads(best_file.read_text()) if best_file.exists() else {}
    for name in list(table):
        if name in names and not _still_valid(table[name], Path(folder) / f"{name}.json"):
            print(f"stale best-known entry dropped: {name} ({table[name]['cost']})")
            del table[name]
    return table


def _still_valid(entry: dict, scenario_file: Path) -> bool:
    """Whether the entry's vector is still feasible at its stored cost (the problem may have
    changed since it was written: a stricter constraint, another reading of a term)."""
    return _valid(str(scenario_file), entry["cost"], tuple(entry["x"]))


@functools.cache
def _valid(scenario_file: str, cost: float, x: tuple) -> bool:
    from uavplan.planner.problem import PathProblem
    from uavplan.planner.scenario import Scenario

    scenario = Scenario.model_validate_json(Path(scenario_file).read_text())
    f, v = PathProblem(scenario).evaluate(np.array(x)[None])
    return bool(v[0] == 0 and abs(f[0] - cost) <= 1e-6 * abs(cost))


def record_best(table: dict, rec: dict) -> bool:
    """Keep ``rec`` if it is feasible and beats the scenario's best, or its own spec's best
    (``by_spec``, keyed ``algorithm:init:max_fe``); True if the table changed."""
    name = rec["name"]
    if rec["violation"] != 0:
        return False
    entry = table.get(name)
    by_spec = dict(entry.get("by_spec", {})) if entry else {}
    spec = f"{rec['algorithm']}:{rec['init']}:{rec['max_fe']}"
    changed = spec not in by_spec or rec["cost"] < by_spec[spec]["cost"]
    if changed:
        by_spec[spec] = {"cost": rec["cost"], "seed": rec["seed"]}
    if entry is None or rec["cost"] < entry["cost"]:
        entry = {k: rec[k] for k in ("cost", "algorithm", "init", "seed", "max_fe", "x")}
        changed = True
    table[name] = {**entry, "by_spec": dict(sorted(by_spec.items()))}
    return changed


def save_best(table: dict, best_file: Path, folder: str) -> None:
    """Write the table, keeping any better entry another process wrote meanwhile, if it is
    still valid (not the stale entry this process dropped on loading)."""
    on_disk = json.loads(best_file.read_text()) if best_file.exists() else {}
    for name, entry in on_disk.items():
        mine = table.get(name)
        ours = mine is not None and entry["x"] == mine["x"]
        if not ours and not _still_valid(entry, Path(folder) / f"{name}.json"):
            continue  # nor its by_spec, written under the same old problem
        if mine is None or entry["cost"] < mine["cost"]:
            table[name] = {**entry, "by_spec": mine.get("by_spec", {}) if mine else {}}
        specs = table[name].setdefault("by_spec", {})
        for spec, best in entry.get("by_spec", {}).items():
            if spec not in specs or best["cost"] < specs[spec]["cost"]:
                specs[spec] = best
        table[name]["by_spec"] = dict(sorted(specs.items()))
    tmp = best_file.with_name(f".{best_file.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps({k: table[k] for k in sorted(table)}, indent=1) + "\n")
    os.replace(tmp, best_file)


def spec_table(table: dict, names: list[str]) -> None:
    """Each spec's best cost per scenario, as the gap to the scenario's best (- : no feasible
    run of that spec)."""
    specs = sorted({s for n in names for s in table[n].get("by_spec", {})})
    labels = [f"{a} {i} {int(fe) // 1000}k" for a, i, fe in (s.split(":") for s in specs)]
    print(f"{'scenario':14s} {'best':>10s} " + " ".join(f"{s:>21s}" for s in labels))
    for n in names:
        row, best = table[n].get("by_spec", {}), table[n]["cost"]
        cells = [
            f"{(row[s]['cost'] / best - 1) * 100:20.2f}%" if s in row else f"{'-':>21s}"
            for s in specs
        ]
        print(f"{n:14s} {best:10.2f} " + " ".join(cells))


def report(records: list[dict], table: dict, names: list[str], folder: str) -> None:
    """Per scenario the mean, median and worst gap of the runs to the best-known cost, then
    the ``arc`` columns: each run's path and the best-known path read again with their samples
    evenly spaced by arc length (``PathProblem.even_arc_terms``), the run's gap to the best
    path in that reading.  The paper's cost sums its threat terms over legs even in the spline
    parameter, and a path can race through a circle on far-apart control points and pay for
    few legs; where the paper's gap is large and the arc gap is not, the best-known path is
    cheaper by its parameterisation, not by what it flies."""
    print(
        f"{'scenario':14s} {'best':>10s} {'mean%':>7s} {'median%':>7s} {'worst%':>7s} feasible"
        f" {'arc mean%':>9s} {'arc worst%':>10s}"
    )
    means, gaps, feasible, walls, arc_means, arc_gaps = [], [], 0, [], [], []
    for name in names:
        rows = [r for r in records if r["name"] == name]
        best = table[name]["cost"]
        g = np.array(
            [(r["cost"] - best) / best * 100 if r["violation"] == 0 else np.inf for r in rows]
        )
        a = _arc_gaps(rows, table[name], folder)
        ok = sum(r["violation"] == 0 for r in rows)
        feasible += ok
        means.append(g.mean())
        gaps += g.tolist()
        arc_means.append(a.mean())
        arc_gaps += a.tolist()
        walls += [r["wall_s"] for r in rows]
        print(
            f"{name:14s} {best:10.2f} {g.mean():7.2f} {np.median(g):7.2f} {g.max():7.2f} "
            f"{ok:>3d}/{len(rows):<4d} {a.mean():9.2f} {a.max():10.2f}"
        )
    gaps = np.array(gaps)
    print(
        f"\nmedian scenario {np.median(means):.2f} %, worst scenario mean {max(means):.2f} %, "
        f"worst run {gaps.max():.2f} %, runs > 2 %: {(gaps > 2).sum()}/{len(gaps)}, "
        f"> 5 %: {(gaps > 5).sum()}/{len(gaps)}, feasible {feasible}/{len(gaps)}, "
        f"scenarios with mean > 2 %: {sum(m > 2 for m in means)}/{len(means)}; "
        f"time per run (route stage included) median {np.median(walls):.2f} s"
    )
    print(
        f"read by even arc length, against the best-known paths read the same way: median "
        f"scenario {np.median(arc_means):.2f} %, worst scenario mean {max(arc_means):.2f} %, "
        f"worst run {max(arc_gaps):.2f} %"
    )


def _arc_gaps(rows: list[dict], entry: dict, folder: str) -> np.ndarray:
    """The runs' gaps (%) to the best-known path, both read by even arc length (an infeasible
    run counts as an infinite gap)."""
    from uavplan.planner.problem import PathProblem
    from uavplan.planner.scenario import Scenario

    scenario = Scenario.model_validate_json((Path(folder) / f"{rows[0]['name']}.json").read_text())
    problem = PathProblem(scenario)
    X = np.array([entry["x"]] + [r["x"] for r in rows])
    read = problem.even_arc_terms(X).sum(1)
    ok = np.array([r["violation"] == 0 for r in rows])
    return np.where(ok, (read[1:] - read[0]) / read[0] * 100, np.inf)


def _scenarios_in(folder: Path, best_file: Path) -> list[str]:
    """The names of the scenario files in ``folder`` (other JSON files, e.g. run records, are
    left out with a note)."""
    from pydantic import ValidationError
    from uavplan.planner.scenario import Scenario

    names = []
    for path in sorted(folder.glob("*.json")):
        if path == best_file:
            continue
        try:
            Scenario.model_validate_json(path.read_text())
            names.append(path.stem)
        except ValidationError:
            print(f"not a scenario, left out: {path}", file=sys.stderr)
    return names


def _options(text: str) -> dict:
    """``a=1,b=0.5,c=1:2,d=1:`` -> {"a": 1, "b": 0.5, "c": (1.0, 2.0), "d": (1.0,)} (numbers,
    and tuples of numbers joined or ended by ``:``; 0/1 also serve as booleans)."""
    pairs = [kv.split("=") for kv in text.split(",") if kv]
    return {
        k: _number(v) if ":" not in v else tuple(float(p) for p in v.split(":") if p)
        for k, v in pairs
    }


def _with_schedule(options: dict) -> dict:
    """``eps_rho=0.5`` and the like become ``epsilon=EpsilonSchedule(rho=0.5)``."""
    from uavplan.planner.optimizers.epsilon import EpsilonSchedule

    eps = {k[4:]: v for k, v in options.items() if k.startswith("eps_")}
    rest = {k: v for k, v in options.items() if not k.startswith("eps_")}
    return {**rest, "epsilon": EpsilonSchedule(**eps)} if eps else rest


def _number(v: str):
    return float(v) if "." in v or "e" in v else int(v)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--algorithm", default="gbso-cr", choices=ALGORITHMS)
    ap.add_argument("--init", default="routes", choices=("routes", "random"))
    ap.add_argument("--max-fe", type=int, default=20000)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--copies", type=int, default=None, help="default: planning.SEED_COPIES")
    ap.add_argument(
        "--cells",
        type=int,
        default=None,
        help="the grid's floor, which the resolution rule may raise (planning.ROUTE_OPTIONS)",
    )
    ap.add_argument("--race-tie", type=float, default=None, help="default: planning.RACE_TIE")
    ap.add_argument("--race-fe", type=int, default=None, help="default: planning.RACE_FE")
    ap.add_argument("--polish", type=float, default=None, help="default: planning.POLISH_SHARE")
    ap.add_argument("--only", help="comma-separated scenario names")
    ap.add_argument(
        "--route",
        default="",
        help="route-stage options to try, e.g. grow=0.005,taut=0 (planner.routes.RouteOptions)",
    )
    ap.add_argument(
        "--seeded",
        default="",
        help="optimizer options for seeded runs to try, e.g. step_fraction=0.05",
    )
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--best-known", action="store_true", help="run --specs at 10x the budget")
    ap.add_argument(
        "--specs",
        default="gbso-cr:routes," + ",".join(f"{a}:random" for a in ALGORITHMS),
        help="ALGORITHM:INIT pairs that --best-known runs",
    )
    ap.add_argument(
        "--holdout",
        action="store_true",
        help="the holdout set (suite/holdout, its own holdout_best_known.json): for checking "
        "that a choice made on the suite carries over, never for making one",
    )
    ap.add_argument(
        "--dir",
        type=Path,
        help="another set: every DIR/*.json, with its best-known table in DIR/best_known.json "
        "(e.g. a fresh one from generate.py --offset 200 --out DIR; refresh it with "
        "--best-known first)",
    )
    ap.add_argument("--json", help="also write every run's record here")
    ap.add_argument("--no-record", action="store_true", help="leave the best-known table alone")
    ap.add_argument("--report", metavar="JSON", help="only print the figures of stored --json runs")
    ap.add_argument(
        "--backfill",
        metavar="JSON",
        help="record the runs of a stored --json file in the table (by_spec included)",
    )
    ap.add_argument("--table", action="store_true", help="print each spec's best per scenario")
    args = ap.parse_args(argv)
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    from uavplan.planner import planning

    copies = planning.SEED_COPIES if args.copies is None else args.copies
    cells = planning.ROUTE_OPTIONS.cells if args.cells is None else args.cells
    if args.dir:  # a set of one's own: its scenarios and its own best-known table there
        folder, best_file = args.dir, args.dir / "best_known.json"
        if not best_file.exists() and not args.best_known:
            ap.error(f"--dir: no {best_file}; make it first with --best-known")
        names = _scenarios_in(folder, best_file)
    else:
        folder, best_file = SETS["holdout" if args.holdout else "suite"]
        names = scenario_names(args.holdout)
    folder = str(folder)
    route, seeded = _options(args.route), _options(args.seeded)
    polish = planning.POLISH_SHARE if args.polish is None else args.polish
    race = (
        planning.RACE_TIE if args.race_tie is None else args.race_tie,
        planning.RACE_FE if args.race_fe is None else args.race_fe,
    )
    if seeded:
        seeded = {args.algorithm: _with_schedule(seeded)}
    if args.only:
        names = [n for n in names if n in args.only.split(",")]
    if args.best_known:
        fe = 10 * args.max_fe
        specs = [tuple(spec.split(":")) for spec in args.specs.split(",")]
    else:
        fe = args.max_fe
        specs = [(args.algorithm, args.init)]
    seeds = range(1, args.seeds + 1)
    # seed-major: an interrupted refresh has covered every scenario and spec alike
    jobs = [
        (n, a, i, s, fe, copies, cells, folder, route, seeded, race, polish)
        for s in seeds
        for a, i in specs
        for n in names
    ]
    table = load_best(names, folder, best_file)
    if args.table:
        spec_table(table, [n for n in names if n in table])
        return 0
    if args.backfill:
        for rec in json.loads(Path(args.backfill).read_text()):
            if rec["name"] in names:
                record_best(table, rec)
        save_best(table, best_file, folder)
        return 0
    if args.report:
        records = json.loads(Path(args.report).read_text())
        report(records, table, [n for n in names if n in table], folder)
        return 0
    records = []
    from uavplan.planner.threads import pool_initializer

    spawn = get_context("spawn")
    pool = ProcessPoolExecutor(args.workers, spawn, pool_initializer(args.workers))
    with pool:
        futures = [pool.submit(run, *job) for job in jobs]
        for k, fut in enumerate(as_completed(futures), 1):
            rec = fut.result()
            records.append(rec)
            if not args.no_record and record_best(table, rec):
                save_best(table, best_file, folder)
            print(f"\r{k}/{len(jobs)} runs", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    if args.json:
        Path(args.json).write_text(json.dumps(records))
    if not args.best_known:
        report(records, table, [n for n in names if n in table], folder)
    else:
        for a, i in specs:
            rows = [r for r in records if r["algorithm"] == a and r["init"] == i]
            report(rows, table, [n for n in names if n in table], folder)
            print(f"  ^ {a} init={i} at {fe} FEs\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
