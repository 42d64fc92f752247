"""SHADE: Tanabe and Fukunaga's success-history based adaptive DE (IEEE CEC 2013), with the
epsilon-level comparison in place of the plain objective.

Each generation, for every target ``x_i``:

- a memory slot ``r_i ~ U{1..H}``; ``CR_i ~ N(M_CR[r_i], 0.1)`` clipped to [0, 1];
  ``F_i ~ Cauchy(M_F[r_i], 0.1)``, redrawn while ``<= 0``, truncated to 1;
  ``p_i ~ U[2/NP, 0.2]``;
- current-to-pbest/1: ``v = x_i + F_i (x_pbest - x_i) + F_i (x_r1 - x~_r2)``, ``x_pbest`` one of
  the ``round(p_i NP)`` best under ``<_eps``, ``x_r1`` from the population, ``x~_r2`` from the
  population plus the archive, ``i``, ``r1``, ``r2`` distinct;
- binomial crossover with ``j_rand``; a variable beyond a bound is put halfway between the
  target's value and that bound (Tanabe's code);
- the trial replaces its target unless the target is strictly better under ``<_eps``; a strictly
  better trial is a success: its ``CR_i``, ``F_i`` and improvement are recorded and the target
  goes to the archive (|A| <= NP, random members dropped when it overflows).

Memory update (:func:`update_memory`): when a generation had successes, slot ``k`` (round-robin)
takes the weighted mean of ``S_CR`` and the weighted Lehmer mean of ``S_F``, weights
proportional to the improvements.  Memories start at 0.5; H = 100, NP = 100 (the paper's and
Tanabe's values).

The improvement with constraints (our choice; SHADE knows only ``|f(u) - f(x)|``): when the
epsilon comparison decided by cost (both violations within eps, or equal), ``|f_target -
f_trial|``; otherwise it decided by violation, and the improvement is the violation decrease
``v_target - v_trial``.

Trials are stored in the problem's canonical form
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
from uavplan.planner.optimizers.de import binomial_crossover
from uavplan.planner.optimizers.epsilon import (
    DEFAULT_SCHEDULE,
    EpsilonSchedule,
    eps_better,
    eps_order,
)


def shade(
    problem: Problem,
    *,
    seed: int,
    max_fe: int = 20000,
    pop_size: int = 100,
    memory_size: int = 100,
    p_max: float = 0.2,
    epsilon: EpsilonSchedule = DEFAULT_SCHEDULE,
    progress=None,
    x0: np.ndarray | None = None,
) -> OptimizeResult:
    """Minimise ``problem`` with SHADE."""
    return _SHADE(problem, seed, max_fe, pop_size, memory_size, p_max, epsilon, progress, x0).run()


def update_memory(m_cr, m_f, k, s_cr, s_f, improvement):
    """SHADE's success-history update; returns new ``(m_cr, m_f, k)``, inputs untouched.

    ``w = improvement / sum(improvement)``; ``M_CR[k] = sum(w S_CR)``;
    ``M_F[k] = sum(w S_F^2) / sum(w S_F)``; ``k`` moves on by one (mod H).  Without successes
    nothing changes.
    """
    if len(s_cr) == 0:
        return m_cr, m_f, k
    w = np.asarray(improvement, dtype=float)
    w = w / w.sum()
    s_cr, s_f = np.asarray(s_cr, dtype=float), np.asarray(s_f, dtype=float)
    m_cr, m_f = np.array(m_cr, dtype=float), np.array(m_f, dtype=float)
    m_cr[k] = np.sum(w * s_cr)
    m_f[k] = np.sum(w * s_f**2) / np.sum(w * s_f)
    return m_cr, m_f, (k + 1) % len(m_cr)


def improvement(f, v, fn, vn, eps) -> np.ndarray:
    """How much each trial improved on its target (see the module docstring)."""
    by_cost = ((v <= eps) & (vn <= eps)) | (v == vn)
    return np.where(by_cost, np.abs(f - fn), v - vn)


class _SHADE:
    name = "shade"

    def __init__(self, problem, seed, max_fe, pop_size, memory_size, p_max, epsilon, progress, x0):
        if pop_size < 4:
            raise ValueError("SHADE needs a population of at least 4")
        self.problem = problem
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.budget = Budget(problem, max_fe, progress)
        self.x0 = x0
        self.pop_size, self.p_max = pop_size, p_max
        self.m_cr = np.full(memory_size, 0.5)
        self.m_f = np.full(memory_size, 0.5)
        self.k = 0
        self.archive = np.empty((0, len(problem.lower)))
        self.schedule = epsilon

    def run(self) -> OptimizeResult:
        X, f, v = self.budget.evaluate(
            initial_population(self.problem, self.pop_size, self.rng, self.x0)
        )
        eps = self.schedule.initial(v)
        while not self.budget.exhausted:
            cr, F = self._parameters(len(X))
            mutants = self._mutants(X, eps_order(f, v, eps), F)
            trials = self._repair(binomial_crossover(X, mutants, cr[:, None], self.rng), X)
            new, fn, vn = self.budget.evaluate(trials)
            X, f, v = self._select(X, f, v, new, fn, vn, eps, cr, F)
            eps = self.schedule.update(eps, v, self.budget.used, self.budget.max_fe)
        return self.budget.result(
            self.name,
            self.seed,
            X,
            f,
            v,
            final_eps=eps,
            memory_cr=self.m_cr.tolist(),
            memory_f=self.m_f.tolist(),
        )

    def _parameters(self, n):
        r = self.rng.integers(0, len(self.m_cr), size=n)
        cr = np.clip(self.rng.normal(self.m_cr[r], 0.1), 0.0, 1.0)
        F = np.zeros(n)
        bad = np.ones(n, dtype=bool)
        while bad.any():  # redraw rounds, each vectorised over the individuals still <= 0
            F[bad] = self.m_f[r[bad]] + 0.1 * self.rng.standard_cauchy(bad.sum())
            bad = F <= 0
        return cr, np.minimum(F, 1.0)

    def _mutants(self, X, order, F):
        n = len(X)
        p = self.rng.uniform(2.0 / n, self.p_max, size=n)
        top = np.maximum(np.round(p * n).astype(np.intp), 2)
        pbest = order[(self.rng.random(n) * top).astype(np.intp)]
        pool = np.vstack([X, self.archive])
        r1 = _other(n, n, [np.arange(n)], self.rng)
        r2 = _other(n, len(pool), [np.arange(n), r1], self.rng)
        F = F[:, None]
        return X + F * (X[pbest] - X) + F * (X[r1] - pool[r2])

    def _repair(self, trials, X):
        lo, hi = self.problem.lower, self.problem.upper
        trials = np.where(trials < lo, (lo + X) / 2, trials)
        return canonical(self.problem, np.where(trials > hi, (hi + X) / 2, trials))

    def _select(self, X, f, v, new, fn, vn, eps, cr, F):
        k = len(new)
        better = eps_better(fn, vn, f[:k], v[:k], eps)
        keep = ~eps_better(f[:k], v[:k], fn, vn, eps)
        gain = improvement(f[:k], v[:k], fn, vn, eps)[better]
        self.m_cr, self.m_f, self.k = update_memory(
            self.m_cr, self.m_f, self.k, cr[:k][better], F[:k][better], gain
        )
        self._archive(X[:k][better])
        X, f, v = X.copy(), f.copy(), v.copy()
        X[:k][keep], f[:k][keep], v[:k][keep] = new[keep], fn[keep], vn[keep]
        return X, f, v

    def _archive(self, losers):
        archive = np.vstack([self.archive, losers])
        if len(archive) > self.pop_size:
            keep = self.rng.choice(len(archive), self.pop_size, replace=False)
            archive = archive[np.sort(keep)]
        self.archive = archive


def _other(n, size, exclude, rng):
    """(n,) indices into ``range(size)``, each differing from its row's indices in ``exclude``.

    Redraw rounds, each vectorised over the rows still clashing; with ``size >= n >= 4`` a
    round clashes with probability below 1/2, so the expected number of rounds is small."""
    pick = rng.integers(0, size, size=n)
    clash = np.logical_or.reduce([pick == e for e in exclude])
    while clash.any():
        pick[clash] = rng.integers(0, size, size=int(clash.sum()))
        clash = np.logical_or.reduce([pick == e for e in exclude])
    return pick
