"""The optimizers, by name. Each is ``fn(problem, *, seed, max_fe, progress=None, x0=None,
**options) -> OptimizeResult`` over the same problem protocol (:mod:`planner.optimizers.base`);
``x0`` (k, D) are individuals placed first in the initial population (the rest random)."""

from __future__ import annotations

import importlib

from uavplan.planner.optimizers.base import OptimizeResult, Problem

# name -> "module:function", imported on first use
ALGORITHMS = {
    "gbso-cr": "uavplan.planner.optimizers.gbso_cr:gbso_cr",
    "gbso": "uavplan.planner.optimizers.gbso:gbso",
    "ga": "uavplan.planner.optimizers.ga:ga",
    "de": "uavplan.planner.optimizers.de:de",
    "shade": "uavplan.planner.optimizers.shade:shade",
}


def get_optimizer(name: str):
    from uavplan.planner.errors import UserError

    if name not in ALGORITHMS:
        raise UserError(f"algorithm: unknown {name!r}; choose from {', '.join(ALGORITHMS)}")
    module, func = ALGORITHMS[name].split(":")
    return getattr(importlib.import_module(module), func)


def minimize(
    problem: Problem,
    algorithm: str = "gbso-cr",
    *,
    seed: int,
    max_fe: int = 20000,
    progress=None,
    **options,
) -> OptimizeResult:
    """Run the named optimizer on ``problem``; the same seed gives the same result."""
    return get_optimizer(algorithm)(problem, seed=seed, max_fe=max_fe, progress=progress, **options)


__all__ = ["ALGORITHMS", "OptimizeResult", "Problem", "get_optimizer", "minimize"]
