"""The limits stored in the profiles are what the aircraft still flies, and planning uses them."""

import pytest
from uavplan.aircraft import load_profile, profile_names
from uavplan.aircraft.envelope import band_limits, limits_at
from uavplan.planner.errors import UserError
from uavplan.validator import CLIMB_MARGIN, TURN_RADIUS_MARGIN, planning_limits
from uavplan.validator.probe import envelope_row, probe_aircraft


@pytest.mark.parametrize("name", profile_names())
def test_stored_probes_still_hold(name):
    stored = load_profile(name)["probed"]
    fresh = probe_aircraft(name)
    assert fresh["min_turn_radius_m"] == pytest.approx(stored["min_turn_radius_m"], rel=0.02)
    assert fresh["max_climb_deg"] == pytest.approx(stored["max_climb_deg"], abs=0.2)
    assert fresh["max_dive_deg"] == pytest.approx(stored["max_dive_deg"], abs=0.2)


def test_planning_limits_apply_the_margins():
    probed = load_profile("aerosonde")["probed"]
    metres = planning_limits("aerosonde", "m")
    km = planning_limits("aerosonde", "km")
    radius = probed["min_turn_radius_m"] * TURN_RADIUS_MARGIN
    assert metres["max_curvature"] == pytest.approx(1 / radius)
    assert km["max_curvature"] == pytest.approx(1000 / radius)
    climb = CLIMB_MARGIN * min(probed["max_climb_deg"], probed["max_dive_deg"])
    assert metres["max_climb_deg"] == pytest.approx(climb, abs=1e-3)
    assert metres["max_climb_deg"] < probed["max_climb_deg"]


def test_planning_limits_bad_input():
    with pytest.raises(UserError, match="aircraft"):
        planning_limits("nope", "m")
    with pytest.raises(UserError, match="unit"):
        planning_limits("c172x", "ft")


@pytest.mark.parametrize("name", profile_names())
def test_stored_envelope_still_holds_at_3000_m(name):
    profile = load_profile(name)
    (stored,) = [r for r in profile["probed"]["envelope"] if r["altitude_m"] == 3000.0]
    fresh = envelope_row(profile, 3000.0)
    assert fresh["max_climb_deg"] == pytest.approx(stored["max_climb_deg"], abs=0.2)
    assert fresh["max_dive_deg"] == pytest.approx(stored["max_dive_deg"], abs=0.2)


def test_envelope_interpolates_and_extrapolates_only_towards_worse():
    c172x = load_profile("c172x")
    rows = {r["altitude_m"]: r for r in c172x["probed"]["envelope"]}
    mid = limits_at(c172x, 750.0)["max_climb_deg"]
    assert mid == pytest.approx((rows[0.0]["max_climb_deg"] + rows[1500.0]["max_climb_deg"]) / 2)
    slope = (rows[3000.0]["max_climb_deg"] - rows[1500.0]["max_climb_deg"]) / 1500
    assert limits_at(c172x, 4000.0)["max_climb_deg"] == pytest.approx(
        rows[3000.0]["max_climb_deg"] + 1000 * slope
    )
    aerosonde = load_profile("aerosonde")
    top = max(aerosonde["probed"]["envelope"], key=lambda r: r["altitude_m"])
    assert limits_at(aerosonde, 4500.0)["max_climb_deg"] <= top["max_climb_deg"]


def test_planning_takes_the_limits_at_the_altitude_band():
    band = band_limits(load_profile("c172x"), 0.0, 3000.0)
    assert band["max_climb_deg"] == pytest.approx(3.4, abs=0.3)  # the 3000 m row
    high = planning_limits("c172x", "m", (0.0, 3000.0))
    low = planning_limits("c172x", "m", (0.0, 500.0))
    assert high["max_climb_deg"] == pytest.approx(CLIMB_MARGIN * band["max_climb_deg"], abs=1e-3)
    assert high["max_climb_deg"] < low["max_climb_deg"]


def test_c172x_climb_against_the_book():
    """The c172x climbs about a third faster than the C172P's book at sea level (see
    validator/README.md); the stored figure is what the model flies."""
    book = load_profile("c172x")["probed"]["book_climb"]
    assert book["book_rate_fpm"] == 715
    assert book["error_pct"] == pytest.approx(100 * (book["rate_fpm"] / 715 - 1), abs=0.2)


def _speed_holding_pitch(profile: dict, pitch_deg: float, seconds: float = 120.0) -> tuple:
    """Full throttle, wings level, the pitch attitude held at ``pitch_deg`` (as ArduPlane holds
    its takeoff's minimum pitch): the mean airspeed and climb angle over the last 20 s."""
    import math

    import numpy as np
    from uavplan.mission.geo import DEFAULT_ORIGIN
    from uavplan.validator.probe import _fly
    from uavplan.validator.start import start_flight

    sim, ap = start_flight(profile, DEFAULT_ORIGIN, 0.0, 0.0, 100.0, 0.0)
    ap.throttle_override, ap.bank_cmd = 1.0, 0.0
    samples = []

    def hold(st):
        ap.gamma_cmd = math.radians(pitch_deg) - st.alpha  # theta_cmd = gamma_cmd + alpha
        samples.append((st.t, st.airspeed, math.asin(st.vz / max(st.airspeed, 1.0))))

    _fly(sim, ap, seconds, hold)
    t, speed, gamma = np.array(samples).T
    last = t > t[-1] - 20.0
    return float(speed[last].mean()), math.degrees(float(gamma[last].mean()))


@pytest.mark.parametrize("name", profile_names())
def test_the_exported_takeoff_pitch_keeps_the_climb_out_above_the_stall(name):
    from uavplan.mission.takeoff import takeoff_pitch
    from uavplan.validator.probe import TAKEOFF_SPEED_FACTOR

    profile = load_profile(name)
    pitch = takeoff_pitch(name, 0.0, 150.0)
    speed, gamma = _speed_holding_pitch(profile, pitch)
    assert speed >= TAKEOFF_SPEED_FACTOR * profile["airspeed_min_mps"] - 0.5
    assert gamma > 3.0  # and it climbs


def test_the_c172x_held_at_the_old_15_degrees_falls_below_its_stall_limit():
    profile = load_profile("c172x")
    speed, _ = _speed_holding_pitch(profile, 15.0)
    assert speed < profile["airspeed_min_mps"]
