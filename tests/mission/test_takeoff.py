"""The takeoff: its minimum pitch per aircraft and the launch headings whose climb-out is blocked,
on hand-made flat scenarios (the flight at that pitch is in tests/validator/test_probe.py)."""

from __future__ import annotations

import re

import numpy as np
import pytest
from uavplan.mission.geo import Origin
from uavplan.mission.takeoff import takeoff_pitch
from uavplan.mission.waypoints import MAV_CMD_NAV_TAKEOFF, build_mission
from uavplan.validator.synthetic import flat_scenario, hand_plan

ORIGIN = Origin(47.0, 8.0, 400.0)


def east_plan(zones=(), start_y=6000.0):
    """Due east at 150 m over flat ground from (2000, y) to (18000, y), 20 x 12 km."""
    sc = flat_scenario(20_000.0, [2000, start_y, 150], [18_000, start_y, 150], 6)
    sc["bounds"] = {"x": [0, 20_000], "y": [0, 12_000], "z": [0, 1200]}
    sc["uav"] = {"max_curvature": 0.0025, "max_climb_deg": 8, "min_clearance": 50}
    sc["no_fly_zones"] = list(zones)
    free = np.column_stack([np.linspace(4000, 16_000, 6), np.full(6, start_y), np.full(6, 150.0)])
    return hand_plan(sc, free)


def takeoff_note(mission) -> str | None:
    notes = [n for n in mission.notes if n.startswith("takeoff: ")]
    return notes[0] if notes else None


def _in_arcs(heading: float, arcs: str) -> bool:
    for lo, hi in re.findall(r"(\d+)-(\d+)", arcs):
        lo, hi = int(lo), int(hi)
        if (lo <= heading <= hi) if lo <= hi else (heading >= lo or heading <= hi):
            return True
    return False


@pytest.mark.parametrize(("aircraft", "pitch"), [("c172x", 9.0), ("aerosonde", 14.0), (None, 9.0)])
def test_the_takeoff_pitch_is_the_aircrafts_own(aircraft, pitch):
    mission = build_mission(east_plan(), ORIGIN, aircraft=aircraft)
    (item,) = [i for i in mission.items if i.command == MAV_CMD_NAV_TAKEOFF]
    assert item.params[0] == pitch == takeoff_pitch(aircraft, 400.0, 550.0)


def test_the_c172x_takeoff_pitch_falls_with_height():
    assert takeoff_pitch("c172x", 0.0, 100.0) == 9.0  # 9.83 probed at sea level
    assert takeoff_pitch("c172x", 2900.0, 3100.0) == 8.0  # 8.34 at 3000 m, less above


def test_a_zone_behind_the_start_blocks_the_headings_towards_it():
    plan = east_plan([{"x": 800.0, "y": 6000.0, "radius": 400.0}])
    note = takeoff_note(build_mission(plan, ORIGIN, aircraft="c172x"))
    assert note is not None and "into a no-fly zone" in note
    blocked = re.search(r"launched towards (\d+)-(\d+) degrees into a no-fly zone", note)
    lo, hi = int(blocked[1]), int(blocked[2])
    # the zone is due west (true 270 within the meridians' convergence, about 1 degree here) and
    # subtends +-19.5 degrees from the start, 1200 m off at radius 400 m: the 5-degree grid
    # blocks the headings within it
    assert 245 <= lo <= 255 and 285 <= hi <= 295
    assert re.search(r"launch towards \d+-\d+ degrees \(true\)$", note)


def test_a_start_clear_all_round_says_nothing_of_the_takeoff():
    assert takeoff_note(build_mission(east_plan(), ORIGIN, aircraft="c172x")) is None


def test_a_start_by_the_edge_of_the_bounds_blocks_the_headings_beyond_it():
    plan = east_plan(start_y=11_500.0)  # 500 m from the northern edge
    note = takeoff_note(build_mission(plan, ORIGIN, aircraft="c172x"))
    reach = float(re.search(r"height (\d+) m along", note)[1])  # 150 m / tan(5.7 degrees)
    assert 1450 < reach < 1550
    # a climb-out leaves the bounds within acos(500 / reach) = 70.5 degrees of north, and a
    # climb to the west turns back east through the north, 2 turn radii up: beyond them too
    blocked = re.search(r"launched towards ([\d\-, ]+) degrees beyond the bounds", note)[1]
    assert all(_in_arcs(h, blocked) for h in (295.0, 0.0, 65.0, 275.0))
    clear = re.search(r"launch towards ([\d\-, ]+) degrees \(true\)$", note)[1]
    assert _in_arcs(90.0, clear) and _in_arcs(180.0, clear)


def test_the_turn_after_the_climb_is_checked_as_the_autopilot_homes_on_the_first_waypoint():
    """ArduPlane ends the takeoff where the climb ends and flies to the first waypoint with no
    cross-track, turning at its bank limit: launched north, the c172x climbs 1.5 km clear of a
    zone 2.5 km north-east of the start, then turns east into it on the way to the goal."""
    plan = east_plan([{"x": 3500.0, "y": 8000.0, "radius": 300.0}])
    note = takeoff_note(build_mission(plan, ORIGIN, aircraft="c172x"))
    assert note is not None and "then turns straight for the first waypoint" in note
    blocked = re.search(r"launched towards ([\d\-, ]+) degrees into a no-fly zone", note)[1]
    assert _in_arcs(0.0, blocked) and not _in_arcs(180.0, blocked)
    clear = re.search(r"launch towards ([\d\-, ]+) degrees \(true\)$", note)[1]
    assert _in_arcs(180.0, clear) and _in_arcs(90.0, clear)
