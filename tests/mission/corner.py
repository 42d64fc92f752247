"""A hand-laid plan hugging a no-fly zone round a 90-degree corner, for the Aerosonde (R_min
about 90 m, 25 m/s): straight east, a quarter circle of radius 200 m left about the zone's
centre, straight north; the zone's edge 1.5 m inside the spline's closest approach."""

from functools import cache

import numpy as np
from uavplan.mission.waypoints import MAV_CMD_NAV_WAYPOINT, MissionItem, spline_points_m
from uavplan.validator.synthetic import flat_scenario, hand_plan

Z0 = 300.0
TURN_RADIUS = 200.0
CENTRE = np.array([800.0, 200.0])
GAP = 1.5


def _scenario(n: int, kind: str = "no_fly_zones", circles=()) -> dict:
    sc = flat_scenario(1400.0, [0, 0, Z0], [1000.0, 1000.0, Z0], n)
    sc["bounds"] = {"x": [-200.0, 1400.0], "y": [-400.0, 1200.0], "z": [0.0, 1000.0]}
    sc["terrain"] = {"type": "peaks", "cell": 10.0, "peaks": []}
    sc[kind] = list(circles)
    return sc


@cache
def corner_plan(kind: str = "no_fly_zones"):
    th = np.radians(np.linspace(-90, 0, 7))
    arc = CENTRE + TURN_RADIUS * np.column_stack([np.cos(th), np.sin(th)])
    east = np.column_stack([np.linspace(150, 650, 4), np.zeros(4)])
    north = np.column_stack([np.full(4, 1000.0), np.linspace(350, 850, 4)])
    free = np.vstack([east, arc, north])
    free = np.column_stack([free, np.full(len(free), Z0)])
    spline = spline_points_m(hand_plan(_scenario(len(free)), free), 1.0)
    closest = float(np.hypot(*(spline[:, :2] - CENTRE).T).min())
    circle = {"x": float(CENTRE[0]), "y": float(CENTRE[1]), "radius": closest - GAP}
    if kind != "no_fly_zones":
        circle["weight"] = 1.0
    plan = hand_plan(_scenario(len(free), kind, [circle]), free)
    assert plan.feasible
    return plan


def with_fixed_radius(items, radius: float) -> list[MissionItem]:
    """The same mission with every waypoint's acceptance radius (param2) set to ``radius``: the
    exporter's output before the radii were fitted per waypoint."""
    return [
        MissionItem(it.command, it.frame, it.lat, it.lon, it.alt, (0.0, radius, 0.0, 0.0))
        if it.command == MAV_CMD_NAV_WAYPOINT and k > 0
        else it
        for k, it in enumerate(items)
    ]


# A 70-degree corner laid by hand (a 130 m spline arc) with a 10 m zone inside it, 10.7 m off the
# spline; ``outside`` adds a 200 m zone outside the turn, its edge about 29 m beyond the spline.
SHARP_FREE = [
    [150.0, 0.0],
    [315.0, 0.0],
    [480.0, 0.0],
    [645.0, 0.0],
    [810.0, 0.0],
    [870.0, 0.0],
    [935.0, 17.416697508022978],
    [982.5833024919771, 65.00000000000001],
    [1000.0, 130.0],
    [1000.0, 190.0],
    [1000.0, 355.0],
    [1000.0, 520.0],
    [1000.0, 685.0],
    [1000.0, 850.0],
]
INSIDE_ZONE = {"x": 930.69, "y": 41.89, "radius": 10.0}
OUTSIDE_ZONE = {"x": 1208.800620498003, "y": 27.288697567000725, "radius": 200.0}


@cache
def sharp_corner_plan(outside: bool = False):
    free = np.column_stack([np.array(SHARP_FREE), np.full(len(SHARP_FREE), Z0)])
    zones = [INSIDE_ZONE, OUTSIDE_ZONE] if outside else [INSIDE_ZONE]
    plan = hand_plan(_scenario(len(free), circles=zones), free)
    assert plan.feasible
    return plan
