"""Handlers of ``uavplan plan``, ``uavplan schema`` and ``uavplan experiment``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from uavplan.planner.errors import UserError
from uavplan.planner.experiment import (
    executor_for,
    parse_algorithms,
    run_experiment,
    table5_markdown,
)
from uavplan.planner.optimizers import ALGORITHMS
from uavplan.planner.plandoc import flown_feasible, summary
from uavplan.planner.planning import make_plan
from uavplan.planner.scenario import Scenario, load_scenario


def plan_command(args) -> int:
    scenario = load_scenario(args.scenario)
    if args.aircraft:
        scenario = with_aircraft_limits(scenario, args.aircraft)
    inputs = [args.scenario] if args.scenario and Path(args.scenario).exists() else []
    check_outputs({"--out": args.out, "--plot": args.plot}, inputs)
    with progress_bar(args.max_fe, f"{args.algorithm} seed {args.seed}") as progress:
        doc = make_plan(scenario, args.algorithm, args.seed, args.max_fe, progress, args.init)
    if args.plot:  # first: a plot that cannot be written must not leave --out replaced
        from uavplan.planner.plots import plot_plan

        plot_plan(doc, args.plot)
    write_json(doc, args.out)
    print(
        f"{scenario.name}: {summary(doc)}, {doc['evaluations']} FEs in "
        f"{doc['runtime_s']:.2f} s" + (f" -> {args.out}" if args.out else ""),
        file=sys.stderr,
    )
    blocked = (doc.get("route_stage") or {}).get("blocked")
    if blocked and not doc["feasible"]:
        print(f"{scenario.name}: {blocked['message']}", file=sys.stderr)
    return 0 if flown_feasible(doc) else 1


def experiment_command(args) -> int:
    chosen = args.algorithms or [list(ALGORITHMS)]
    algorithms = parse_algorithms(",".join(name for names in chosen for name in names))
    scenario = load_scenario(args.scenario)
    if not args.overwrite:
        _refuse_other_experiment(Path(args.out), scenario.name, args.max_fe, args.init)
    with executor_for(args.workers, args.dask) as executor:
        results = run_experiment(
            scenario, algorithms, args.runs, args.max_fe, args.out, executor, init=args.init
        )
    print(table5_markdown(results), end="")
    print(
        f"wrote {Path(args.out) / 'results.json'} and the tables and figures beside it",
        file=sys.stderr,
    )
    return 0


def _refuse_other_experiment(out: Path, scenario: str, max_fe: int, init: str) -> None:
    """Resuming is for the same experiment; another scenario or budget must not replace it."""
    try:
        previous = json.loads((out / "results.json").read_text())
        before = (previous["scenario"], previous["max_fe"], previous.get("init", "random"))
    except (OSError, ValueError, KeyError, TypeError):
        return
    if before != (scenario, max_fe, init):
        raise UserError(
            f"--out: {str(out)!r} holds the experiment on {before[0]} at {before[1]} FEs with "
            f"--init {before[2]}; "
            "choose another --out, or --overwrite to replace it"
        )


def with_aircraft_limits(scenario: Scenario, aircraft: str) -> Scenario:
    """The scenario with its ``uav`` curvature and climb limits taken from the aircraft, at the
    scenario's altitude band (its bounds' z, read as metres above MSL)."""
    from uavplan.validator import planning_limits

    band = tuple(v * scenario.metres_per_unit for v in scenario.bounds.z)
    limits = planning_limits(aircraft, scenario.unit, band)
    uav = scenario.uav.model_copy(update=limits)
    return Scenario.model_validate({**scenario.model_dump(), "uav": uav.model_dump()})


def schema_command(args) -> int:
    print(json.dumps(Scenario.model_json_schema(), indent=2))
    return 0


def check_outputs(outputs: dict[str, str | None], inputs: list[str]) -> None:
    """Refuse, before any work, an output path that cannot be written (its folder is missing,
    or it is a folder) or that is one of the ``inputs``: a run that fails at its end must not
    have cost the work, and a plan written over its own scenario loses the scenario."""
    for option, out in outputs.items():
        if not out:
            continue
        target = Path(out)
        if target.is_dir():
            raise UserError(f"{option}: {out!r} is a folder, not a file")
        if not target.parent.is_dir():
            raise UserError(f"{option}: cannot write {out!r} (no folder {str(target.parent)!r})")
        if any(target.exists() and target.samefile(src) for src in inputs):
            raise UserError(f"{option}: {out!r} is the input file itself; choose another path")


def write_json(doc: dict, out: str | None) -> None:
    """Write atomically (a temp file renamed over the target), or to stdout."""
    text = json.dumps(doc, indent=1)
    if not out:
        print(text)
        return
    target = Path(out)
    tmp = target.with_name(f".{target.name}.tmp")
    try:
        tmp.write_text(text)
        tmp.replace(target)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise UserError(f"--out: cannot write {out!r} ({err.strerror})") from None


class progress_bar:
    """A tqdm bar on stderr, fed by ``progress(done, total)`` callbacks."""

    def __init__(self, total: int, desc: str):
        from tqdm import tqdm

        self.bar = tqdm(
            total=total,
            desc=desc,
            unit="FE",
            file=sys.stderr,
            leave=False,
            disable=None,
            mininterval=0.2,
        )

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.bar.close()

    def __call__(self, done: int, total: int) -> None:
        self.bar.update(done - self.bar.n)
