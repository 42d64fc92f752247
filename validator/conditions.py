"""The air the validator flies in: a steady wind and JSBSim's own turbulence model.

- Wind: ``wind_from_deg`` (true, the direction it blows from, as a METAR gives it) and
  ``wind_speed_ms``; written to JSBSim's ``atmosphere/wind-north-fps`` and
  ``atmosphere/wind-east-fps`` (the air mass's velocity), the same at every height.
- Turbulence: JSBSim's MIL-F-8785C model (``atmosphere/turb-type`` 3, "Milspec" Dryden).  Each
  level sets the wind at 20 ft (``windspeed_at_20ft_AGL-fps``: 15, 30, 45 kt, MIL-F-8785C's
  low-altitude figures) and the high-altitude intensity by the probability of exceedance
  (``severity``: JSBSim's index 3, 4, 6 for 1e-2, 1e-3, 1e-5, the standard's light,
  moderate and severe).  JSBSim's random generator is seeded (``simulation/randomseed``), so the
  same flight gives the same report.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from uavplan.planner.errors import UserError

FT = 0.3048
KT = 0.514444
TURBULENCE = {"none": None, "light": (15.0, 3), "moderate": (30.0, 4), "severe": (45.0, 6)}
MAX_WIND_MS = 40.0
RANDOM_SEED = 1


@dataclass(frozen=True)
class Conditions:
    wind_from_deg: float = 0.0
    wind_speed_ms: float = 0.0
    turbulence: str = "none"

    def __post_init__(self):
        if not math.isfinite(self.wind_from_deg) or not 0.0 <= self.wind_from_deg <= 360.0:
            raise UserError(f"wind: direction {self.wind_from_deg} is outside 0..360 degrees")
        if not math.isfinite(self.wind_speed_ms) or not 0.0 <= self.wind_speed_ms <= MAX_WIND_MS:
            raise UserError(f"wind: speed {self.wind_speed_ms} is outside 0..{MAX_WIND_MS:g} m/s")
        if self.turbulence not in TURBULENCE:
            raise UserError(
                f"turbulence: expected one of {', '.join(TURBULENCE)}, got {self.turbulence!r}"
            )

    @classmethod
    def parse(cls, wind: str | None, turbulence: str | None) -> Conditions:
        """From the CLI's ``--wind FROM_DEG/SPEED_MS`` and ``--turbulence LEVEL``."""
        from_deg, speed = 0.0, 0.0
        if wind:
            try:
                from_deg, speed = (float(p) for p in wind.split("/"))
            except ValueError:
                raise UserError(
                    f"wind: expected FROM_DEG/SPEED_MS, e.g. 270/10, got {wind!r}"
                ) from None
        return cls(from_deg, speed, turbulence or "none")

    @property
    def wind_vector_ms(self) -> tuple[float, float]:
        """The air mass's velocity (east, north), m/s: a wind from the north blows south."""
        a = math.radians(self.wind_from_deg)
        return -self.wind_speed_ms * math.sin(a), -self.wind_speed_ms * math.cos(a)

    def apply(self, fdm) -> None:
        """Set the air moving in a running JSBSim model, after its last ``run_ic`` (which
        would reset the wind to its initial conditions'); see
        :func:`validator.start.start_flight` for how the aircraft is put into it."""
        east, north = self.wind_vector_ms
        fdm["atmosphere/wind-north-fps"] = north / FT
        fdm["atmosphere/wind-east-fps"] = east / FT
        fdm["simulation/randomseed"] = RANDOM_SEED
        level = TURBULENCE[self.turbulence]
        if level is None:
            fdm["atmosphere/turb-type"] = 0
            return
        w20_kt, severity = level
        fdm["atmosphere/turb-type"] = 3
        fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = w20_kt * KT / FT
        fdm["atmosphere/turbulence/milspec/severity"] = severity

    def as_dict(self) -> dict:
        return asdict(self)


STILL_AIR = Conditions()
