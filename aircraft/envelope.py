"""The aircraft's limits as a function of altitude: the probed envelope in its profile.

``profile["probed"]["envelope"]`` holds one row per probe altitude (metres above MSL, at least sea
level, 1500 m and 3000 m; see :mod:`validator.probe`): ``min_turn_radius_m``, ``max_climb_deg``,
``max_dive_deg`` and ``takeoff_pitch_deg`` (the pitch of a full-throttle climb at the takeoff speed,
which the exporter writes as the takeoff's minimum pitch). Between rows the limits are interpolated
linearly; beyond the highest row they are extrapolated along its last two rows (the climb falls with
the air's density, and a limit read as constant above the table would be optimistic), never below
zero climb; below the lowest row the lowest row holds. The extrapolation only ever makes a limit
more demanding (the Aerosonde's electric motor loses no power with height in its model, so its climb
improves over the table: above it, its highest row holds). A profile without an envelope falls back
to its single ``probed`` figures.
"""

from __future__ import annotations

import numpy as np

KEYS = ("min_turn_radius_m", "max_climb_deg", "max_dive_deg")
TAKEOFF_KEY = "takeoff_pitch_deg"  # in the envelope rows only (probed with envelope=True)


def envelope_rows(profile: dict) -> list[dict]:
    probed = profile.get("probed") or {}
    rows = probed.get("envelope")
    if rows:
        return sorted(rows, key=lambda r: r["altitude_m"])
    if all(k in probed for k in KEYS):
        return [{"altitude_m": probed.get("altitude_m", 0.0), **{k: probed[k] for k in KEYS}}]
    return []


def limits_at(profile: dict, altitude_msl_m) -> dict[str, np.ndarray | float]:
    """``{key: value}`` at ``altitude_msl_m`` (scalar or array) for the keys in :data:`KEYS`, and
    :data:`TAKEOFF_KEY` where every row has it (lower is the safe side, as for the climb)."""
    rows = envelope_rows(profile)
    if not rows:
        raise ValueError(f"aircraft {profile['name']!r} has no probed limits")
    alt = np.asarray(altitude_msl_m, dtype=float)
    heights = np.array([r["altitude_m"] for r in rows])
    out = {}
    for key in KEYS + ((TAKEOFF_KEY,) if all(TAKEOFF_KEY in r for r in rows) else ()):
        values = np.array([r[key] for r in rows], dtype=float)
        v = np.interp(alt, heights, values)
        if len(rows) >= 2:
            slope = (values[-1] - values[-2]) / (heights[-1] - heights[-2])
            beyond = values[-1] + slope * (alt - heights[-1])
            worse = np.maximum if key == "min_turn_radius_m" else np.minimum
            v = np.where(alt > heights[-1], worse(beyond, values[-1]), v)
        if key != "min_turn_radius_m":
            v = np.maximum(v, 0.0)
        out[key] = float(v) if v.ndim == 0 else v
    return out


def band_limits(profile: dict, low_msl_m: float, high_msl_m: float) -> dict[str, float]:
    """The most demanding limits over an altitude band: the largest turn radius and the
    smallest climb and dive angles found at its ends and at the probe rows inside it."""
    heights = [low_msl_m, high_msl_m] + [
        r["altitude_m"] for r in envelope_rows(profile) if low_msl_m < r["altitude_m"] < high_msl_m
    ]
    at = limits_at(profile, np.array(heights, dtype=float))
    return {
        "min_turn_radius_m": float(np.max(at["min_turn_radius_m"])),
        "max_climb_deg": float(np.min(at["max_climb_deg"])),
        "max_dive_deg": float(np.min(at["max_dive_deg"])),
    }
