"""Hand-laid paths for the c172x (R_min about 440 m, 50 m/s): the cases the verdict must get
right, and their flyable twins.  Each is a few kilometres: a minute or two of flight."""

import math

import numpy as np
from uavplan.validator.synthetic import flat_scenario, hand_plan

Z0 = 300.0
LENGTH = 4000.0
N_FREE = 9


def _line(n=N_FREE, length=LENGTH, y=0.0, z=Z0):
    return [[length * (i + 1) / (n + 1), y, z] for i in range(n)]


def _scenario(start, goal, n, size=None, peaks=(), **uav):
    size = size or LENGTH + 1000.0
    sc = flat_scenario(size, start, goal, n, **uav)
    sc["bounds"] = {"x": [-500.0, size], "y": [-size / 2, size / 2], "z": [0.0, 1500.0]}
    sc["terrain"] = {"type": "peaks", "cell": 20.0, "peaks": list(peaks)}
    return sc


def weave(amplitude: float):
    """An S-weave about the x axis: free points alternately ``amplitude`` either side."""
    free = [
        [x, amplitude * (1 if i % 2 else -1) if 0 < i < N_FREE - 1 else 0.0, z]
        for i, (x, _, z) in enumerate(_line())
    ]
    return hand_plan(_scenario([0, 0, Z0], [LENGTH, 0, Z0], N_FREE), free)


def kink(angle_deg: float, spacing: float):
    """Straight along x, then straight ``angle_deg`` to the left, the corner rounded by control
    points ``spacing`` apart about it."""
    a = math.radians(angle_deg)
    corner = np.array([LENGTH / 2, 0.0])
    before = [corner - np.array([k * spacing, 0.0]) for k in (4, 3, 2, 1)]
    after = [corner + k * spacing * np.array([math.cos(a), math.sin(a)]) for k in (1, 2, 3, 4)]
    free = [[p[0], p[1], Z0] for p in [*before, corner, *after]]
    end = corner + (LENGTH / 2) * np.array([math.cos(a), math.sin(a)])
    goal = [float(end[0]), float(end[1]), Z0]
    return hand_plan(_scenario([0, 0, Z0], goal, N_FREE), free)


def crest(clearance: float, min_clearance: float = 10.0):
    """Level at Z0 over a hill whose highest terrain cell lies ``clearance`` below the path."""
    peak = {"x": LENGTH / 2, "y": 0.0, "height": 200.0, "sx": 400.0, "sy": 400.0}
    sc = _scenario([0, 0, Z0], [LENGTH, 0, Z0], N_FREE, peaks=[peak], min_clearance=min_clearance)
    from uavplan.planner.scenario import parse_scenario

    top = float(parse_scenario(sc).terrain_map.heights.max())
    sc["terrain"]["peaks"][0]["height"] = 200.0 * (Z0 - clearance) / top
    return hand_plan(sc, _line())


def end_climb(rise: float, run: float):
    """Level, then at the very end a climb of ``rise`` metres over ``run`` metres."""
    free = _line()
    free[-1][0] = LENGTH - run
    return hand_plan(_scenario([0, 0, Z0], [LENGTH, 0, Z0 + rise], N_FREE), free)


def steady_climb(angle_deg: float):
    rise = LENGTH * math.tan(math.radians(angle_deg))
    free = [[x, 0.0, Z0 + rise * x / LENGTH] for x, _, _ in _line()]
    return hand_plan(_scenario([0, 0, Z0], [LENGTH, 0, Z0 + rise], N_FREE), free)


def turn(radius: float, y0: float = 0.0):
    """A 90-degree turn of about ``radius`` (a quarter circle's control points), from heading
    east to heading north, with straight legs either side; ``y0`` shifts it north."""
    cx, cy = 1500.0, y0 + radius
    arc = [
        [cx + radius * math.sin(t), cy - radius * math.cos(t), Z0]
        for t in np.linspace(0.0, math.pi / 2, 5)
    ]
    before = [[cx - 1000.0 * (1 - k / 2), y0, Z0] for k in range(2)]
    after = [[cx + radius, cy + 1000.0 * (k + 1) / 2, Z0] for k in range(2)]
    start, goal = [0.0, y0, Z0], [cx + radius, cy + 1500.0, Z0]
    sc = _scenario(start, goal, N_FREE)
    sc["bounds"] = {"x": [-500.0, 4000.0], "y": [y0 - 500.0, y0 + 4000.0], "z": [0.0, 1500.0]}
    return hand_plan(sc, [*before, *arc, *after])


def porpoise(period: float, amplitude: float, length: float = 3000.0):
    """Level east at Z0, the free points every ``period / 2`` alternately ``amplitude`` above and
    below it, tapered in and out over 20 points."""
    n = int(length / (period / 2))
    env = np.minimum(1.0, np.minimum(np.arange(n), n - 1 - np.arange(n)) / 20)
    x = 500.0 + np.arange(n) * period / 2
    z = Z0 + np.where(np.arange(n) % 2, 1.0, -1.0) * amplitude * env
    free = np.column_stack([x, np.zeros(n), z])
    goal = [float(x[-1]) + 500.0, 0.0, Z0]
    return hand_plan(_scenario([0, 0, Z0], goal, n, size=goal[0] + 1000.0), free)


def through_zones():
    """Straight along x, through a radar circle of 300 m at x = 1500 and across the edge of a
    no-fly zone of 500 m centred 300 m to the side at x = 3000 (200 m deep)."""
    sc = _scenario([0, 0, Z0], [LENGTH, 0, Z0], N_FREE)
    sc["radars"] = [{"x": 1500.0, "y": 0.0, "radius": 300.0}]
    sc["no_fly_zones"] = [{"x": 3000.0, "y": 300.0, "radius": 500.0}]
    return hand_plan(sc, _line())


def kink_km(angle_deg: float = 75.0, spacing_km: float = 0.04):
    """A km-unit path: a long leg, then a corner of ``angle_deg`` rounded by control points
    ``spacing_km`` apart, then a long leg; the path's samples crowd about the corner."""
    a, b = math.radians(135.0), math.radians(135.0 + angle_deg)
    start = np.array([6.0, 1.0])
    corner = start + 2.0 * np.array([math.cos(a), math.sin(a)])
    before = [corner - k * spacing_km * np.array([math.cos(a), math.sin(a)]) for k in (4, 3, 2, 1)]
    after = [corner + k * spacing_km * np.array([math.cos(b), math.sin(b)]) for k in (1, 2, 3, 4)]
    goal = corner + 1.84 * np.array([math.cos(b), math.sin(b)])
    sc = {
        "name": "kink_km",
        "unit": "km",
        "bounds": {"x": [-1.0, 8.0], "y": [-1.0, 8.0], "z": [0.0, 1.5]},
        "start": {"x": 6.0, "y": 1.0, "z": 0.3},
        "goal": {"x": float(goal[0]), "y": float(goal[1]), "z": 0.3},
        "terrain": {"type": "peaks", "cell": 0.02, "peaks": []},
        "uav": {"max_curvature": 20.0, "max_climb_deg": 30.0, "min_clearance": 0.01},
        "path": {"control_points": 9, "samples": 100},
    }
    free = [[float(p[0]), float(p[1]), 0.3] for p in [*before, corner, *after]]
    return hand_plan(sc, free)


def bulge(amplitude: float, half_width: float):
    """Along x, swerving gently ``amplitude`` to the north (a half sine over the 4 km), in a
    scenario whose bounds reach ``half_width`` either side of the x axis."""
    free = [[x, amplitude * math.sin(math.pi * x / LENGTH), z] for x, _, z in _line()]
    sc = _scenario([0, 0, Z0], [LENGTH, 0, Z0], N_FREE)
    sc["bounds"]["y"] = [-half_width, half_width]
    return hand_plan(sc, free)


def level():
    """Straight and level along x."""
    return hand_plan(_scenario([0, 0, Z0], [LENGTH, 0, Z0], N_FREE), _line())
