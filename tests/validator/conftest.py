"""Short UAV-scale paths laid by hand: each flight is a few simulated minutes of the Aerosonde."""

import pytest
from uavplan.validator.synthetic import flat_scenario, hand_plan

SIZE = 3000.0  # metres
Z0 = 300.0


def straight_line_plan(**uav):
    free = [[SIZE * (i + 1) / 6, SIZE / 2, Z0] for i in range(5)]
    return hand_plan(flat_scenario(SIZE, [0, SIZE / 2, Z0], [SIZE, SIZE / 2, Z0], 5, **uav), free)


def weave_plan(amplitude: float):
    """An S-weave across the line: amplitude 100 m gives turns of R ~ 625 m, 900 m R ~ 70 m."""
    free = [
        [SIZE * (i + 1) / 6, SIZE / 2 + (amplitude if i % 2 else -amplitude), Z0] for i in range(5)
    ]
    return hand_plan(flat_scenario(SIZE, [0, SIZE / 2, Z0], [SIZE, SIZE / 2, Z0], 5), free)


def step_climb_plan(rise: float):
    """Level, then a climb of ``rise`` metres over about a kilometre, then level."""
    free = [[SIZE * (i + 1) / 6, SIZE / 2, Z0 + (rise if i >= 2 else 0.0)] for i in range(5)]
    goal = [SIZE, SIZE / 2, Z0 + rise]
    return hand_plan(flat_scenario(SIZE, [0, SIZE / 2, Z0], goal, 5), free)


@pytest.fixture(scope="session")
def gentle_plan():
    return weave_plan(100.0)
