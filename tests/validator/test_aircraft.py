import pytest
from uavplan.aircraft import REQUIRED, load_profile, model_folder, profile_names
from uavplan.planner.errors import UserError


def test_shipped_profiles():
    assert {"c172x", "aerosonde"} <= set(profile_names())
    for name in profile_names():
        profile = load_profile(name)
        assert all(k in profile for k in REQUIRED)
        assert (
            profile["airspeed_min_mps"] < profile["cruise_speed_mps"] < profile["airspeed_max_mps"]
        )
        assert 0 < profile["bank_limit_deg"] < 60
        assert profile["probed"]["min_turn_radius_m"] > 0


def test_unknown_aircraft_names_it_and_lists_known():
    with pytest.raises(UserError) as err:
        load_profile("concorde")
    assert (
        "concorde" in str(err.value) and "c172x" in str(err.value) and "aerosonde" in str(err.value)
    )


def test_uav_model_is_ours_and_cites_its_source():
    profile = load_profile("aerosonde")
    xml = (model_folder(profile) / "aerosonde" / "aerosonde.xml").read_text()
    assert "Beard" in xml and "McLain" in xml
    assert model_folder(load_profile("c172x")) is None  # bundled with jsbsim
