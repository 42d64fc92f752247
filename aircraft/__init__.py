"""Aircraft profiles: one JSON file per aircraft in this folder (``aircraft/<name>.json``).

A profile names its JSBSim model and where it comes from, and gives the figures the validator's
autopilot flies by: cruise airspeed, bank limit, airspeed band (``airspeed_min_mps``: below it
for a second is a stall; ``airspeed_max_mps``: the top of the band, halfway to which the
overspeed protection starts), ``stall_alpha_deg`` (the stall's angle of attack, with its
source), autopilot gains, the JSBSim time step and loop rates (``control_every`` and
``guidance_every`` JSBSim steps), the wingspan (the validator's tracking tolerance scales with
it and the turn radius: ``validator.report.tracking_tolerance``) and, for an electric aircraft,
``energy`` (battery capacity and drive efficiency, with its source).  ``probed`` holds the
limits measured by flight in JSBSim
(``uavplan aircraft NAME``); ``tests/validator/test_probe.py`` re-flies the probes and checks the
stored figures still hold.

Models written for this project live in a sub-folder named after the model
(``aircraft/aerosonde/aerosonde.xml``, engines in ``aircraft/aerosonde/Engines/``);
``model_source: "jsbsim"`` means the model ships with the ``jsbsim`` wheel.
"""

from __future__ import annotations

import json
from pathlib import Path

from uavplan.planner.errors import UserError

FOLDER = Path(__file__).resolve().parent

REQUIRED = (
    "name",
    "jsbsim_model",
    "model_source",
    "cruise_speed_mps",
    "bank_limit_deg",
    "airspeed_min_mps",
    "airspeed_max_mps",
    "gains",
)


def profile_names() -> list[str]:
    """Names of the shipped aircraft profiles, sorted."""
    return sorted(p.stem for p in FOLDER.glob("*.json"))


def load_profile(name: str) -> dict:
    """The profile ``aircraft/<name>.json`` as a dict; UserError for an unknown name."""
    names = profile_names()
    if name not in names:
        raise UserError(f"aircraft: unknown aircraft {name!r}; known: {', '.join(names)}")
    profile = json.loads((FOLDER / f"{name}.json").read_text())
    missing = [k for k in REQUIRED if k not in profile]
    if missing:
        raise UserError(f"aircraft: profile {name!r} lacks {', '.join(missing)}")
    return profile


def model_folder(profile: dict) -> Path | None:
    """Folder holding the profile's JSBSim model, or None for a model bundled with jsbsim."""
    return FOLDER if profile["model_source"] != "jsbsim" else None
