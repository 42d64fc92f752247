"""Plan one path: scenario in, plan document out (docs/design.md section 6)."""

from __future__ import annotations

import time

import numpy as np
from uavplan.planner.errors import UserError
from uavplan.planner.flown import flown_check
from uavplan.planner.optimizers import minimize
from uavplan.planner.optimizers.polish import polish
from uavplan.planner.problem import CONSTRAINT_TERMS, COST_TERMS, TERMS, PathProblem
from uavplan.planner.routes import RouteOptions, corridor_population, seed_run
from uavplan.planner.scenario import Scenario
from uavplan.planner.violations import find_violations

HISTORY_POINTS = 200
RACE_TIE = 0.01  # seeds within 1 % of the cheapest race (chosen on the suite)
RACE_FE = 1500  # FEs of each corridor's race
SEED_COPIES = 5  # initial individuals seeded from the chosen corridor, chosen on the suite
ROUTE_OPTIONS = RouteOptions()
# Seeded runs of the two BSO variants start with a step of 5 % of each range instead of 12 %:
# the route stage has chosen the corridor, and at 12 % GBSO-CR spent the first half of the
# budget without improving the seed (chosen on the suite: 0.04-0.06 alike, see the README).
# They also get their best path back when the population has held no feasible one for a tenth
# of the budget (``reinject_after``, planner.optimizers.base.Reinjection), chosen on the suite
# over 10 seeds: at 0 and 0.05 a boxed-2 run lost a route it had found on its own (7.7 %), at
# 0.15 and 0.2 dir-NE-1 kept a 4.15 % run that 0.1 takes to 2.72 %.
SEEDED_OPTIONS: dict[str, dict] = {
    "gbso-cr": {"step_fraction": 0.05, "reinject_after": 0.1},
    "gbso": {"step_fraction": 0.05, "reinject_after": 0.1},
}
# Seeded runs end with a polish of the best path (planner.optimizers.polish), whatever the
# algorithm, on this share of the budget (chosen on the suite, see the README).
POLISH_SHARE = 0.1


INITS = ("routes", "random")


def make_plan(
    scenario: Scenario,
    algorithm: str = "gbso-cr",
    seed: int = 1,
    max_fe: int = 20000,
    progress=None,
    init: str = "routes",
) -> dict:
    """Run ``algorithm`` on ``scenario`` and return the plan document as a JSON-ready dict.

    ``init="routes"`` (the default) seeds the run from the route stage
    (:mod:`planner.routes`): its FEs come out of ``max_fe`` and its time is in ``runtime_s``;
    ``init="random"`` is the paper's random initial population.  ``progress``, if given, is
    called as ``progress(evaluations_used, max_fe)`` during the run.
    """
    problem = PathProblem(scenario)
    result, seeding = seeded_minimize(problem, algorithm, seed, max_fe, progress, init)
    return plan_document(problem, result, seeding)


def seeded_minimize(problem, algorithm, seed, max_fe, progress=None, init="routes"):
    """One run, seeded from the route stage or not: ``(result, seeding)``, where ``result``
    counts the stage's FEs and time in its ``evaluations`` and ``runtime_s`` and ``seeding`` is
    None for a random initialisation."""
    if init not in INITS:
        raise UserError(f"init: unknown {init!r}; choose from {', '.join(INITS)}")
    if init == "random":
        return minimize(problem, algorithm, seed=seed, max_fe=max_fe, progress=progress), None
    seeding = seed_run(problem, seed, max_fe, copies=SEED_COPIES, options=ROUTE_OPTIONS)
    # a run with no corridor to start from is the paper's random start: its own step, no polish
    seeded = seeding.x0 is not None
    options = SEEDED_OPTIONS.get(algorithm, {}) if seeded else {}
    _race(problem, seed, max_fe, seeding)
    polish_fe = int(POLISH_SHARE * max_fe) if seeded else 0
    polish_fe = polish_fe if polish_fe > 1 else 0
    used = seeding.evaluations
    # a blocked scenario keeps one FE for the straight line (_straight_if_blocked)
    blocked = seeding.stage.blocked is not None and max_fe - used - polish_fe > 1

    def shifted(offset):
        return (lambda done, total: progress(done + offset, max_fe)) if progress else None

    result = minimize(
        problem,
        algorithm,
        seed=seed,
        max_fe=max_fe - used - polish_fe - blocked,
        progress=shifted(used),
        x0=seeding.x0,
        **options,
    )
    _shift(result, used, seeding.runtime_s)
    if polish_fe:
        _polish(problem, result, seed, polish_fe, shifted(result.evaluations), seeding)
    if blocked and not result.feasible:
        _straight_if_blocked(problem, result, seeding)
    return result, seeding


def _straight_if_blocked(problem, result, seeding) -> None:
    """Where the stage found no way and the unseeded run found no feasible path either, the
    result's path becomes the straight line from start to goal (free points evenly on it), for
    one FE, and ``stage.blocked["unseeded_run"]`` keeps the run's own cost and violation.

    The issue asks that such a plan say where it is blocked and never return a loop.  The
    run's best infeasible path doubled back along the way on 7 of 10 seeds of a closed wall
    (1000 FEs): the least violation, not a route.  The straight line crosses the walls where
    they stand, and the plan's ``violations`` list them."""
    k = problem.n_free
    share = np.arange(1, k + 1)[:, None] / (k + 1)
    line = (problem.start + share * (problem.goal - problem.start)).ravel()
    t0 = time.perf_counter()
    f, v = problem.evaluate(line[None])
    seeding.stage.blocked = {
        **seeding.stage.blocked,
        "unseeded_run": {"cost": result.cost, "violation": result.violation},
    }
    result.x, result.cost, result.violation = line, float(f[0]), float(v[0])
    result.evaluations += 1
    result.runtime_s += time.perf_counter() - t0
    result.history = np.vstack([result.history.reshape(-1, 3), [[result.evaluations, f[0], v[0]]]])


def _shift(result, evaluations: int, runtime_s: float) -> None:
    """Count ``evaluations`` FEs and ``runtime_s`` seconds spent before ``result``'s run in it."""
    result.evaluations += evaluations
    result.runtime_s += runtime_s
    if len(result.history):
        result.history = result.history + np.array([evaluations, 0.0, 0.0])


def _polish(problem, result, seed, max_fe, progress, seeding) -> None:
    """End a seeded run with :func:`planner.optimizers.polish.polish` of its best path: the
    result takes the polished path, its FEs, time and history (the final population stays the
    run's), and ``seeding.polish`` records what it gained."""
    done = polish(problem, result.x, seed=seed, max_fe=max_fe, progress=progress)
    _shift(done, result.evaluations, 0.0)
    seeding.polish = {
        "evaluations": done.evaluations - result.evaluations,
        "cost_before": result.cost,
        "violation_before": result.violation,
    }
    result.x, result.cost, result.violation = done.x, done.cost, done.violation
    result.evaluations = done.evaluations
    result.runtime_s += done.runtime_s
    result.history = np.vstack([result.history.reshape(-1, 3), done.history])


def _race(problem, seed, max_fe, seeding) -> None:
    """Settle a near tie between corridors with short runs: every corridor whose seed costs
    within ``RACE_TIE`` of the cheapest gets a GBSO-CR run of ``RACE_FE`` FEs from its seed
    (``SEEDED_OPTIONS``), and the corridor of the best run (least violation, then cost) wins.
    The main run starts from the winner's fitted seeds, not from its race, and the racer is
    always GBSO-CR, so that the stage hands every algorithm the same seeds (the seeded Table 5
    stays fair).  Updates ``seeding`` in place: ``x0``, ``chosen``, ``evaluations`` (the races
    count in the budget), ``runtime_s`` and ``raced``.

    Seeds a few per cent apart are no guide to where their corridors lead: on the shipped
    scenario the two cheapest seeds fitted by plain arc length (warp 1 only) cost 1128.0 and
    1131.6, and refine to 1116 and 1025.  The tangent corridor (``stage.tangent``, a way
    through gaps the grid did not see) always races: on the generated ``defended-1502`` its
    first fit cost 670.7 against the grid corridor's 645.0, and refined to 577-581 against
    639."""
    costs = seeding.seed_costs
    if costs is None:
        return
    near = costs <= costs.min() * (1 + RACE_TIE)
    tangent = seeding.stage.tangent
    if tangent is not None:  # a way the grid did not see: its fit is no guide (see below)
        near[tangent] = True
    contenders = np.flatnonzero(near)
    contenders = contenders[np.argsort(costs[contenders], kind="stable")]
    if len(contenders) < 2 or len(contenders) * RACE_FE > (max_fe - seeding.evaluations) // 2:
        return
    t0 = time.perf_counter()
    runs = [
        minimize(
            problem,
            "gbso-cr",
            seed=seed,
            max_fe=RACE_FE,
            x0=corridor_population(problem, seeding.stage, k, seed, SEED_COPIES),
            **SEEDED_OPTIONS["gbso-cr"],
        )
        for k in contenders
    ]
    win = min(range(len(runs)), key=lambda i: (runs[i].violation, runs[i].cost))
    seeding.chosen = int(contenders[win])
    seeding.x0 = corridor_population(problem, seeding.stage, seeding.chosen, seed, SEED_COPIES)
    seeding.evaluations += sum(r.evaluations for r in runs)
    seeding.runtime_s += time.perf_counter() - t0
    seeding.raced = [
        {"corridor": int(k), "cost": r.cost, "violation": r.violation}
        for k, r in zip(contenders, runs, strict=True)
    ]


def plan_document(problem: PathProblem, result, seeding=None) -> dict:
    x = result.x[None]
    terms = dict(zip(TERMS, problem.terms(x)[0].tolist(), strict=True))
    path = problem.curve(x)[0][0]
    ctrl = problem.control_points(x)[0]
    return {
        "scenario": problem.scenario.model_dump(mode="json"),
        "algorithm": result.algorithm,
        "seed": result.seed,
        "evaluations": result.evaluations,
        "runtime_s": round(result.runtime_s, 4),
        "cost": result.cost,
        "violation": result.violation,
        "feasible": result.feasible,
        "terms": {k: terms[k] for k in COST_TERMS},
        "exposure": problem.exposure(path),
        "constraints": {k: terms[k] for k in CONSTRAINT_TERMS},
        "violations": find_violations(problem, result.x),
        "flown_check": flown_check(problem, ctrl),
        "control_points": ctrl.tolist(),
        "path": path.tolist(),
        "history": thin_history(result.history).tolist(),
        "init": "random" if seeding is None else "routes",
        "route_stage": None if seeding is None else _stage_document(seeding, result),
        "polish": None if seeding is None else seeding.polish,
    }


def _stage_document(seeding, result) -> dict:
    """``route_stage``: where the grid found no way but the run found a feasible path anyway,
    its ``blocked`` message says so instead of "no feasible path" (a zone whose edge lies 1 m
    from the start, grown on the grid, closed every forward way, and the plan read "feasible"
    beside "no feasible path")."""
    doc = seeding.document()
    blocked = doc.get("blocked")
    if blocked and result.feasible:
        why = blocked["message"].removeprefix("no feasible path: ")
        message = f"the route stage's grid found no corridor ({why}); the unseeded run found a way"
        doc["blocked"] = {**blocked, "message": message}
    return doc


def thin_history(history: np.ndarray, points: int = HISTORY_POINTS) -> np.ndarray:
    """At most ``points`` rows, evenly spread, always keeping the last."""
    if len(history) <= points:
        return history
    keep = np.unique(np.linspace(0, len(history) - 1, points).round().astype(int))
    return history[keep]
