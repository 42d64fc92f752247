"""A local polish of one solution: a (1 + batch) search that moves one block of variables at a
time (for the UAV problem, one waypoint's x, y, z), with a step that grows on success and shrinks
on failure.  Not one of the paper's algorithms: the seeded runs of :mod:`planner.planning` end
with it.

Why blocks.  At the end of a run the best path sits where almost every move of all D variables
at once is worse: on the shipped scenario, from 18 000 FEs of seeded GBSO-CR (1021.60 on average
over 50 seeds), 2000 FEs of a (1 + 25) search that perturbs every variable reach 1021.46, and
2000 FEs of one that moves one waypoint per trial 1020.09.  A B-spline control point changes
four spans of the curve only, so a one-waypoint move can shorten a bend or pull a leg out of a
circle without disturbing the rest of the path.
"""

from __future__ import annotations

import numpy as np
from uavplan.planner.optimizers.base import Budget, OptimizeResult, Problem, canonical
from uavplan.planner.optimizers.epsilon import eps_better


def polish(
    problem: Problem,
    x: np.ndarray,
    *,
    seed: int,
    max_fe: int,
    block: int = 3,
    batch: int = 25,
    sigma: float = 0.002,
    grow: float = 1.3,
    shrink: float = 0.85,
    progress=None,
) -> OptimizeResult:
    """Improve ``x`` (D,) under the feasibility rules (violation first, then cost) in ``max_fe``
    FEs, the first of which evaluates ``x`` itself.

    Each generation makes ``batch`` trials, each ``x`` with one block of ``block`` consecutive
    variables (chosen at random) moved by ``sigma * (upper - lower) * N(0, 1)``; the best trial
    replaces ``x`` if it is better.  ``sigma`` is multiplied by ``grow`` after a success and by
    ``shrink`` after a failure.  The result's ``x`` is never worse than the given one."""
    return _Polish(problem, x, seed, max_fe, block, batch, sigma, grow, shrink, progress).run()


class _Polish:
    name = "polish"

    def __init__(self, problem, x, seed, max_fe, block, batch, sigma, grow, shrink, progress):
        if len(problem.lower) % block:
            raise ValueError("block must divide the number of variables")
        self.problem = problem
        self.x = np.asarray(x, dtype=float)
        self.seed = seed
        self.rng = np.random.default_rng([seed, 29])
        self.budget = Budget(problem, max_fe, progress)
        self.block, self.batch = block, batch
        self.sigma, self.grow, self.shrink = sigma, grow, shrink
        self.range = problem.upper - problem.lower

    def run(self) -> OptimizeResult:
        X, f, v = self.budget.evaluate(self.x[None])
        x, fx, vx = X[0], f[0], v[0]
        sigma = self.sigma
        while not self.budget.exhausted:
            T, ft, vt = self.budget.evaluate(self._trials(x, sigma))
            i = int(np.lexsort((ft, vt))[0])
            if eps_better(ft[i], vt[i], fx, vx, 0.0):
                x, fx, vx = T[i], ft[i], vt[i]
                sigma *= self.grow
            else:
                sigma *= self.shrink
        return self.budget.result(
            self.name, self.seed, x[None], np.array([fx]), np.array([vx]), final_sigma=sigma
        )

    def _trials(self, x: np.ndarray, sigma: float) -> np.ndarray:
        rows = np.arange(self.batch)[:, None]
        blocks = self.rng.integers(len(x) // self.block, size=self.batch)
        cols = self.block * blocks[:, None] + np.arange(self.block)
        T = np.repeat(x[None], self.batch, axis=0)
        T[rows, cols] += sigma * self.range[cols] * self.rng.standard_normal(cols.shape)
        return canonical(self.problem, np.clip(T, self.problem.lower, self.problem.upper))
