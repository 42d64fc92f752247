"""What every optimizer shares: the problem protocol, exact FE counting, the best-so-far record
and the result object.

An optimizer sees only a problem with ``lower``, ``upper`` (D,) bounds, ``evaluate(X) -> (cost,
violation)`` over a population ``X`` (P, D), optionally ``sample(n, rng)`` for problem-aware
initialisation and ``canonical(X)`` for a cost-preserving normal form of the vectors (see
:func:`canonical`).  It never imports UAV code.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol

import numba
import numpy as np
from uavplan.planner.optimizers.epsilon import better_one, eps_better, eps_order


class Problem(Protocol):
    lower: np.ndarray
    upper: np.ndarray

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


@dataclass
class OptimizeResult:
    """The outcome of one run.

    ``x``, ``cost``, ``violation``: the best individual ever evaluated under the feasibility rules
    (the epsilon comparison at eps = 0).  ``history`` rows are ``[evaluations, best cost, best
    violation]`` of that best-so-far, one row per generation.  ``population``, ``costs`` and
    ``violations`` are the final population, from which ``feasible_rate`` (equation 11) is taken.
    """

    algorithm: str
    seed: int
    x: np.ndarray
    cost: float
    violation: float
    evaluations: int
    runtime_s: float
    history: np.ndarray
    population: np.ndarray
    costs: np.ndarray
    violations: np.ndarray
    extra: dict = field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        return self.violation == 0.0

    @property
    def feasible_rate(self) -> float:
        return float(np.mean(self.violations == 0.0))


class Budget:
    """Counts function evaluations exactly and keeps the best-so-far.

    ``evaluate`` never spends more than what is left: a population larger than the remainder is
    cut, and the caller gets the evaluated rows only (check ``len`` of what comes back).
    """

    def __init__(self, problem: Problem, max_fe: int, progress=None):
        if max_fe < 1:
            raise ValueError("max_fe must be at least 1")
        self.problem = problem
        self.max_fe = int(max_fe)
        self.used = 0
        self.progress = progress
        self.best_x: np.ndarray | None = None
        self.best_f = np.inf
        self.best_v = np.inf
        self._history: list[tuple[int, float, float]] = []
        self._t0 = time.perf_counter()

    @property
    def left(self) -> int:
        return self.max_fe - self.used

    @property
    def exhausted(self) -> bool:
        return self.used >= self.max_fe

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        X = X[: self.left]
        f, v = self.problem.evaluate(X)
        self.used += len(X)
        i = int(np.lexsort((f, v))[0]) if len(X) else 0
        if len(X) and eps_better(f[i], v[i], self.best_f, self.best_v, 0.0):
            self.best_x, self.best_f, self.best_v = X[i].copy(), float(f[i]), float(v[i])
        self._history.append((self.used, self.best_f, self.best_v))
        if self.progress is not None:
            self.progress(self.used, self.max_fe)
        return X, f, v

    def result(self, algorithm: str, seed: int, X, f, v, **extra) -> OptimizeResult:
        return OptimizeResult(
            algorithm=algorithm,
            seed=seed,
            x=self.best_x,
            cost=self.best_f,
            violation=self.best_v,
            evaluations=self.used,
            runtime_s=time.perf_counter() - self._t0,
            history=np.array(self._history),
            population=X,
            costs=f,
            violations=v,
            extra=extra,
        )


def one_to_one(X, f, v, new, fn, vn, eps):
    """BSO's replacement: each new idea takes its parent's place if it is better under ``<_eps``.

    ``new`` may be shorter than ``X`` (a last generation cut by the budget): the rest stay."""
    return _one_to_one(X.copy(), f.copy(), v.copy(), new, fn, vn, eps)


@numba.njit(cache=True)
def _one_to_one(X, f, v, new, fn, vn, eps):
    for i in range(len(new)):
        if better_one(fn[i], vn[i], f[i], v[i], eps):
            for j in range(X.shape[1]):  # not X[i] = new[i]: that row copy compiles in 3 s, not 0.5
                X[i, j] = new[i, j]
            f[i], v[i] = fn[i], vn[i]
    return X, f, v


class Reinjection:
    """Puts the best individual ever evaluated back in a population that has been without any
    feasible individual for ``after`` FEs, in place of its worst member, if under the current
    eps level it beats every member.  ``after=None`` never does (the paper's algorithms).

    The epsilon level lets infeasible ideas replace feasible ones while eps is large, and a run
    seeded with a feasible path can lose it that way: on a generated wall (``wall-801``) the
    children that cut the wall replace every seed within 1000 FEs, the population spends the
    next 11 000 FEs regaining feasibility, and regains it 7 % above the best known.  Given its
    best path back, the run refines that instead.  The wait keeps the epsilon level's useful
    excursions: on the suite's ``boxed-2`` a run whose population had no feasible member from
    its 260th to its 1360th FE regained feasibility on its own on a route 5 % cheaper than the
    one it had lost (the seed's), and putting the seed back at once threw that away.  It costs
    no FE: the best individual's cost and violation are known."""

    def __init__(self, after: int | None):
        self.after = after
        self.since: int | None = None
        self.count = 0

    @classmethod
    def after_fraction(cls, fraction: float | None, max_fe: int) -> Reinjection:
        """Waiting ``fraction`` of ``max_fe`` FEs (None: never)."""
        return cls(None if fraction is None else round(fraction * max_fe))

    def __call__(self, budget: Budget, X, f, v, eps):
        if self.after is None or budget.best_x is None:
            return X, f, v
        if (v == 0).any():
            self.since = None
            return X, f, v
        self.since = budget.used if self.since is None else self.since
        order = eps_order(f, v, eps)
        lost = eps_better(budget.best_f, budget.best_v, f[order[0]], v[order[0]], eps)
        if budget.used - self.since < self.after or not lost:
            return X, f, v
        X, f, v = X.copy(), f.copy(), v.copy()
        X[order[-1]], f[order[-1]], v[order[-1]] = budget.best_x, budget.best_f, budget.best_v
        self.count += 1
        self.since = None
        return X, f, v


def initial_population(
    problem: Problem, n: int, rng: np.random.Generator, x0: np.ndarray | None = None
) -> np.ndarray:
    """The problem's own sampler when it has one, else uniform in the bounds.

    ``x0`` (k, D), if given, takes the first k places (clipped to the bounds, in the problem's
    normal form); the rest are drawn as without it, so the random part is the same draw."""
    if hasattr(problem, "sample"):
        X = problem.sample(n, rng)
    else:
        X = rng.uniform(problem.lower, problem.upper, size=(n, len(problem.lower)))
    if x0 is not None and len(x0):
        seeds = np.clip(np.atleast_2d(np.asarray(x0, dtype=float)), problem.lower, problem.upper)
        k = min(len(seeds), n)
        X[:k] = canonical(problem, seeds[:k])
    return X


def canonical(problem: Problem, X: np.ndarray) -> np.ndarray:
    """The problem's normal form of ``X`` when it has one (same costs, e.g. waypoints stored in
    route order), else ``X`` itself."""
    if hasattr(problem, "canonical"):
        return problem.canonical(X)
    return X
