"""GA: the real-coded genetic algorithm of PlatEMO (the platform the paper ran its rivals on).

Each generation: binary tournament on the epsilon ranking picks ``NP`` parents, simulated
binary crossover (SBX) and polynomial mutation make ``NP`` children, and (mu + lambda)
truncation keeps the best ``NP`` of parents and children under ``<_eps``; then eps is updated.

Parameters: the paper's Table 4 prints ``NP=100, Pc=10, disC=20, proM=1, disM=1``.  A crossover
probability of 10 is impossible and the list reads like PlatEMO's defaults
``proC=1, disC=20, proM=1, disM=20`` with digits shuffled, so those defaults are used:
``pro_c = 1`` (every pair is crossed), ``dis_c = 20``, ``pro_m = 1`` (the *expected number* of
mutated variables, so each variable mutates with probability ``pro_m / D``), ``dis_m = 20``.
``dis_m = 1`` would make the mutation nearly uniform over the range, a random restart of one
variable per child, which no GA default does.

As in PlatEMO's SBX: each variable crosses with probability 0.5, the spread factor gets a random
sign, and the two children are ``(p1 + p2)/2 -+ beta (p1 - p2)/2``; children are clipped to the
bounds before the mutation, which keeps them inside.  Tournaments compare by the rank in the
epsilon order (lower wins); pairs are consecutive parents of the mating pool.  Children are
stored in the problem's canonical form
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
from uavplan.planner.optimizers.epsilon import DEFAULT_SCHEDULE, EpsilonSchedule, eps_order


def ga(
    problem: Problem,
    *,
    seed: int,
    max_fe: int = 20000,
    pop_size: int = 100,
    pro_c: float = 1.0,
    dis_c: float = 20.0,
    pro_m: float = 1.0,
    dis_m: float = 20.0,
    epsilon: EpsilonSchedule = DEFAULT_SCHEDULE,
    progress=None,
    x0: np.ndarray | None = None,
) -> OptimizeResult:
    """Minimise ``problem`` with a real-coded GA (SBX + polynomial mutation)."""
    return _GA(
        problem, seed, max_fe, pop_size, (pro_c, dis_c), (pro_m, dis_m), epsilon, progress, x0
    ).run()


class _GA:
    name = "ga"

    def __init__(self, problem, seed, max_fe, pop_size, crossover, mutation, epsilon, progress, x0):
        self.problem = problem
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.budget = Budget(problem, max_fe, progress)
        self.x0 = x0
        self.pop_size = pop_size
        self.pro_c, self.dis_c = crossover
        self.pro_m, self.dis_m = mutation
        self.schedule = epsilon

    def run(self) -> OptimizeResult:
        X, f, v = self.budget.evaluate(
            initial_population(self.problem, self.pop_size, self.rng, self.x0)
        )
        eps = self.schedule.initial(v)
        while not self.budget.exhausted:
            parents = X[self._tournament(f, v, eps)]
            children, fc, vc = self.budget.evaluate(self._mutate(self._sbx(parents)))
            X, f, v = _truncate(
                np.vstack([X, children]),
                np.concatenate([f, fc]),
                np.concatenate([v, vc]),
                eps,
                self.pop_size,
            )
            eps = self.schedule.update(eps, v, self.budget.used, self.budget.max_fe)
        return self.budget.result(self.name, self.seed, X, f, v, final_eps=eps)

    def _tournament(self, f, v, eps) -> np.ndarray:
        """``NP`` binary tournaments (with replacement) on the epsilon rank."""
        n = len(f)
        rank = np.empty(n, dtype=np.intp)
        rank[eps_order(f, v, eps)] = np.arange(n)
        a, b = self.rng.integers(0, n, size=(2, self.pop_size))
        return np.where(rank[a] < rank[b], a, b)

    def _sbx(self, parents: np.ndarray) -> np.ndarray:
        half = len(parents) // 2
        p1, p2 = parents[:half], parents[half : 2 * half]
        shape = p1.shape
        mu = self.rng.random(shape)
        e = 1.0 / (self.dis_c + 1.0)
        beta = np.where(mu <= 0.5, (2 * mu) ** e, (2 - 2 * mu) ** -e)
        beta *= np.where(self.rng.random(shape) < 0.5, -1.0, 1.0)
        beta[self.rng.random(shape) < 0.5] = 1.0
        beta[self.rng.random(half) > self.pro_c] = 1.0
        mean, diff = (p1 + p2) / 2, (p1 - p2) / 2
        children = np.vstack([mean + beta * diff, mean - beta * diff, parents[2 * half :]])
        return np.clip(children, self.problem.lower, self.problem.upper)

    def _mutate(self, X: np.ndarray) -> np.ndarray:
        lo, hi = self.problem.lower, self.problem.upper
        span = hi - lo
        site = self.rng.random(X.shape) < self.pro_m / X.shape[1]
        mu = self.rng.random(X.shape)
        e = 1.0 / (self.dis_m + 1.0)
        low_side = (2 * mu + (1 - 2 * mu) * (1 - (X - lo) / span) ** (self.dis_m + 1)) ** e - 1
        high_side = (
            1 - (2 * (1 - mu) + 2 * (mu - 0.5) * (1 - (hi - X) / span) ** (self.dis_m + 1)) ** e
        )
        delta = np.where(mu <= 0.5, low_side, high_side)
        return canonical(self.problem, np.clip(np.where(site, X + delta * span, X), lo, hi))


def _truncate(X, f, v, eps, n):
    keep = eps_order(f, v, eps)[:n]
    return X[keep], f[keep], v[keep]
