import numpy as np
from uavplan.planner.scenario import load_scenario, parse_scenario
from uavplan.planner.terrain import peaks_height

from .conftest import flat_scenario


def test_grid_lookup_takes_the_cell_height_and_clamps_at_edges():
    heights = [[0.0, 1.0, 2.0], [10.0, 11.0, 12.0]]
    s = parse_scenario(
        flat_scenario(
            terrain={"type": "grid", "origin": [-10, -10], "cell": 2.0, "heights": heights},
            bounds={"x": [-10, 10], "y": [-10, 10], "z": [0, 20]},
            start={"x": -5, "y": 0, "z": 15},
            goal={"x": 5, "y": 0, "z": 15},
        )
    )
    t = s.terrain_map
    x = np.array([-10.0, -8.0, -7.9, -5.0, 50.0, -100.0])
    y = np.array([-10.0, -10.0, -9.0, -7.0, -7.5, 100.0])
    assert t.height(x, y).tolist() == [0.0, 1.0, 1.0, 12.0, 12.0, 10.0]


def test_peaks_are_rasterised_to_cell_centres():
    s = load_scenario()
    t = s.terrain_map
    assert t.heights.shape == (600, 1000)
    # a point takes the continuous height at the centre of its cell
    x, y = np.array([150.2, 499.9, 0.0]), np.array([400.7, 480.0, 0.0])
    centre_x, centre_y = np.floor(x) + 0.5, np.floor(y) + 0.5
    np.testing.assert_allclose(t.height(x, y), peaks_height(s.terrain.peaks, centre_x, centre_y))
    assert abs(t.height(150.5, 400.5) - 0.30) < 1e-3  # the top of the first hill


def test_lookup_is_vectorised_over_any_shape():
    t = load_scenario().terrain_map
    x = np.random.default_rng(0).uniform(0, 1000, size=(7, 5, 3))
    assert t.height(x, x * 0.6).shape == (7, 5, 3)
