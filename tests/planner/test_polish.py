import numpy as np
import pytest
from uavplan.planner.optimizers.epsilon import eps_better
from uavplan.planner.optimizers.polish import _Polish, polish
from uavplan.planner.planning import make_plan, seeded_minimize
from uavplan.planner.problem import PathProblem
from uavplan.planner.scenario import load_scenario


class Shifted:
    """min |x - target|^2 subject to x_0 <= 2, in blocks of 3 (optimum: the target, f = 0)."""

    def __init__(self, dim=9):
        self.lower = np.full(dim, -10.0)
        self.upper = np.full(dim, 10.0)
        self.target = np.linspace(-3, 1.5, dim)
        self.calls = 0

    def evaluate(self, X):
        self.calls += len(X)
        return ((X - self.target) ** 2).sum(1), np.maximum(0, X[:, 0] - 2)


def test_polish_spends_the_exact_budget_and_walks_towards_the_optimum():
    problem = Shifted()
    x = np.full(9, 5.0)
    start = ((x - problem.target) ** 2).sum()  # 246.4, and x_0 = 5 breaks x_0 <= 2
    r = polish(problem, x, seed=1, max_fe=2001, sigma=0.05)
    assert r.evaluations == problem.calls == 2001
    assert r.history[0, 1] == pytest.approx(start) and r.history[0, 2] == 3
    assert r.violation == 0 and r.cost < 1e-3 * start


def test_polish_is_never_worse_than_its_start_and_the_seed_fixes_it():
    rng = np.random.default_rng(5)
    for _ in range(20):
        problem = Shifted()
        x = rng.uniform(-10, 10, 9)
        f0, v0 = problem.evaluate(x[None])
        a = polish(problem, x, seed=7, max_fe=int(rng.integers(1, 300)))
        assert not eps_better(f0[0], v0[0], a.cost, a.violation, 0.0)
        b = polish(problem, x, seed=7, max_fe=a.evaluations)
        assert np.array_equal(a.x, b.x) and a.cost == b.cost


def test_each_trial_moves_one_whole_block_and_every_block_gets_moves():
    problem = Shifted(dim=12)
    x = np.zeros(12)
    trials = _Polish(problem, x, 3, 100, 3, 200, 0.01, 1.3, 0.85, None)._trials(x, 0.1)
    changed = trials.reshape(200, 4, 3) != 0
    assert np.array_equal(changed.all(axis=2), changed.any(axis=2))  # whole blocks move
    assert np.all(changed.any(axis=2).sum(axis=1) == 1)
    assert np.all(changed.any(axis=2).sum(axis=0) > 20)


def test_a_seeded_plan_ends_with_a_polish_that_gains_within_the_budget():
    scenario = load_scenario()
    doc = make_plan(scenario, seed=1, max_fe=20000)
    assert doc["evaluations"] == 20000
    assert doc["polish"]["evaluations"] == 2000
    assert doc["cost"] < doc["polish"]["cost_before"]
    assert doc["history"][-1][0] == 20000 and doc["history"][-1][1] == doc["cost"]
    assert make_plan(scenario, seed=1, max_fe=2000, init="random")["polish"] is None


def test_the_polish_gains_on_the_shipped_scenario_on_average():
    """Over a few seeds the polished path is clearly cheaper than the run it polishes (measured:
    1.6 on average over seeds 1-25 at 20 000 FEs; a polish that perturbs every variable at once
    gains 0.14, see planner.optimizers.polish)."""
    problem = PathProblem(load_scenario())
    gains = []
    for seed in (1, 2, 3, 4):
        result, seeding = seeded_minimize(problem, "gbso-cr", seed, 20000)
        gains.append(seeding.polish["cost_before"] - result.cost)
    assert min(gains) >= 0 and np.mean(gains) > 0.5
