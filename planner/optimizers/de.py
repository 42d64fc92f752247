"""DE: classic DE/rand/1/bin (Storn and Price), with the paper's Table 4 settings NP 25, CR 1,
F 0.5.

Each generation: for every target ``x_i`` a mutant ``v = x_r1 + F (x_r2 - x_r3)`` from three
distinct random others, binomial crossover with one forced variable ``j_rand`` (with CR = 1 the
trial is the mutant), clipping to the bounds, and one-to-one selection: the trial replaces its
target unless the target is strictly better under ``<_eps`` (DE's usual ``<=``, which lets the
population drift across plateaus); then eps is updated.

PlatEMO's own "DE" picks parents by binary tournament; the issue asks for the textbook
DE/rand/1/bin, which is what this is.  Trials are stored in the problem's canonical form
(:func:`planner.optimizers.base.canonical`; for the UAV problem, waypoints in route order), as
in every optimizer here, so that per-variable operators combine like with like.
"""

from __future__ import annotations

import numpy as np
from uavplan.planner.optimizers.base import (
    Budget,
    OptimizeResult,
    Problem,
    canonical,
    initial_population,
)
from uavplan.planner.optimizers.epsilon import DEFAULT_SCHEDULE, EpsilonSchedule, eps_better


def de(
    problem: Problem,
    *,
    seed: int,
    max_fe: int = 20000,
    pop_size: int = 25,
    f: float = 0.5,
    cr: float = 1.0,
    epsilon: EpsilonSchedule = DEFAULT_SCHEDULE,
    progress=None,
    x0: np.ndarray | None = None,
) -> OptimizeResult:
    """Minimise ``problem`` with DE/rand/1/bin."""
    return _DE(problem, seed, max_fe, pop_size, f, cr, epsilon, progress, x0).run()


class _DE:
    name = "de"

    def __init__(self, problem, seed, max_fe, pop_size, f, cr, epsilon, progress, x0):
        if pop_size < 4:
            raise ValueError("DE/rand/1 needs a population of at least 4")
        self.problem = problem
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.budget = Budget(problem, max_fe, progress)
        self.x0 = x0
        self.pop_size, self.f, self.cr = pop_size, f, cr
        self.schedule = epsilon

    def run(self) -> OptimizeResult:
        X, f, v = self.budget.evaluate(
            initial_population(self.problem, self.pop_size, self.rng, self.x0)
        )
        eps = self.schedule.initial(v)
        while not self.budget.exhausted:
            r1, r2, r3 = distinct_others(len(X), 3, self.rng)
            mutants = X[r1] + self.f * (X[r2] - X[r3])
            trials = binomial_crossover(X, mutants, self.cr, self.rng)
            trials = canonical(
                self.problem, np.clip(trials, self.problem.lower, self.problem.upper)
            )
            new, fn, vn = self.budget.evaluate(trials)
            X, f, v = replace_unless_worse(X, f, v, new, fn, vn, eps)
            eps = self.schedule.update(eps, v, self.budget.used, self.budget.max_fe)
        return self.budget.result(self.name, self.seed, X, f, v, final_eps=eps)


def distinct_others(n: int, k: int, rng: np.random.Generator) -> np.ndarray:
    """(k, n) indices: for every i, k distinct indices all different from i."""
    keys = rng.random((n, n))
    np.fill_diagonal(keys, np.inf)
    return np.argsort(keys, axis=1)[:, :k].T


def binomial_crossover(X, mutants, cr, rng) -> np.ndarray:
    """Each variable from the mutant with probability ``cr``, and at least one (``j_rand``)."""
    n, d = X.shape
    take = rng.random((n, d)) < cr
    take[np.arange(n), rng.integers(0, d, size=n)] = True
    return np.where(take, mutants, X)


def replace_unless_worse(X, f, v, new, fn, vn, eps):
    """Trial replaces target unless the target is strictly better under ``<_eps``; a cut last
    generation leaves the rest alone."""
    k = len(new)
    win = ~eps_better(f[:k], v[:k], fn, vn, eps)
    X, f, v = X.copy(), f.copy(), v.copy()
    X[:k][win], f[:k][win], v[:k][win] = new[win], fn[win], vn[win]
    return X, f, v
