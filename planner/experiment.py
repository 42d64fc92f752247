"""``uavplan experiment``: the paper's section 4 on one scenario -- R seeded runs of each
algorithm, Table 5 with Wilcoxon rank-sum marks, and Figures 1-3.

- Run ``r`` (1-based) of every algorithm uses seed ``r``, so a run's result depends only on
  (scenario, algorithm, seed, max_fe), never on where or in which order it executes.
- Runs execute on anything with a ``concurrent.futures``-style ``submit``: a local
  ``ProcessPoolExecutor`` (``--workers N``) or a Dask cluster (``--dask ADDRESS``, through
  ``distributed.Client.get_executor()``); ``--dask`` wins when both are given.
- Each finished run is written at once (atomically) to ``OUT/runs/ALG-SEED.json`` with the
  parameters it ran with (scenario, algorithm, seed, max_fe, and a digest of the optimizer and
  problem source); a later experiment with the same ``--out`` reuses the runs whose parameters
  match and reruns the others.
- ``costs`` / ``violations`` are each run's best path under the feasibility rules (a run that
  never found a feasible path reports its least-violating one; ``feasible_runs`` counts them);
  ``feasible_rates`` is equation 11 on the final population; ``runtimes_s`` is the optimizer's
  own wall time inside its worker; ``histories`` are ``[evaluations, best cost, best violation]``
  thinned to at most 200 rows per run.
- Marks (``vs_reference``) come from ``scipy.stats.ranksums(rival, reference)`` at 0.05:
  ``+`` the rival is significantly better (lower cost, lower runtime, higher feasible rate),
  ``-`` significantly worse, ``~`` no significant difference; the reference's own marks are
  ``null``.  The reference is ``gbso-cr``, or the first algorithm listed when it is absent.
- ``std`` is the sample standard deviation (ddof 1, as MATLAB's ``std``; 0 for a single run).
"""

from __future__ import annotations

import csv
import functools
import hashlib
import io
import json
import multiprocessing
import os
import sys
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from scipy.stats import ranksums
from uavplan.planner.errors import UserError
from uavplan.planner.optimizers import ALGORITHMS
from uavplan.planner.optimizers.epsilon import eps_best
from uavplan.planner.planning import seeded_minimize, thin_history
from uavplan.planner.problem import PathProblem
from uavplan.planner.scenario import Scenario, parse_scenario
from uavplan.planner.threads import pool_initializer

REFERENCE = "gbso-cr"
PAPER_ORDER = ("ga", "de", "shade", "gbso", "gbso-cr")
ALPHA = 0.05
RUN_FORMAT = 1


# -- one run (executes in a worker) ------------------------------------------------------------
def run_one(
    scenario_doc: dict, algorithm: str, seed: int, max_fe: int, init: str = "random"
) -> dict:
    """One seeded run, as the JSON-ready record stored in ``OUT/runs``.  ``init="routes"`` seeds
    it from the route stage (its FEs within ``max_fe``, its time in ``runtime_s``)."""
    problem = PathProblem(parse_scenario(scenario_doc))
    problem.evaluate(problem.sample(1, np.random.default_rng(0)))  # JIT warm-up, outside the timing
    r, _ = seeded_minimize(problem, algorithm, seed, max_fe, init=init)
    return {
        "params": run_params(scenario_doc, algorithm, seed, max_fe, init),
        "cost": r.cost,
        "violation": r.violation,
        "feasible_rate": r.feasible_rate,
        "runtime_s": r.runtime_s,
        "evaluations": r.evaluations,
        "x": r.x.tolist(),
        "history": [
            [int(n), round(c, 4), float(f"{v:.6g}")] for n, c, v in thin_history(r.history)
        ],
    }


def run_params(
    scenario_doc: dict, algorithm: str, seed: int, max_fe: int, init: str = "random"
) -> dict:
    """What a stored run must match to be reused: the scenario, the run's settings, and the
    source of the code that computes it (so a changed default or a fixed bug reruns)."""
    canonical = json.dumps(scenario_doc, sort_keys=True, separators=(",", ":"))
    return {
        "format": RUN_FORMAT,
        "code_sha256": code_digest(),
        "scenario_sha256": hashlib.sha256(canonical.encode()).hexdigest(),
        "algorithm": algorithm,
        "seed": seed,
        "max_fe": max_fe,
        "init": init,
    }


@functools.cache
def code_digest() -> str:
    root = Path(__file__).parent
    sources = sorted((root / "optimizers").glob("*.py")) + [
        root / name
        for name in (
            "problem.py",
            "path.py",
            "terrain.py",
            "scenario.py",
            "routes.py",
            "planning.py",
        )
    ]
    digest = hashlib.sha256()
    for path in sources:
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


# -- the experiment -----------------------------------------------------------------------------
def run_experiment(
    scenario: Scenario,
    algorithms: list[str],
    runs: int,
    max_fe: int,
    out_dir: str | Path,
    executor: Executor,
    progress: bool = True,
    init: str = "random",
) -> dict:
    """Run (or resume) the experiment on ``executor`` and write every output to ``out_dir``.

    ``init="random"`` is the paper's Table 5; ``init="routes"`` seeds every algorithm's runs
    from the route stage, whose choice depends on the scenario only, so all get the same seed."""
    out = Path(out_dir)
    run_dir = out / "runs"
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UserError(f"--out: cannot create {str(out)!r} ({err.strerror})") from None
    doc = scenario.model_dump(mode="json")
    # seed-major, so that the algorithms share the machine's load alike
    wanted = [(a, seed) for seed in range(1, runs + 1) for a in algorithms]
    records = {}
    for a, seed in wanted:
        record = _load_run(run_dir / _run_name(a, seed), run_params(doc, a, seed, max_fe, init))
        if record is not None:
            records[a, seed] = record
    pending = [spec for spec in wanted if spec not in records]
    with _bar(len(wanted), len(records), progress) as bar:
        futures = {
            executor.submit(run_one, doc, a, seed, max_fe, init): (a, seed) for a, seed in pending
        }
        try:
            for future in as_completed(futures):
                a, seed = futures[future]
                records[a, seed] = record = future.result()
                write_atomic(run_dir / _run_name(a, seed), json.dumps(record))
                bar.update(1)
        except BaseException:
            for future in futures:
                future.cancel()
            raise
    results = aggregate(scenario.name, algorithms, runs, max_fe, records)
    results["init"] = init
    write_outputs(out, scenario, results, records)
    return results


def _run_name(algorithm: str, seed: int) -> str:
    return f"{algorithm}-{seed}.json"


def _load_run(path: Path, params: dict) -> dict | None:
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and record.get("params") == params else None


@contextmanager
def _bar(total: int, done: int, enabled: bool):
    from tqdm import tqdm

    bar = tqdm(
        total=total,
        initial=done,
        desc="experiment",
        unit="run",
        file=sys.stderr,
        disable=not enabled,
        dynamic_ncols=True,
    )
    try:
        yield bar
    finally:
        bar.close()


def write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


# -- statistics -----------------------------------------------------------------------------------
def mark(rival, reference, higher_is_better: bool = False, alpha: float = ALPHA) -> str:
    """The paper's mark for ``rival`` against ``reference`` by the Wilcoxon rank-sum test."""
    statistic, p = ranksums(rival, reference)
    if not p < alpha:  # also when p is nan
        return "~"
    return "+" if (statistic > 0) == higher_is_better else "-"


def _stats(values) -> dict:
    values = np.asarray(values, dtype=float)
    std = float(values.std(ddof=1)) if len(values) > 1 else 0.0
    return {"mean": float(values.mean()), "std": std}


def reference_of(algorithms: list[str]) -> str:
    return REFERENCE if REFERENCE in algorithms else algorithms[0]


def aggregate(
    scenario_name: str, algorithms: list[str], runs: int, max_fe: int, records: dict
) -> dict:
    """``results.json`` (docs/design.md section 6) from the run records, keyed by (algorithm,
    seed)."""
    seeds = list(range(1, runs + 1))
    per = {}
    for a in algorithms:
        rows = [records[a, s] for s in seeds]
        per[a] = {
            "seeds": seeds,
            "costs": [r["cost"] for r in rows],
            "violations": [r["violation"] for r in rows],
            "feasible_rates": [r["feasible_rate"] for r in rows],
            "runtimes_s": [r["runtime_s"] for r in rows],
            "feasible_runs": sum(r["violation"] == 0 for r in rows),
            "histories": [r["history"] for r in rows],
        }
        per[a]["summary"] = {
            "cost": _stats(per[a]["costs"]),
            "runtime_s": _stats(per[a]["runtimes_s"]),
            "feasible_rate": _stats(per[a]["feasible_rates"]),
        }
    ref = reference_of(algorithms)
    for a in algorithms:
        per[a]["vs_reference"] = (
            None
            if a == ref
            else {
                "cost": mark(per[a]["costs"], per[ref]["costs"]),
                "runtime_s": mark(per[a]["runtimes_s"], per[ref]["runtimes_s"]),
                "feasible_rate": mark(
                    per[a]["feasible_rates"], per[ref]["feasible_rates"], higher_is_better=True
                ),
            }
        )
    return {
        "scenario": scenario_name,
        "max_fe": max_fe,
        "runs": runs,
        "reference": ref,
        "algorithms": per,
    }


# -- Table 5 --------------------------------------------------------------------------------------
TABLE_ROWS = (  # (metric key, label, formats of mean and std)
    ("cost", "f_cost", "{:.1f}", "{:.2f}"),
    ("runtime_s", "runtime(s)", "{:.2f}", "{:.2f}"),
    ("feasible_rate", "f_rate", "{:.3f}", "{:.3f}"),
)


def column_order(algorithms) -> list[str]:
    """The paper's column order (GA, DE, SHADE, GBSO, GBSO-CR), unknown names after."""
    rank = {a: i for i, a in enumerate(PAPER_ORDER)}
    return sorted(algorithms, key=lambda a: rank.get(a, len(PAPER_ORDER)))


def table5_rows(results: dict, formatted: bool = True) -> list[list[str]]:
    per = results["algorithms"]
    cols = column_order(list(per))
    rows = [["", "Algorithm", *(a.upper() for a in cols)]]
    for key, label, fmt_mean, fmt_std in TABLE_ROWS:
        for stat, fmt in (("mean", fmt_mean), ("std", fmt_std)):
            values = [per[a]["summary"][key][stat] for a in cols]
            cells = [fmt.format(x) if formatted else repr(x) for x in values]
            rows.append([label if stat == "mean" else "", stat, *cells])
        marks = [(per[a]["vs_reference"] or {}).get(key, "") for a in cols]
        rows.append(["", "Rank sum test", *marks])
    return rows


def table5_markdown(results: dict) -> str:
    rows = table5_rows(results)
    lines = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])]
    lines += ["| " + " | ".join(r) + " |" for r in rows[1:]]
    per = results["algorithms"]
    feasible = ", ".join(
        f"{a.upper()} {per[a]['feasible_runs']}/{results['runs']}" for a in column_order(list(per))
    )
    notes = [
        "",
        f"Scenario `{results['scenario']}`, {results['runs']} runs of {results['max_fe']} FEs "
        f"per algorithm; marks against {results['reference'].upper()} by the Wilcoxon rank-sum "
        f"test at {ALPHA} (+ better, - worse, ~ no significant difference).",
        f"Runs whose best path is feasible: {feasible}.",
    ]
    return "\n".join(lines + notes) + "\n"


def table5_csv(results: dict) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    rows = table5_rows(results, formatted=False)
    writer.writerow(["metric", "statistic", *rows[0][2:]])
    label = ""
    for row in rows[1:]:
        label = row[0] or label
        writer.writerow([label, *row[1:]])
    return buffer.getvalue()


def write_outputs(out: Path, scenario: Scenario, results: dict, records: dict) -> None:
    from uavplan.planner.experiment_plots import convergence_png, paths_pngs

    write_atomic(out / "results.json", json.dumps(results, separators=(",", ":")))
    write_atomic(out / "table5.md", table5_markdown(results))
    write_atomic(out / "table5.csv", table5_csv(results))
    convergence_png(results, out / "convergence.png")
    paths_pngs(scenario, best_paths(scenario, results, records), out)


def best_paths(scenario: Scenario, results: dict, records: dict) -> dict:
    """Each algorithm's best run (feasibility rules): {name: (sampled path (samples, 3), run)}."""
    problem = PathProblem(scenario)
    paths = {}
    for a, per in results["algorithms"].items():
        i = eps_best(np.array(per["costs"]), np.array(per["violations"]), 0.0)
        record = records[a, per["seeds"][i]]
        positions = problem.curve(np.array(record["x"])[None])[0][0]
        paths[a] = (positions, record)
    return paths


# -- the command ----------------------------------------------------------------------------------
def parse_algorithms(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in ALGORITHMS]
    if not names or unknown:
        raise UserError(
            f"--algorithms: unknown {', '.join(map(repr, unknown)) or 'empty list'}; "
            f"choose from {', '.join(ALGORITHMS)}"
        )
    if len(set(names)) != len(names):
        raise UserError("--algorithms: a name is listed twice")
    return names


@contextmanager
def executor_for(workers: int, dask_address: str | None):
    """A local process pool of ``workers``, or a Dask cluster's executor."""
    if dask_address:
        with _dask_executor(dask_address) as executor:
            yield executor
        return
    # spawned workers with one BLAS thread each: the runs are the parallelism, and OpenBLAS
    # threads fighting over two cores slow the (P, 15) x (15, 3P) decoding products tenfold;
    # the cost kernel keeps to one thread too (side by side, sharing cost ~15 %: planner.threads)
    os.environ["OPENBLAS_NUM_THREADS"] = "1"  # read by the spawned workers' numpy at import
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=pool_initializer(workers),
    )
    try:
        yield pool
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


@contextmanager
def _dask_executor(address: str):
    from distributed import Client

    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as err:
        raise UserError(f"--dask: cannot connect to {address!r} ({err})") from None
    try:
        executor = client.get_executor(pure=False)
        yield executor
        executor.shutdown(wait=True)
    finally:
        client.close()
