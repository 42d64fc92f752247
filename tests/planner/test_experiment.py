"""``uavplan experiment`` end to end at a tiny size, in local processes and on a Dask cluster."""

import copy
import csv
import json

import numpy as np
import pytest
from scipy.stats import ranksums
from uavplan.planner.errors import UserError
from uavplan.planner.experiment import (
    aggregate,
    executor_for,
    mark,
    parse_algorithms,
    run_experiment,
    table5_rows,
)
from uavplan.planner.scenario import load_scenario

from uavplan.cli import main

ALGORITHMS = ["gbso-cr", "gbso", "ga", "de", "shade"]
RUNS, MAX_FE = 2, 500
OUTPUTS = (
    "results.json",
    "table5.md",
    "table5.csv",
    "convergence.png",
    "paths_2d.png",
    "paths_3d.png",
)


def without_runtimes(results):
    """Everything that must not depend on where the runs executed."""
    out = copy.deepcopy(results)
    for per in out["algorithms"].values():
        del per["runtimes_s"], per["summary"]["runtime_s"]
        if per["vs_reference"]:
            del per["vs_reference"]["runtime_s"]
    return out


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    with executor_for(2, None) as executor:
        results = run_experiment(
            load_scenario(), ALGORITHMS, RUNS, MAX_FE, out, executor, progress=False
        )
    return out, results


def test_local_processes_write_every_output(local_run):
    out, results = local_run
    for name in OUTPUTS:
        assert (out / name).stat().st_size > 0, name
    assert json.loads((out / "results.json").read_text()) == results
    assert results["scenario"] == "paper-table3" and results["reference"] == "gbso-cr"
    assert (results["max_fe"], results["runs"]) == (MAX_FE, RUNS)
    for name, per in results["algorithms"].items():
        for key in ("costs", "violations", "feasible_rates", "runtimes_s", "histories"):
            assert len(per[key]) == RUNS, (name, key)
        assert all(h[-1][0] == MAX_FE for h in per["histories"])
        assert per["summary"]["cost"]["mean"] == pytest.approx(np.mean(per["costs"]))
        assert per["summary"]["cost"]["std"] == pytest.approx(np.std(per["costs"], ddof=1))
        assert (per["vs_reference"] is None) == (name == "gbso-cr")
    assert sorted(p.name for p in (out / "runs").glob("*.json")) == sorted(
        f"{a}-{s}.json" for a in ALGORITHMS for s in (1, 2)
    )


def test_results_are_identical_on_a_dask_local_cluster(local_run, tmp_path):
    distributed = pytest.importorskip("distributed")
    _, local = local_run
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        with executor_for(1, cluster.scheduler_address) as executor:
            remote = run_experiment(
                load_scenario(), ALGORITHMS, RUNS, MAX_FE, tmp_path, executor, progress=False
            )
    assert without_runtimes(remote) == without_runtimes(local)


def test_rerun_resumes_from_the_finished_runs(local_run, tmp_path):
    out, results = local_run
    runs = sorted((out / "runs").glob("*.json"))
    stamps = {p.name: p.stat().st_mtime_ns for p in runs}
    with executor_for(1, None) as executor:
        again = run_experiment(
            load_scenario(), ALGORITHMS, RUNS, MAX_FE, out, executor, progress=False
        )
    assert again == results  # runtimes too: nothing was rerun
    assert {p.name: p.stat().st_mtime_ns for p in runs} == stamps
    # a run file whose parameters differ (another budget) is rerun, not reused
    (out / "runs" / "ga-1.json").unlink()
    stale = json.loads((out / "runs" / "de-1.json").read_text())
    stale["params"]["max_fe"] = 999
    (out / "runs" / "de-1.json").write_text(json.dumps(stale))
    with executor_for(1, None) as executor:
        redone = run_experiment(
            load_scenario(), ALGORITHMS, RUNS, MAX_FE, out, executor, progress=False
        )
    assert without_runtimes(redone) == without_runtimes(results)
    assert json.loads((out / "runs" / "de-1.json").read_text())["params"]["max_fe"] == MAX_FE


def test_marks_follow_the_rank_sum_test():
    ref = [1065.1, 1066.0, 1064.2, 1067.3, 1065.9, 1064.8, 1066.4, 1065.5]
    worse = [1090.2, 1101.7, 1088.4, 1095.0, 1120.3, 1093.1, 1089.9, 1099.5]
    mixed = [1064.0, 1068.1, 1063.7, 1066.9, 1065.0, 1067.7, 1064.9, 1066.2]
    assert ranksums(worse, ref).pvalue < 0.05 and ranksums(mixed, ref).pvalue >= 0.05
    assert mark(worse, ref) == "-"  # higher cost: worse
    assert mark(ref, worse) == "+"
    assert mark(mixed, ref) == "~"
    assert mark(worse, ref, higher_is_better=True) == "+"  # e.g. a higher feasible rate
    assert mark([1.0] * 8, [1.0] * 8, higher_is_better=True) == "~"  # all tied
    assert mark([1.0] * 8, [0.5] * 8, higher_is_better=True) == "+"


def test_aggregate_marks_each_metric_in_its_direction():
    records = {}
    for s in range(1, 9):
        records["gbso-cr", s] = {
            "cost": 1000.0 + s,
            "violation": 0.0,
            "feasible_rate": 0.5,
            "runtime_s": 2.0 + s / 100,
            "history": [[1, 1.0, 0.0]],
        }
        records["ga", s] = {
            "cost": 1100.0 + s,
            "violation": 0.0,
            "feasible_rate": 1.0,
            "runtime_s": 1.0 + s / 100,
            "history": [[1, 1.0, 0.0]],
        }
    results = aggregate("t", ["gbso-cr", "ga"], 8, 1, records)
    assert results["algorithms"]["ga"]["vs_reference"] == {
        "cost": "-",
        "runtime_s": "+",
        "feasible_rate": "+",
    }
    assert results["algorithms"]["gbso-cr"]["vs_reference"] is None
    rows = table5_rows(results)
    assert rows[0] == ["", "Algorithm", "GA", "GBSO-CR"]  # the paper's order, reference last
    assert [r[1] for r in rows[1:]] == ["mean", "std", "Rank sum test"] * 3
    assert [r[0] for r in rows[1:] if r[0]] == ["f_cost", "runtime(s)", "f_rate"]
    assert rows[3] == ["", "Rank sum test", "-", ""]


def test_cli_runs_and_writes_a_table_in_the_paper_layout(tmp_path, capsys):
    out = tmp_path / "exp"
    code = main(
        [
            "experiment",
            "--runs",
            "2",
            "--max-fe",
            "300",
            "--algorithms",
            "de,gbso-cr",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    table = capsys.readouterr().out
    assert table.startswith("|  | Algorithm | DE | GBSO-CR |")
    rows = list(csv.reader((out / "table5.csv").read_text().splitlines()))
    assert rows[0] == ["metric", "statistic", "DE", "GBSO-CR"]
    assert rows[3] == ["f_cost", "Rank sum test", "~", ""]
    for name in OUTPUTS:
        assert (out / name).exists()


def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["experiment", "--algorithms", "gbso-cr,pso", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--algorithms" in err and "'pso'" in err and len(err.strip().splitlines()) == 1
    with pytest.raises(UserError, match="twice"):
        parse_algorithms("ga,ga")
    assert (
        main(
            [
                "experiment",
                "--dask",
                "nonsense://x",
                "--runs",
                "1",
                "--max-fe",
                "10",
                "--out",
                str(tmp_path),
            ]
        )
        == 2
    )
    assert "--dask" in capsys.readouterr().err
    (tmp_path / "file").write_text("")
    assert (
        main(["experiment", "--runs", "1", "--max-fe", "10", "--out", str(tmp_path / "file")]) == 2
    )
    assert "--out" in capsys.readouterr().err
