"""The scenario suite: a deterministic generator, seed -> scenario (docs/design.md section 2).

``python benchmarks/suite/generate.py`` writes ``benchmarks/suite/scenarios/*.json`` (committed,
so the suite is fixed data) and checks every scenario: valid under the Scenario model, and
connected -- a 4-connected flood fill over the route stage's grid (no-fly zones and terrain above
the ceiling as walls) reaches the goal's cell from the start's.  ``--check`` only verifies that
the committed files are what the generator makes.  ``--offset 200 --out DIR`` draws a fresh set
of the same kinds from seeds 201, 202, ... into DIR, for ``suite_quality.py --dir DIR``.

The kinds (``KINDS``), each drawn afresh from its own seed:

- ``dir-D``: paper-like layouts (1000 x 600 x 0.5 km, 7 hills, 3 radars, 2 artillery, 2 no-fly
  zones between the ends) flown towards each of the eight compass directions D;
- ``wall``: a row of no-fly zones across the route with one narrow gap;
- ``defended``: a wall with a gap near the straight line, guarded by a radar and artillery,
  and a clear gap further off;
- ``line``: threats centred on the straight start-goal line;
- ``boxed``: the start ringed by threats on three sides;
- ``ceiling``: hills higher than the ceiling, which act as obstacles;
- ``max``: the model's maximum threat counts (``MAX_THREATS`` of each kind, small);
- ``dense``: many threats and zones, 20 control points, 150 samples;
- ``metres``: a 20 x 12 km valley in metres, with a low climb limit.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from scipy import ndimage
from uavplan.planner.routes import build_grid
from uavplan.planner.scenario import MAX_THREATS, Bounds, PeaksTerrain, Scenario
from uavplan.planner.terrain import TerrainMap

OUT = Path(__file__).parent / "scenarios"
HOLDOUT = Path(__file__).parent / "holdout"
HOLDOUT_OFFSET = 100  # the holdout set: the same kinds and counts, seeds 101, 102, ...
DIRECTIONS = ("E", "NE", "N", "NW", "W", "SW", "S", "SE")
UAV_KM = {"max_curvature": 1 / 30, "max_climb_deg": 30, "min_clearance": 0.02}


def suite(offset: int = 0) -> list[tuple[str, int]]:
    """(kind, seed) of every scenario, in a fixed order; ``offset`` is added to every seed."""
    names = [(f"dir-{d}", 1 + offset) for d in DIRECTIONS]
    for kind, seeds in (
        ("wall", 3),
        ("defended", 3),
        ("line", 2),
        ("boxed", 2),
        ("ceiling", 2),
        ("max", 1),
        ("dense", 1),
        ("metres", 2),
    ):
        names += [(kind, s + offset) for s in range(1, seeds + 1)]
    return names


def scenario_doc(kind: str, seed: int) -> dict:
    """The scenario of ``kind`` drawn from ``seed``; the same pair always gives the same doc."""
    rng = np.random.default_rng([seed, *kind.encode()])
    make = KINDS[kind.split("-")[0]]
    doc = make(rng, kind)
    doc["name"] = f"{kind}-{seed}"
    return doc


# -- building blocks -----------------------------------------------------------------------------
def _base(rng, heading_deg: float, length: float = 800.0) -> dict:
    """A 1000 x 600 km area with start and goal ``length`` apart (shortened to fit) along the
    heading, centred, 7 random hills; no threats yet."""
    w, h = 1000.0, 600.0
    u = np.array([math.cos(math.radians(heading_deg)), math.sin(math.radians(heading_deg))])
    room = min(
        (w / 2 - 50) / abs(u[0]) if abs(u[0]) > 1e-9 else np.inf,
        (h / 2 - 50) / abs(u[1]) if abs(u[1]) > 1e-9 else np.inf,
    )
    half = min(length / 2, room)
    c = np.array([w / 2, h / 2]) + rng.uniform(-30, 30, 2)
    s, g = c - half * u, c + half * u
    while True:  # hills drawn again while an end's ground is too high to clear under the ceiling
        doc = _area(rng, w, h, s, g)
        if _lift_ends(doc):
            return doc


def _area(rng, w: float, h: float, s: np.ndarray, g: np.ndarray) -> dict:
    peaks = [
        {
            "x": _r(rng.uniform(0, w)),
            "y": _r(rng.uniform(0, h)),
            "height": _r(rng.uniform(0.15, 0.35), 3),
            "sx": _r(rng.uniform(40, 90)),
            "sy": _r(rng.uniform(40, 100)),
        }
        for _ in range(7)
    ]
    return {
        "unit": "km",
        "bounds": {"x": [0, w], "y": [0, h], "z": [0, 0.5]},
        "start": {"x": _r(s[0]), "y": _r(s[1]), "z": 0.0},
        "goal": {"x": _r(g[0]), "y": _r(g[1]), "z": 0.0},
        "terrain": {"type": "peaks", "cell": 1.0, "peaks": peaks},
        "radars": [],
        "artillery": [],
        "no_fly_zones": [],
        "uav": dict(UAV_KM),
        "path": {"control_points": 13, "samples": 100},
    }


def _lift_ends(doc: dict, above: float = 0.13) -> bool:
    """Start and goal ``above`` over the terrain (capped below the ceiling); whether both
    still clear the terrain by the UAV's clearance after the cap."""
    area = SimpleNamespace(
        bounds=Bounds.model_validate(doc["bounds"]),
        terrain=PeaksTerrain.model_validate(doc["terrain"]),
    )
    terrain = TerrainMap.from_scenario(area)
    top = doc["bounds"]["z"][1]
    clear = True
    for end in ("start", "goal"):
        p = doc[end]
        ground = float(terrain.height(p["x"], p["y"]))
        p["z"] = _r(min(ground + above, top - 0.01 * top), 4)
        clear = clear and p["z"] >= ground + doc["uav"]["min_clearance"]
    return clear


def _ends(doc) -> tuple[np.ndarray, np.ndarray]:
    s, g = doc["start"], doc["goal"]
    return np.array([s["x"], s["y"]]), np.array([g["x"], g["y"]])


def _between(rng, doc, n: int, spread: float = 0.6) -> np.ndarray:
    """``n`` points between start and goal: along the line at 15-85 %, off it by up to
    ``spread`` of half its length."""
    s, g = _ends(doc)
    d = g - s
    normal = np.array([-d[1], d[0]]) / np.hypot(*d)
    t = rng.uniform(0.15, 0.85, n)
    off = rng.uniform(-spread, spread, n) * np.hypot(*d) / 2
    return s + t[:, None] * d + off[:, None] * normal


def _circle(p, radius, weight=None) -> dict:
    c = {"x": _r(p[0]), "y": _r(p[1]), "radius": _r(radius)}
    if weight is not None:
        c["weight"] = weight
    return c


def _clear_of_ends(doc, p, radius, gap=20.0) -> bool:
    s, g = _ends(doc)
    return min(np.hypot(*(p - s)), np.hypot(*(p - g))) > radius + gap


def _add(rng, doc, key, n, radii, weight=None, spread=0.6, tries=200):
    added = 0
    for _ in range(tries):
        if added == n:
            break
        p = _between(rng, doc, 1, spread)[0]
        r = rng.uniform(*radii)
        if _clear_of_ends(doc, p, r) and _inside(doc, p):
            w = None if key == "no_fly_zones" else (1.0 if weight is None else weight)
            doc[key].append(_circle(p, r, w))
            added += 1


def _inside(doc, p) -> bool:
    b = doc["bounds"]
    return b["x"][0] <= p[0] <= b["x"][1] and b["y"][0] <= p[1] <= b["y"][1]


def _wall(rng, doc, gaps: list[float], zone_r: float, gap_width: float) -> list[np.ndarray]:
    """A line of no-fly zones across the route at 40-60 % of it, open at each offset in
    ``gaps`` (along the wall, from the straight line); returns the gaps' centres."""
    s, g = _ends(doc)
    d = g - s
    u = d / np.hypot(*d)
    normal = np.array([-u[1], u[0]])
    centre = s + rng.uniform(0.4, 0.6) * d
    b = doc["bounds"]
    span = 2 * np.hypot(b["x"][1] - b["x"][0], b["y"][1] - b["y"][0])
    pitch = 1.6 * zone_r
    offsets = np.arange(-span / 2, span / 2, pitch)
    keep = np.ones(len(offsets), bool)
    for gap in gaps:
        keep &= np.abs(offsets - gap) > (gap_width / 2 + zone_r)
    for o in offsets[keep]:
        p = centre + o * normal
        near = _within(doc, p, zone_r)
        if near:
            doc["no_fly_zones"].append(_circle(p, zone_r))
    return [centre + gap * normal for gap in gaps]


def _within(doc, p, r) -> bool:
    b = doc["bounds"]
    return (
        b["x"][0] - r < p[0] < b["x"][1] + r
        and b["y"][0] - r < p[1] < b["y"][1] + r
        and _clear_of_ends(doc, p, r)
    )


def _r(v, digits=2) -> float:
    return round(float(v), digits)


# -- the kinds ------------------------------------------------------------------------------------
def _direction(rng, kind):
    heading = 45.0 * DIRECTIONS.index(kind.split("-")[1])
    doc = _base(rng, heading + rng.uniform(-8, 8))
    _add(rng, doc, "radars", 3, (70, 100))
    _add(rng, doc, "artillery", 2, (70, 100))
    _add(rng, doc, "no_fly_zones", 2, (50, 100))
    return doc


def _wall_kind(rng, kind):
    doc = _base(rng, rng.uniform(0, 360))
    _wall(rng, doc, [rng.uniform(-150, 150)], rng.uniform(35, 50), rng.uniform(25, 40))
    _add(rng, doc, "radars", 2, (50, 80))
    return doc


def _defended(rng, kind):
    doc = _base(rng, rng.uniform(0, 360))
    side = rng.choice([-1, 1])
    near, far = side * rng.uniform(0, 40), -side * rng.uniform(180, 240)
    gaps = _wall(rng, doc, [near, far], rng.uniform(35, 45), 40)
    s, g = _ends(doc)
    u = (g - s) / np.hypot(*(g - s))
    doc["radars"].append(_circle(gaps[0] - 60 * u, 70, 1.0))
    doc["artillery"].append(_circle(gaps[0] + 60 * u, 70, 1.0))
    return doc


def _line(rng, kind):
    doc = _base(rng, rng.uniform(0, 360))
    s, g = _ends(doc)
    for k, t in enumerate(np.sort(rng.uniform(0.2, 0.8, 4))):
        key = ("radars", "artillery")[k % 2]
        doc[key].append(_circle(s + t * (g - s), rng.uniform(60, 90), 1.0))
    _add(rng, doc, "no_fly_zones", 1, (40, 70))
    return doc


def _boxed(rng, kind):
    doc = _base(rng, rng.uniform(0, 360))
    s, g = _ends(doc)
    u = (g - s) / np.hypot(*(g - s))
    normal = np.array([-u[1], u[0]])
    open_side = rng.integers(4)  # 0 ahead, 1 left, 2 behind, 3 right
    dirs = [u, normal, -u, -normal]
    for k, d in enumerate(dirs):
        if k == open_side:
            continue
        key = ("radars", "artillery")[k % 2]
        doc[key].append(_circle(s + 110 * d, rng.uniform(75, 90), 1.0))
    _add(rng, doc, "radars", 1, (60, 80), spread=0.4)
    return doc


def _ceiling(rng, kind):
    doc = _base(rng, rng.uniform(0, 360))
    for p in _between(rng, doc, 4, spread=0.5):
        doc["terrain"]["peaks"].append(
            {
                "x": _r(p[0]),
                "y": _r(p[1]),
                "height": _r(rng.uniform(0.6, 0.9), 3),
                "sx": _r(rng.uniform(30, 60)),
                "sy": _r(rng.uniform(30, 60)),
            }
        )
    _lift_ends(doc)
    _add(rng, doc, "radars", 2, (60, 90))
    return doc


def _max(rng, kind):
    doc = _base(rng, rng.uniform(0, 360))
    for key in ("radars", "artillery", "no_fly_zones"):
        _add(rng, doc, key, MAX_THREATS, (4, 12), spread=1.0, tries=20 * MAX_THREATS)
    return doc


def _dense(rng, kind):
    doc = _base(rng, rng.uniform(0, 360))
    _add(rng, doc, "radars", 12, (30, 60), spread=0.8)
    _add(rng, doc, "artillery", 12, (30, 60), spread=0.8)
    _add(rng, doc, "no_fly_zones", 10, (20, 45), spread=0.8)
    doc["path"] = {"control_points": 20, "samples": 150}
    return doc


def _metres(rng, kind):
    w, h = 20000.0, 12000.0
    heading = rng.uniform(0, 360)
    km = _base(rng, heading)  # the layout in km on 1000 x 600, scaled by 20
    scale = 20.0
    doc = {
        "unit": "m",
        "bounds": {"x": [0, w], "y": [0, h], "z": [0, 1200]},
        "start": {"x": km["start"]["x"] * scale, "y": km["start"]["y"] * scale, "z": 0},
        "goal": {"x": km["goal"]["x"] * scale, "y": km["goal"]["y"] * scale, "z": 0},
        "terrain": {
            "type": "peaks",
            "cell": 100,
            "peaks": [
                {
                    "x": p["x"] * scale,
                    "y": p["y"] * scale,
                    "height": _r(p["height"] * 1600),
                    "sx": p["sx"] * scale,
                    "sy": p["sy"] * scale,
                }
                for p in km["terrain"]["peaks"]
            ],
        },
        "radars": [],
        "artillery": [],
        "no_fly_zones": [],
        "uav": {"max_curvature": 0.0025, "max_climb_deg": 8, "min_clearance": 50},
        "path": {"control_points": 10, "samples": 100},
    }
    _lift_ends(doc, above=150)
    _add(rng, doc, "radars", 2, (1500, 2200))
    _add(rng, doc, "artillery", 2, (1500, 2200))
    _add(rng, doc, "no_fly_zones", 2, (1000, 1600))
    return doc


KINDS = {
    "dir": _direction,
    "wall": _wall_kind,
    "defended": _defended,
    "line": _line,
    "boxed": _boxed,
    "ceiling": _ceiling,
    "max": _max,
    "dense": _dense,
    "metres": _metres,
}


# -- checks and files ------------------------------------------------------------------------------
def connected(scenario: Scenario) -> bool:
    """A 4-connected flood fill of the open cells reaches the goal's cell from the start's."""
    grid = build_grid(scenario)
    labels, _ = ndimage.label(~grid.wall)
    a = labels[grid.index(scenario.start.x, scenario.start.y)]
    return a > 0 and a == labels[grid.index(scenario.goal.x, scenario.goal.y)]


def load_suite() -> list[Scenario]:
    """The committed suite, in ``suite()`` order."""
    return [Scenario.model_validate_json((OUT / f"{k}-{s}.json").read_text()) for k, s in suite()]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed files")
    ap.add_argument(
        "--holdout",
        action="store_true",
        help=f"the holdout set (seeds + {HOLDOUT_OFFSET}) in {HOLDOUT.name}/ instead",
    )
    ap.add_argument(
        "--offset",
        type=int,
        help="a fresh set: seeds + OFFSET, written to --out (for a check on scenarios that no "
        "choice has seen; 0 and 100 are the suite and the holdout)",
    )
    ap.add_argument("--out", type=Path, help="folder of the --offset set")
    args = ap.parse_args(argv)
    if (args.offset is None) != (args.out is None):
        ap.error("--offset and --out go together")
    if args.offset is not None:
        out, offset = args.out, args.offset
    else:
        out, offset = (HOLDOUT, HOLDOUT_OFFSET) if args.holdout else (OUT, 0)
    out.mkdir(parents=True, exist_ok=True)
    bad = 0
    for kind, seed in suite(offset):
        doc = scenario_doc(kind, seed)
        scenario = Scenario.model_validate(doc)  # valid, or this raises naming the field
        ok = connected(scenario)
        path = out / f"{doc['name']}.json"
        text = json.dumps(doc, indent=1) + "\n"
        same = path.exists() and path.read_text() == text
        if not args.check:
            path.write_text(text)
        counts = [len(doc[k]) for k in ("radars", "artillery", "no_fly_zones")]
        print(
            f"{doc['name']:14s} connected={ok} threats/zones={counts}"
            + ("" if not args.check else f" same={same}")
        )
        bad += (not ok) + (args.check and not same)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
