"""The four rivals of GBSO-CR: GBSO, GA, DE, SHADE."""

import inspect

import numpy as np
import pytest
from uavplan.planner.optimizers import get_optimizer, minimize
from uavplan.planner.optimizers.de import binomial_crossover, distinct_others
from uavplan.planner.optimizers.shade import improvement, update_memory

RIVALS = ("gbso", "ga", "de", "shade")


class ShiftedSphere:
    """min sum((x - 1)^2) subject to sum(x) <= D / 2: the optimum is x = 1/2 everywhere, f = D/4.

    The unconstrained optimum (x = 1, f = 0) is infeasible, so an optimizer that ignores the
    violation ends at the wrong point."""

    def __init__(self, dim=8):
        self.dim = dim
        self.lower = np.full(dim, -5.0)
        self.upper = np.full(dim, 5.0)
        self.calls = 0
        self.rows = 0

    def evaluate(self, X):
        assert X.ndim == 2 and X.shape[1] == self.dim and len(X) >= 1
        assert np.all(X >= self.lower) and np.all(X <= self.upper)
        self.calls += 1
        self.rows += len(X)
        return ((X - 1) ** 2).sum(1), np.maximum(0.0, X.sum(1) - self.dim / 2)


SOLVING_OPTIONS = {"gbso": {}, "ga": {}, "shade": {}, "de": {"cr": 0.9}}


@pytest.mark.parametrize("algorithm", RIVALS)
def test_solves_a_constrained_sphere_within_the_exact_budget(algorithm):
    problem = ShiftedSphere()
    options = SOLVING_OPTIONS[algorithm]
    r = minimize(problem, algorithm, seed=5, max_fe=6037, **options)  # not a multiple of any NP
    assert r.evaluations == problem.rows == 6037
    assert r.history[-1, 0] == 6037 and len(r.history) == problem.calls
    optimum = problem.dim / 4
    assert r.violation < 1e-2
    assert r.cost < optimum + 0.5, (r.cost, r.violation)
    first_best = r.history[0]
    assert r.cost < first_best[1] or first_best[2] > 0


def test_de_with_table4_settings_improves_but_stalls():
    # CR = 1 makes the trial x_r1 + F (x_r2 - x_r3) independent of its target: duplicates copy
    # themselves and the population collapses early (the paper's DE is its worst performer too)
    problem = ShiftedSphere()
    r = minimize(problem, "de", seed=5, max_fe=6037)
    assert r.evaluations == problem.rows == 6037
    assert r.violation == 0.0 and r.cost < r.history[0, 1] / 4
    assert r.population.std(0).max() < 1e-3


@pytest.mark.parametrize("algorithm", RIVALS)
@pytest.mark.parametrize("max_fe", [1, 7, 101])
def test_never_spends_more_than_the_budget(algorithm, max_fe):
    problem = ShiftedSphere()
    r = minimize(problem, algorithm, seed=0, max_fe=max_fe)
    assert r.evaluations == problem.rows == max_fe


@pytest.mark.parametrize("algorithm", RIVALS)
def test_same_seed_same_result_other_seed_other_result(algorithm):
    a = minimize(ShiftedSphere(), algorithm, seed=11, max_fe=1500)
    b = minimize(ShiftedSphere(), algorithm, seed=11, max_fe=1500)
    c = minimize(ShiftedSphere(), algorithm, seed=12, max_fe=1500)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    np.testing.assert_array_equal(a.population, b.population)
    assert not np.array_equal(a.x, c.x)


@pytest.mark.parametrize("algorithm", RIVALS)
def test_final_population_has_the_table4_size(algorithm):
    sizes = {"gbso": 25, "ga": 100, "de": 25, "shade": 100}
    r = minimize(ShiftedSphere(), algorithm, seed=1, max_fe=1000)
    assert r.population.shape == (sizes[algorithm], 8)
    assert 0.0 <= r.feasible_rate <= 1.0


def test_shade_memory_update_by_hand():
    m_cr, m_f = np.full(4, 0.5), np.full(4, 0.5)
    # two successes, improvements 1 and 3: weights 1/4 and 3/4
    new_cr, new_f, k = update_memory(m_cr, m_f, 2, [0.2, 0.6], [0.4, 0.8], [1.0, 3.0])
    assert k == 3
    assert new_cr[2] == pytest.approx(0.25 * 0.2 + 0.75 * 0.6)  # 0.5
    # Lehmer mean: (0.25*0.16 + 0.75*0.64) / (0.25*0.4 + 0.75*0.8) = 0.52 / 0.7
    assert new_f[2] == pytest.approx(0.52 / 0.7)
    assert np.delete(new_cr, 2).tolist() == [0.5] * 3 and np.delete(new_f, 2).tolist() == [0.5] * 3
    assert m_cr.tolist() == [0.5] * 4  # inputs untouched
    # the slot index wraps round, and no successes leave everything as it was
    assert update_memory(new_cr, new_f, 3, [0.9], [0.9], [2.0])[2] == 0
    same = update_memory(new_cr, new_f, 3, [], [], [])
    assert same[2] == 3 and same[0] is new_cr


def test_shade_improvement_uses_cost_within_eps_and_violation_outside():
    f, v = np.array([10.0, 10.0, 10.0]), np.array([0.0, 0.5, 2.0])
    fn, vn = np.array([7.0, 12.0, 30.0]), np.array([0.0, 0.1, 0.5])
    # within eps = 1 for the first two pairs: by cost; the third by violation
    np.testing.assert_allclose(improvement(f, v, fn, vn, eps=1.0), [3.0, 2.0, 1.5])


def test_de_donors_are_distinct_and_crossover_keeps_one_mutant_variable():
    rng = np.random.default_rng(0)
    r = distinct_others(25, 3, rng)
    i = np.arange(25)
    assert np.all((r[0] != i) & (r[1] != i) & (r[2] != i))
    assert np.all((r[0] != r[1]) & (r[1] != r[2]) & (r[0] != r[2]))
    X, M = np.zeros((50, 6)), np.ones((50, 6))
    assert np.all(binomial_crossover(X, M, 1.0, rng) == 1.0)  # CR = 1: all from the mutant
    assert np.all(binomial_crossover(X, M, 0.0, rng).sum(1) == 1)  # CR = 0: j_rand only


def test_gbso_reinitialises_a_collapsed_population():
    # a narrow box makes the population collapse below the spread threshold quickly
    problem = ShiftedSphere(dim=4)
    r = minimize(problem, "gbso", seed=2, max_fe=5000, reinit_spread=0.05)
    assert r.extra["reinitialisations"] > 0
    assert r.evaluations == problem.rows == 5000


@pytest.mark.parametrize("algorithm", ("gbso-cr", *RIVALS))
def test_x0_takes_the_first_places_of_the_initial_population(algorithm):
    problem = ShiftedSphere()
    optimum = np.full(problem.dim, 0.5)
    pop = inspect.signature(get_optimizer(algorithm)).parameters["pop_size"].default
    seeded = minimize(problem, algorithm, seed=3, max_fe=pop, x0=optimum[None])
    assert seeded.evaluations == pop and seeded.cost == pytest.approx(problem.dim / 4)
    assert np.array_equal(seeded.x, optimum) and seeded.violation == 0
    # the random rest is the unseeded draw: same seed, same population but the first row
    plain = minimize(ShiftedSphere(), algorithm, seed=3, max_fe=pop)
    assert np.array_equal(seeded.population[1:], plain.population[1:])
    assert plain.cost > seeded.cost
    far = np.full((1, problem.dim), 99.0)  # clipped to the bounds
    r = minimize(ShiftedSphere(), algorithm, seed=3, max_fe=pop, x0=far)
    assert np.all(r.population[0] == problem.upper)
