"""Plan documents from hand-laid control points: for tests, probes and benchmarks that need a
path with a known shape (a turn tighter than the aircraft can fly, a climb steeper than it can
sustain) rather than one an optimizer found.

The free control points must lie in order along the start-goal direction, the order the planner
decodes them in, so that the document's terms and constraints are the planner's own evaluation
of exactly this path.
"""

from __future__ import annotations

import numpy as np
from uavplan.planner.plandoc import PlanDocument, parse_plan
from uavplan.planner.problem import CONSTRAINT_TERMS, COST_TERMS, TERMS, PathProblem
from uavplan.planner.scenario import Scenario, parse_scenario


def hand_plan(scenario: Scenario | dict, free_points) -> PlanDocument:
    """A plan document whose spline has ``free_points`` (K, 3) between the scenario's start and
    goal (scenario units); ``scenario.path.control_points`` must be K."""
    if isinstance(scenario, dict):
        scenario = parse_scenario(scenario)
    problem = PathProblem(scenario)
    X = np.asarray(free_points, dtype=float).reshape(1, -1)
    ctrl = problem.control_points(X)[0]
    if not np.allclose(ctrl[1:-1], np.asarray(free_points, dtype=float)):
        raise ValueError("free points are not in order along the start-goal direction")
    terms = dict(zip(TERMS, problem.terms(X)[0].tolist(), strict=True))
    path = problem.curve(X)[0][0]
    violation = sum(terms[k] for k in CONSTRAINT_TERMS)
    return parse_plan(
        {
            "scenario": scenario.model_dump(mode="json"),
            "algorithm": "hand-laid",
            "seed": 0,
            "evaluations": 1,
            "runtime_s": 0.0,
            "cost": sum(terms[k] for k in COST_TERMS),
            "violation": violation,
            "feasible": violation == 0,
            "terms": {k: terms[k] for k in COST_TERMS},
            "exposure": problem.exposure(path),
            "constraints": {k: terms[k] for k in CONSTRAINT_TERMS},
            "control_points": ctrl.tolist(),
            "path": path.tolist(),
            "history": [],
        }
    )


def flat_scenario(size_m: float, start, goal, control_points: int, **uav) -> dict:
    """A flat, threat-free scenario in metres ``size_m`` square (z up to ``size_m / 4``)."""
    limits = {"max_curvature": 0.02, "max_climb_deg": 20.0, "min_clearance": 10.0} | uav
    return {
        "name": "flat-test",
        "unit": "m",
        "bounds": {"x": [0, size_m], "y": [0, size_m], "z": [0, size_m / 4]},
        "start": dict(zip("xyz", start, strict=True)),
        "goal": dict(zip("xyz", goal, strict=True)),
        "terrain": {"type": "peaks", "cell": size_m / 100, "peaks": []},
        "uav": limits,
        "path": {"control_points": control_points, "samples": 100},
    }
