"""GBSO: El-Abd's global-best brain storm optimization (Swarm and Evolutionary Computation 37,
2017), the algorithm GBSO-CR modifies.

Each generation: group the population by the epsilon comparison (fitness-based grouping), build
the per-variable donors (:mod:`planner.optimizers.bso`, shared with GBSO-CR), perturb them with
the shrinking step, pull every variable towards the global best, keep each new idea that beats
its parent under ``<_eps``, update eps, and re-initialise the population if it has collapsed.

What is confirmed and what is chosen (the paper itself was not in our corpora; a secondary
summary confirms fitness grouping, per-variable updating, the global-best guidance with a C that
grows over the search, and "a re-initialisation scheme triggered by the current state of the
population"):

- Global-best guidance, after the perturbation, per variable:
  ``x_j += rand_j * C * (gbest_j - x_j)`` with ``C = c_min + (c_max - c_min) * FEs / MaxFE``.
  ``c_min = 0.2`` and ``c_max = 0.8`` are the commonly quoted values, *unconfirmed*.
- Step and storage: as in GBSO-CR (same donors; the same ``N(0, 1)`` noise scaled per
  variable by ``step_fraction * (upper - lower)`` with ``step_fraction = 0.12`` and a ``rand``
  per variable; the same ``exp(1 - MaxFE / (MaxFE - FE + 1))`` decay; new ideas stored in the
  problem's canonical form), so the two algorithms differ exactly by guidance-versus-crossover
  and the re-initialisation.
- Re-initialisation trigger (*unconfirmed*, our choice): the population has collapsed when the
  spread of every variable, ``std_j / (upper_j - lower_j)``, is below ``reinit_spread``; then all
  ideas but the current best (under eps) are redrawn from the problem's sampler and evaluated
  (their FEs count).  Because the step shrinks to almost nothing, the population collapses in
  the last quarter or so of a 20 000-FE run and re-initialises several times there; the best
  idea is kept, so this restarts the search around it, and the final population (equation 11's
  feasible rate) may be a fresh one.
- ``gbest`` is the best of the current population under the current eps; the result reports the
  best ever evaluated under the feasibility rules (eps = 0).
- Selection is one-to-one under ``<_eps``; new ideas are clipped to the bounds.
"""

from __future__ import annotations

import numpy as np
from uavplan.planner.optimizers.base import (
    Budget,
    OptimizeResult,
    Problem,
    Reinjection,
    canonical,
    initial_population,
    one_to_one,
)
from uavplan.planner.optimizers.bso import bso_donors, step_size
from uavplan.planner.optimizers.epsilon import DEFAULT_SCHEDULE, EpsilonSchedule, eps_order


def gbso(
    problem: Problem,
    *,
    seed: int,
    max_fe: int = 20000,
    pop_size: int = 25,
    m: int = 5,
    p_one_cluster: float = 0.8,
    p_one_center: float = 0.4,
    p_two_centers: float = 0.5,
    c_min: float = 0.2,
    c_max: float = 0.8,
    step_fraction: float = 0.12,
    reinit_spread: float = 1e-3,
    epsilon: EpsilonSchedule = DEFAULT_SCHEDULE,
    reinject_after: float | None = None,
    progress=None,
    x0: np.ndarray | None = None,
) -> OptimizeResult:
    """Minimise ``problem`` with GBSO; the defaults are the paper's Table 4 where it gives them.

    ``reinject_after``: as for GBSO-CR (:func:`planner.optimizers.gbso_cr.gbso_cr`)."""
    probs = (p_one_cluster, p_one_center, p_two_centers)
    return _GBSO(
        problem,
        seed,
        max_fe,
        pop_size,
        m,
        probs,
        (c_min, c_max),
        step_fraction,
        reinit_spread,
        epsilon,
        reinject_after,
        progress,
        x0,
    ).run()


class _GBSO:
    name = "gbso"

    def __init__(
        self,
        problem,
        seed,
        max_fe,
        pop_size,
        m,
        probs,
        c_range,
        step_fraction,
        reinit_spread,
        epsilon,
        reinject_after,
        progress,
        x0,
    ):
        self.problem = problem
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.budget = Budget(problem, max_fe, progress)
        self.x0 = x0
        self.pop_size, self.m, self.probs, self.c_range = pop_size, m, probs, c_range
        self.range = problem.upper - problem.lower
        self.step = step_fraction * self.range
        self.reinit_spread = reinit_spread
        self.schedule = epsilon
        self.reinits = 0
        self.reinject = Reinjection.after_fraction(reinject_after, max_fe)

    def run(self) -> OptimizeResult:
        X, f, v = self.budget.evaluate(
            initial_population(self.problem, self.pop_size, self.rng, self.x0)
        )
        eps = self.schedule.initial(v)
        while not self.budget.exhausted:
            order = eps_order(f, v, eps)
            donors = bso_donors(X, order, self.rng, self.m, *self.probs)
            new = self._guide(self._perturb(donors), X[order[0]])
            new, fn, vn = self.budget.evaluate(new)
            X, f, v = one_to_one(X, f, v, new, fn, vn, eps)
            eps = self.schedule.update(eps, v, self.budget.used, self.budget.max_fe)
            X, f, v = self.reinject(self.budget, X, f, v, eps)
            if self._collapsed(X) and not self.budget.exhausted:
                X, f, v = self._reinitialise(X, f, v, eps)
        return self.budget.result(
            self.name,
            self.seed,
            X,
            f,
            v,
            final_eps=eps,
            reinitialisations=self.reinits,
            reinjections=self.reinject.count,
        )

    def _perturb(self, donors: np.ndarray) -> np.ndarray:
        xi = self.rng.random(donors.shape) * step_size(self.budget.used, self.budget.max_fe)
        return donors + xi * self.step * self.rng.standard_normal(donors.shape)

    def _guide(self, new: np.ndarray, gbest: np.ndarray) -> np.ndarray:
        c_min, c_max = self.c_range
        c = c_min + (c_max - c_min) * self.budget.used / self.budget.max_fe
        new = new + self.rng.random(new.shape) * c * (gbest - new)
        return canonical(self.problem, np.clip(new, self.problem.lower, self.problem.upper))

    def _collapsed(self, X: np.ndarray) -> bool:
        return bool(np.all(X.std(axis=0) < self.reinit_spread * self.range))

    def _reinitialise(self, X, f, v, eps):
        """Keep the best idea, redraw and evaluate the others (a cut budget keeps the rest)."""
        self.reinits += 1
        best = eps_order(f, v, eps)[0]
        rest = np.delete(np.arange(len(X)), best)
        fresh, ff, vf = self.budget.evaluate(initial_population(self.problem, len(rest), self.rng))
        X, f, v = X.copy(), f.copy(), v.copy()
        idx = rest[: len(fresh)]
        X[idx], f[idx], v[idx] = fresh, ff, vf
        return X, f, v
