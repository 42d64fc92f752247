import numpy as np
import pytest
from uavplan.planner.optimizers.epsilon import EpsilonSchedule, eps_best, eps_better, eps_order

# (fa, va, fb, vb, eps) -> a <_eps b
TRUTH = [
    ((1, 0, 2, 0, 0), True),  # both feasible: by cost
    ((2, 0, 1, 0, 0), False),
    ((1, 0.5, 2, 0.2, 1.0), True),  # both within eps: by cost
    ((1, 0.5, 2, 0.2, 0.3), False),  # a beyond eps: by violation
    ((5, 0.1, 1, 0.2, 0.0), True),  # neither within eps: by violation
    ((1, 0.3, 2, 0.3, 0.0), True),  # equal violations: by cost
    ((2, 0.3, 1, 0.3, 0.0), False),
    ((1, 0.0, 1, 0.0, 0.0), False),  # a tie is not better
    ((9, 0.0, 1, 2.0, 1.0), True),  # feasible beats one beyond eps whatever the cost
]


@pytest.mark.parametrize("case, expected", TRUTH)
def test_truth_table(case, expected):
    fa, va, fb, vb, eps = case
    assert bool(eps_better(fa, va, fb, vb, eps)) is expected


def test_order_agrees_with_pairwise_comparison():
    rng = np.random.default_rng(5)
    f = rng.integers(0, 5, 40).astype(float)
    v = rng.choice([0.0, 0.1, 0.5, 2.0], 40)
    for eps in (0.0, 0.2, 1.0):
        order = eps_order(f, v, eps)
        a, b = order[:-1], order[1:]
        assert not np.any(eps_better(f[b], v[b], f[a], v[a], eps))
        best = eps_best(f, v, eps)
        assert not np.any(eps_better(f, v, f[best], v[best], eps))


def test_initial_eps_is_the_top_rho_violation():
    v = np.arange(1, 26, dtype=float)[::-1]  # 25 individuals, violations 25..1
    assert EpsilonSchedule(rho=0.25).initial(v) == 19.0  # ceil(0.25 * 25) = 7th largest
    assert EpsilonSchedule(rho=0.04).initial(v) == 25.0


def test_schedule_by_hand():
    s = EpsilonSchedule(beta=0.8, tc=0.5, cp=2, tau=0.1)
    mostly_infeasible = np.array([0.0, 1.0, 2.0, 3.0])
    # (1 - 100/500)^2 = 0.64, applied to the previous eps (compounding)
    assert s.update(10.0, mostly_infeasible, 100, 1000) == pytest.approx(6.4)
    assert s.update(6.4, mostly_infeasible, 200, 1000) == pytest.approx(6.4 * 0.36)
    # feasible share 0.8 >= beta: (1 + tau) * phi_max
    mostly_feasible = np.array([0.0, 0.0, 0.0, 0.0, 2.0])
    assert s.update(0.01, mostly_feasible, 200, 1000) == pytest.approx(2.2)
    # from Tc on: 0
    assert s.update(10.0, mostly_infeasible, 500, 1000) == 0.0
