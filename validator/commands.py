"""CLI handlers: ``uavplan validate`` and ``uavplan aircraft`` (docs/design.md section 5)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from uavplan.aircraft import load_profile
from uavplan.mission.geo import Origin
from uavplan.planner.errors import UserError
from uavplan.planner.plandoc import load_plan
from uavplan.validator.conditions import Conditions

DEFAULT_AIRCRAFT = "c172x"


def validate_command(args) -> int:
    """Fly PLAN.json and write the report; exit 0 when flyable, 1 when not."""
    from uavplan.validator import validate_plan

    plan = load_plan(args.plan)
    aircraft = args.aircraft or DEFAULT_AIRCRAFT
    load_profile(aircraft)  # an unknown name fails before any flying
    origin = Origin.parse(args.origin) if args.origin else None
    conditions = Conditions.parse(args.wind, args.turbulence)
    mission = getattr(args, "mission", None)
    if mission and origin is None:
        raise UserError("--mission: give the --origin the mission was exported at")
    with _progress_bar() as progress:
        report = validate_plan(plan, aircraft, origin, progress, conditions, mission)
    _write_json(report, args.out)
    print(_summary(report), file=sys.stderr)
    return 0 if report["flyable"] else 1


def aircraft_command(args) -> int:
    """Probe the aircraft's limits in JSBSim and print them."""
    from uavplan.validator.probe import probe_aircraft

    profile = load_profile(args.name)
    probed = probe_aircraft(args.name)
    if args.json:
        print(json.dumps({"name": profile["name"], "profile": profile, "probed": probed}, indent=2))
        return 0
    turn = probed["turn"]
    print(f"{profile['name']}: {profile.get('description', '')}")
    print(f"  model           {profile['jsbsim_model']} ({profile['model_source']})")
    print(
        f"  cruise          {profile['cruise_speed_mps']} m/s, bank limit "
        f"{profile['bank_limit_deg']} deg, airspeed band {profile['airspeed_min_mps']}-"
        f"{profile['airspeed_max_mps']} m/s"
    )
    print(
        f"  min turn radius {probed['min_turn_radius_m']} m at {turn['airspeed_mps']} m/s, "
        f"{turn['bank_deg']} deg bank; V^2/(g tan phi) = {turn['formula_radius_m']} m "
        f"({turn['formula_error_pct']:+.2f} %)"
    )
    print(
        f"  max climb       {probed['max_climb_deg']} deg (full throttle, "
        f"{probed['climb']['airspeed_mps']} m/s)"
    )
    print(
        f"  max dive        {probed['max_dive_deg']} deg (idle, "
        f"{probed['dive']['airspeed_mps']} m/s)"
    )
    print(f"  probed at {probed['altitude_m']} m above MSL with JSBSim {probed['jsbsim_version']}")
    stored = profile.get("probed") or {}
    for row in stored.get("envelope", []):
        print(
            f"  envelope {row['altitude_m']:>6.0f} m: R_min {row['min_turn_radius_m']} m, climb "
            f"{row['max_climb_deg']} deg ({row['climb_rate_fpm']} ft/min), dive "
            f"{row['max_dive_deg']} deg (stored; benchmarks/aircraft_probe.py re-flies it)"
        )
    if "book_climb" in stored:
        book = stored["book_climb"]
        print(
            f"  against the book: {book['rate_fpm']} ft/min at {book['airspeed_mps']} m/s, sea "
            f"level, the book {book['book_rate_fpm']} ft/min ({book['error_pct']:+.1f} %)"
        )
    return 0


def _write_json(doc: dict, out: str | None) -> None:
    text = json.dumps(doc, indent=1)
    if out is None:
        print(text)
        return
    try:
        Path(out).write_text(text + "\n")
    except OSError as err:
        raise UserError(f"--out: cannot write {out!r} ({err.strerror})") from None


def _summary(report: dict) -> str:
    verdict = "flyable" if report["flyable"] else "NOT flyable"
    if "mission" in report:
        verdict += f" (the mission, {report['mission']['waypoints']} waypoints)"
    kinds = sorted({v["limit"] for v in report["violations"]})
    e = report["errors"]
    if e is None:  # never flown
        why = report["violations"][0]["reason"]
        return f"{report['aircraft']}: {verdict} ({report['end']}: {why})"
    errors = f"cross-track max {e['cross_track_max_m']} m, altitude max {e['altitude_max_m']} m"
    if "plan_deviation" in report:
        off = report["plan_deviation"]
        errors = (
            f"off its legs {errors}; off the plan {off['cross_track_m']} m across, "
            f"{off['altitude_m']} m in height"
        )
    return (
        f"{report['aircraft']}: {verdict} ({report['end']}, "
        f"{report['duration_s']:.0f} s simulated; {errors})"
        + (f"; violations: {', '.join(kinds)}" if kinds else "")
    )


class _progress_bar:
    """tqdm on stderr in simulated seconds; silent when stderr is not a terminal."""

    def __enter__(self):
        from tqdm import tqdm

        self.bar = tqdm(total=0, unit="sim s", file=sys.stderr, disable=None, leave=False)
        return self

    def __call__(self, done: float, expected: float) -> None:
        self.bar.total = max(int(expected), int(done))
        self.bar.n = int(done)
        self.bar.refresh()

    def __exit__(self, *exc):
        self.bar.close()
        return False
