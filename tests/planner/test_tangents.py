"""The shortest path around circles (planner/tangents.py)."""

import math

import numpy as np
import pytest
from uavplan.planner.tangents import tangent_path


def length(line: np.ndarray) -> float:
    return float(np.hypot(*np.diff(line, axis=0).T).sum())


def clearance(line: np.ndarray, circles: np.ndarray) -> float:
    """The least distance from the polyline to any circle's edge (negative inside), read
    densely along it."""
    steps = np.linspace(0.0, 1.0, 200)[:, None, None]
    dense = (line[:-1] + steps * np.diff(line, axis=0)).reshape(-1, 2)
    d = np.hypot(dense[:, None, 0] - circles[:, 0], dense[:, None, 1] - circles[:, 1])
    return float((d - circles[:, 2]).min())


def test_round_one_circle_by_its_tangents_and_arc():
    # start and goal 10 from the centre of a circle of 5: each tangent is sqrt(10^2 - 5^2) long
    # and meets the circle 60 degrees from the line, so the arc between them spans 60 degrees
    line = tangent_path([-10.0, 0.0], [10.0, 0.0], [[0.0, 0.0, 5.0]], inflate=0.0)
    assert length(line) == pytest.approx(2 * math.sqrt(75.0) + 5.0 * math.pi / 3, rel=1e-3)
    np.testing.assert_allclose(line[0], [-10.0, 0.0])
    np.testing.assert_allclose(line[-1], [10.0, 0.0])


def test_an_open_line_is_the_straight_line():
    line = tangent_path([0.0, 0.0], [10.0, 0.0], [[5.0, 3.0, 2.0]], inflate=0.1)
    np.testing.assert_allclose(line, [[0.0, 0.0], [10.0, 0.0]])


def test_a_gap_between_two_circles_is_taken_and_a_closed_one_is_not():
    # two circles of 4 either side of the line, their edges 0.4 apart: the line is open
    gap = np.array([[5.0, 4.2, 4.0], [5.0, -4.2, 4.0]])
    assert length(tangent_path([0.0, 0.0], [10.0, 0.0], gap, inflate=0.0)) == pytest.approx(10.0)
    # closed: the path goes round the pair, far longer, and keeps out of both
    closed = np.array([[5.0, 3.9, 4.0], [5.0, -3.9, 4.0]])
    line = tangent_path([0.0, 0.0], [10.0, 0.0], closed, inflate=0.0)
    assert length(line) > 14.0 and clearance(line, closed) > -1e-6


def test_a_start_ringed_by_circles_has_no_path():
    ring = [[6 * math.cos(a), 6 * math.sin(a), 2.0] for a in np.linspace(0, 2 * np.pi, 13)[:-1]]
    assert tangent_path([0.0, 0.0], [20.0, 0.0], ring, inflate=0.0) is None


@pytest.mark.parametrize("seed", range(6))
def test_random_circles_are_never_entered_and_the_path_is_no_longer_than_a_detour(seed):
    rng = np.random.default_rng(seed)
    circles = np.column_stack([rng.uniform(10, 90, (25, 2)), rng.uniform(2, 8, 25)])
    start, goal = np.array([0.0, 50.0]), np.array([100.0, 50.0])
    line = tangent_path(start, goal, circles, inflate=0.01)
    # a way round everything: down below the circles (y < 0) and back up
    detour = np.array([start, [0.0, -10.0], [100.0, -10.0], goal])
    assert line is not None
    assert clearance(line, circles) > -1e-6
    np.testing.assert_allclose(line[[0, -1]], [start, goal])
    assert 100.0 - 1e-9 <= length(line) <= length(detour)


@pytest.mark.parametrize("seed", range(4))
def test_nearest_neighbours_keep_out_and_are_no_shorter_than_every_pair(seed):
    # a field of 150 circles: tangents with each circle's 8 nearest only still give a path that
    # enters none of them, at least as long as the exact one; with every other circle as a
    # neighbour it is the exact path
    rng = np.random.default_rng(seed)
    circles = np.column_stack([rng.uniform(5, 95, (150, 2)), rng.uniform(1, 4, 150)])
    start, goal = np.array([0.0, 50.0]), np.array([100.0, 50.0])
    exact = tangent_path(start, goal, circles, inflate=0.01)
    few = tangent_path(start, goal, circles, inflate=0.01, neighbours=8)
    every = tangent_path(start, goal, circles, inflate=0.01, neighbours=149)
    assert exact is not None and few is not None
    assert clearance(few, circles) > -1e-6
    np.testing.assert_allclose(few[[0, -1]], [start, goal])
    assert length(few) >= length(exact) - 1e-9
    np.testing.assert_array_equal(every, exact)


def test_the_way_round_a_circle_that_overhangs_the_bounds_goes_the_other_side():
    # a circle of 5 on the line, its centre 1 above the lower edge y = 0: unbounded, the way
    # below is the shorter (the centre is above the line); inside the bounds only the way
    # above is left, and it keeps in them
    circle = [[0.0, 1.5, 5.0]]
    free = tangent_path([-10.0, 0.5], [10.0, 0.5], circle, inflate=0.0)
    assert free[:, 1].min() < -3.0
    bounds = ((-20.0, 20.0), (0.0, 20.0))
    line = tangent_path([-10.0, 0.5], [10.0, 0.5], circle, inflate=0.0, bounds=bounds)
    assert line[:, 1].min() >= 0.0 and line[:, 1].max() > 6.0
    assert length(line) > length(free) and clearance(line, np.array(circle)) > -1e-6
    # bounds that leave no way round: none
    assert tangent_path([-10.0, 0.5], [10.0, 0.5], circle, 0.0, bounds=((-20, 20), (0, 5))) is None
