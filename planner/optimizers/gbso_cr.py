"""GBSO-CR: crossover-recombination global-best brain storm optimization (the paper's Tables 1-2).

Each generation: group the population by the epsilon comparison, build the per-variable donors
(:mod:`planner.optimizers.bso`), recombine them with the global best (Table 2), perturb them with
the shrinking step, keep each new idea that beats its parent under ``<_eps``, update eps.

Where the paper is silent or wrong, these choices are made:

- ``N(mu, 0)``: a normal with zero spread would make the perturbation vanish; it is read as the
  standard normal N(0, 1), as in BSO and GBSO, drawn per variable.
- ``step``: BSO's N(0, 1) noise assumes variables of range ~100; ours mix 1000 km and 0.5 km
  ranges, so ``step`` is per variable, ``step_fraction * (upper - lower)``.  The default
  ``step_fraction`` is 0.12: an early perturbation of about a tenth of each range keeps the
  population spread over several routes long enough for the cost to choose between them; it
  shrinks with ``exp(1 - MaxFE/(MaxFE - FE + 1))`` (0.37 at half the budget, 0.05 at three
  quarters), which leaves the fine refinement to the end of the run.  With 0.02 the population
  settles on one route within ~20 generations, whichever the first good random path took
  (seeds 0-99 on paper-table3: 1047 +- 83, 13 runs on worse routes; 0.10 and 0.15: 3 and 7;
  0.12: none; see benchmarks/gbso_cr_quality.py).
- ``rand`` in the step is drawn per variable, like every other random choice of the
  per-variable update (Table 1 builds an idea one variable at a time): each coordinate gets
  its own step length in ``[0, step)``, so one idea can move a waypoint far and its neighbours
  little, which a single draw per idea (BSO's vector update) cannot.
- New ideas are stored canonically (:func:`planner.optimizers.base.canonical`; for the UAV
  problem: waypoints in route order), so that the per-variable donors combine like with like.
- Table 2's mask ``rand(1, D) < CR`` is drawn afresh for every individual; there is no forced
  variable (no ``j_rand``), as printed.
- ``GlobalBest`` that the trials recombine with is the best of the current population under the
  current eps.  The result reports the best ever evaluated under the feasibility rules
  (eps = 0), which is what a user flies.
- Selection is one-to-one, new idea against its own parent, under ``<_eps`` (BSO's replacement).
- New ideas are clipped to the bounds.

Measured and not adopted (seeds 1-25 as in ``uavplan experiment``, paper-table3 / its mirror,
20 000 FEs; GBSO's median is 1017.5 / 1017.2).  GBSO-CR is still improving when the step dies
(best cost ~1037 at 14 000 FEs, ~1021 at 16 000, flat after ~18 000), so its median is set by how
fast it converges while the step still has a size.  Every ambiguous point was tried:
``GlobalBest`` = best ever (1023.3 / 1021.2 median, more bad routes: max 1298), one ``rand`` per
idea (1020.7, max 1394), the decay counted in generations, reflection and midpoint bounds (reflect:
1019.4 / 1019.4 over 100 seeds, but 2 + 2 runs on worse routes), replacing a random member
instead of the parent, Tc 0.7 / 0.9, cp 1, tau 0 / 0.5, ``step_fraction`` 0.08-0.14.  The only
thing that lowers the median is converging sooner (a smaller step, reflection), and that brings
back runs on worse routes (0.10: 3 + 3 in 100 seeds; 0.08: max 1250 in 25); none of them makes
GBSO-CR's median lower than GBSO's, so the defaults above stay.
"""

from __future__ import annotations

import numba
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


def gbso_cr(
    problem: Problem,
    *,
    seed: int,
    max_fe: int = 20000,
    pop_size: int = 25,
    m: int = 5,
    cr: float = 0.1,
    p_one_cluster: float = 0.8,
    p_one_center: float = 0.4,
    p_two_centers: float = 0.5,
    step_fraction: float = 0.12,
    epsilon: EpsilonSchedule = DEFAULT_SCHEDULE,
    reinject_after: float | None = None,
    progress=None,
    x0: np.ndarray | None = None,
) -> OptimizeResult:
    """Minimise ``problem`` with GBSO-CR; the defaults are the paper's Table 4.

    ``reinject_after`` (not the paper's; the seeded runs of :mod:`planner.planning` use it): a
    population without any feasible individual for this fraction of ``max_fe`` gets the best
    individual ever evaluated back (:class:`planner.optimizers.base.Reinjection`)."""
    return _GBSOCR(
        problem,
        seed,
        max_fe,
        pop_size,
        m,
        cr,
        (p_one_cluster, p_one_center, p_two_centers),
        step_fraction,
        epsilon,
        reinject_after,
        progress,
        x0,
    ).run()


class _GBSOCR:
    name = "gbso-cr"

    def __init__(
        self,
        problem,
        seed,
        max_fe,
        pop_size,
        m,
        cr,
        probs,
        step_fraction,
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
        self.pop_size, self.m, self.cr, self.probs = pop_size, m, cr, probs
        self.step = step_fraction * (problem.upper - problem.lower)
        self.schedule = epsilon
        self.reinject = Reinjection.after_fraction(reinject_after, max_fe)

    def run(self) -> OptimizeResult:
        X, f, v = self.budget.evaluate(
            initial_population(self.problem, self.pop_size, self.rng, self.x0)
        )
        eps = self.schedule.initial(v)
        while not self.budget.exhausted:
            order = eps_order(f, v, eps)
            donors = bso_donors(X, order, self.rng, self.m, *self.probs)
            new, fn, vn = self.budget.evaluate(self._new_ideas(donors, X[order[0]]))
            X, f, v = one_to_one(X, f, v, new, fn, vn, eps)
            eps = self.schedule.update(eps, v, self.budget.used, self.budget.max_fe)
            X, f, v = self.reinject(self.budget, X, f, v, eps)
        return self.budget.result(
            self.name, self.seed, X, f, v, final_eps=eps, reinjections=self.reinject.count
        )

    def _new_ideas(self, donors: np.ndarray, gbest: np.ndarray) -> np.ndarray:
        """Table 2's recombination (each variable from the global best with probability CR, else
        the donor), then the perturbation by the shrinking step, clipped to the bounds: one pass
        over three (NP, D) draws, in that order."""
        from_best = self.rng.random(donors.shape)
        xi = self.rng.random(donors.shape)
        noise = self.rng.standard_normal(donors.shape)
        scale = step_size(self.budget.used, self.budget.max_fe)
        bounds = self.problem.lower, self.problem.upper
        new = _recombine_perturb(
            donors, gbest, from_best, self.cr, xi, scale, self.step, noise, *bounds
        )
        return canonical(self.problem, new)


@numba.njit(cache=True)
def _recombine_perturb(donors, gbest, u, cr, xi, scale, step, noise, lower, upper):
    n, d = donors.shape
    out = np.empty((n, d))
    for i in range(n):
        for j in range(d):
            trial = gbest[j] if u[i, j] < cr else donors[i, j]
            new = trial + xi[i, j] * scale * step[j] * noise[i, j]
            out[i, j] = min(max(new, lower[j]), upper[j])
    return out
