from pathlib import Path

import numpy as np
import pytest
from uavplan.planner.optimizers import minimize
from uavplan.planner.optimizers.base import Budget, Reinjection
from uavplan.planner.optimizers.bso import bso_donors, fitness_groups, step_size
from uavplan.planner.planning import seeded_minimize
from uavplan.planner.problem import PathProblem
from uavplan.planner.scenario import Scenario, load_scenario

FIXTURES = Path(__file__).parent / "fixtures"


class Sphere:
    """min sum(x^2) subject to sum(x) >= 1 (optimum 1/D in every variable, f = 1/D)."""

    def __init__(self, dim=5):
        self.lower = np.full(dim, -5.0)
        self.upper = np.full(dim, 5.0)
        self.calls = 0

    def evaluate(self, X):
        self.calls += len(X)
        return (X**2).sum(1), np.maximum(0, 1 - X.sum(1))


def test_improves_on_a_constrained_sphere_within_the_exact_budget():
    problem = Sphere()
    r = minimize(problem, "gbso-cr", seed=3, max_fe=3007)
    assert r.evaluations == problem.calls == 3007
    assert r.history[-1, 0] == 3007
    assert r.violation < 1e-3 and r.cost < 0.3
    assert r.cost <= r.history[0, 1] or r.history[0, 2] > 0


def test_same_seed_same_result_other_seed_other_result():
    p = PathProblem(load_scenario())
    a = minimize(p, "gbso-cr", seed=11, max_fe=2000)
    b = minimize(p, "gbso-cr", seed=11, max_fe=2000)
    c = minimize(p, "gbso-cr", seed=12, max_fe=2000)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    assert a.cost == b.cost and not np.array_equal(a.x, c.x)


def test_fitness_groups_deal_ranks_like_cards():
    order = np.array([7, 3, 9, 0, 1, 2, 4, 5, 6, 8, 10])
    sizes, members = fitness_groups(order, 5)
    assert sizes.tolist() == [3, 2, 2, 2, 2]
    assert members[0].tolist() == [7, 2, 10]  # ranks 0, 5, 10
    assert members[1].tolist() == [3, 4, -1]


def test_donors_come_from_the_population_or_its_blends():
    rng = np.random.default_rng(0)
    X = rng.integers(0, 100, size=(25, 8)).astype(float)
    order = np.argsort(X[:, 0])
    D = bso_donors(X, order, rng, p_one_cluster=1.0)  # one cluster: copies of members
    assert all(np.isin(D[:, j], X[:, j]).all() for j in range(8))
    D = bso_donors(X, order, rng, p_one_cluster=0.0)  # two clusters: convex blends
    assert np.all(D >= X.min(0) - 1e-9) and np.all(D <= X.max(0) + 1e-9)


def test_step_shrinks_from_one_to_zero():
    assert step_size(0, 20000) == pytest.approx(1.0, abs=1e-4)
    assert step_size(10000, 20000) == pytest.approx(np.exp(-1), rel=1e-3)
    assert step_size(19999, 20000) < 1e-6


def test_reinjection_waits_then_puts_the_lost_best_in_place_of_the_worst():
    problem = Sphere(dim=2)
    budget = Budget(problem, 100)
    budget.evaluate(np.array([[0.5, 0.5]]))  # feasible, f = 0.5: the best ever
    X = np.array([[0.0, 0.0], [-1.0, 0.0], [0.2, 0.2]])
    f, v = problem.evaluate(X)  # all infeasible: violations 1, 2, 0.6
    reinject = Reinjection(after=10)
    budget.used = 20
    assert reinject(budget, X, f, v, 0.0)[0] is X  # the wait starts now
    budget.used = 29
    assert reinject(budget, X, f, v, 0.0)[0] is X
    budget.used = 30
    Y, fy, vy = reinject(budget, X, f, v, 0.0)
    np.testing.assert_array_equal(Y, [[0.0, 0.0], [0.5, 0.5], [0.2, 0.2]])  # the worst went
    assert (fy[1], vy[1]) == (0.5, 0.0) and reinject.count == 1
    np.testing.assert_array_equal(X[1], [-1.0, 0.0])  # the caller's arrays are untouched
    # under an eps that takes in the population, its cheaper ideas beat the best: kept as is
    late = Reinjection(after=0)
    assert late(budget, X, f, v, 5.0)[0] is X
    # a feasible member ends the wait; without ``after`` nothing is ever put back
    feasible = X.copy()
    feasible[0] = [1.0, 1.0]
    fs, vs = problem.evaluate(feasible)
    assert late(budget, feasible, fs, vs, 0.0)[0] is feasible
    assert Reinjection(None)(budget, X, f, v, 0.0)[0] is X


def test_a_seeded_run_gets_its_lost_seed_back_on_a_wall():
    # a generated wall (benchmarks/suite/generate.py --offset 800): wall-cutting children
    # replace every seed, and without its best path back the run regained feasibility 7 % above
    # the best known with a detour at the start (526.5 then, with the samples even in the
    # parameter; 534.7 with them even along the curve, seeded GBSO-CR at 200 000 FEs).  Of
    # seeds 1-3, seeds 1 and 2 lose their seeds
    problem = PathProblem(Scenario.model_validate_json((FIXTURES / "wall-801.json").read_text()))
    reinjected = 0
    for seed in (1, 2, 3):
        result, _ = seeded_minimize(problem, "gbso-cr", seed=seed, max_fe=20000)
        reinjected += result.extra["reinjections"]
        assert result.feasible and result.cost < 534.68 * 1.02
    assert reinjected >= 1
