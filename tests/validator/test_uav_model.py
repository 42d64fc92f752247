"""The Aerosonde-class model trims at cruise and flies steady turns and climbs."""

import math

import pytest
from uavplan.aircraft import load_profile
from uavplan.mission.geo import DEFAULT_ORIGIN
from uavplan.validator.probe import probe_path_angle, probe_turn
from uavplan.validator.start import start_flight


def test_trims_level_at_cruise():
    profile = load_profile("aerosonde")
    sim, ap = start_flight(profile, DEFAULT_ORIGIN, 0.0, 0.0, 300.0, 0.0)
    every = profile["control_every"]
    for _ in range(int(30 / (sim.dt * every))):
        ap.step(sim)
        sim.run(every)
    st = sim.state()
    assert st.airspeed == pytest.approx(profile["cruise_speed_mps"], abs=0.3)
    assert abs(st.z - 300.0) < 3.0
    assert abs(math.degrees(st.gamma)) < 0.3
    assert 0.05 < ap.throttle < 0.95  # trimmed, not saturated


@pytest.mark.parametrize("name", ["aerosonde", "c172x"])
def test_bank_limited_turn_matches_formula(name):
    profile = load_profile(name)
    turn = probe_turn(profile)
    assert turn["bank_deg"] == pytest.approx(profile["bank_limit_deg"], abs=0.5)
    assert abs(turn["formula_error_pct"]) < 5.0
    assert turn["altitude_spread_m"] < 15.0


def test_steady_climb_and_glide():
    profile = load_profile("aerosonde")
    climb = probe_path_angle(profile, throttle=1.0, speed=profile["cruise_speed_mps"])
    glide = probe_path_angle(profile, throttle=0.0, speed=profile["cruise_speed_mps"])
    assert 3.0 < climb["gamma_deg"] < 15.0
    assert -10.0 < glide["gamma_deg"] < -2.0
    for steady in (climb, glide):
        assert steady["airspeed_mps"] == pytest.approx(profile["cruise_speed_mps"], abs=0.5)
        assert steady["airspeed_spread_mps"] < 1.0
