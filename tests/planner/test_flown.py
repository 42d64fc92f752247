"""The flown spline checked densely (planner.flown): what the samples miss between them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from uavplan.mission.mavlink import export_with_mission
from uavplan.mission.waypoints import ExportRefused
from uavplan.planner.errors import UserError
from uavplan.planner.flown import breaches, flown_check, max_deviation
from uavplan.planner.path import SplineBasis
from uavplan.planner.plandoc import flown_feasible, parse_plan, summary
from uavplan.planner.problem import TERMS, PathProblem
from uavplan.planner.scenario import load_scenario, parse_scenario

from tests.mission.test_waypoints import ORIGIN, _cli, hand_laid_plan, paper_plan

RED_12 = Path(__file__).parent / "fixtures" / "red-12.json"
# The best path gbso-cr seed 1 found for red-12 in 20 000 FEs (routes init) when the tester
# reported it: control points, start and goal included.
RED_12_CTRL = [
    [280.0, 20.0, 0.2],
    [281.60474443898164, 58.25514017276491, 0.31713414777515336],
    [221.99179799146475, 11.209800033481663, 0.34694694747934135],
    [198.93377401568182, 40.97220024154994, 0.2597597279616251],
    [136.72050487600495, 34.72046118221685, 0.02043533292345482],
    [99.13904289753143, 93.15678579825367, 0.5855156626060791],
    [71.98075702275797, 119.26366875817882, 0.7621921506426499],
    [59.1413705253819, 136.69213687525735, 0.4541971033144335],
    [2.445112190567418, 197.67790061023507, 0.29315357496825695],
    [20.0, 180.0, 0.25],
]


def bezier_scenario(samples=4, zone=(50.0, 83.0, 10.0), block=None) -> dict:
    """Flat ground at 0; the path (0,0) -> (100,0) on the Bezier arch of control polygon
    (0,0), (0,100), (100,100), (100,0) at z 0.5: x = 300u^2 - 200u^3, y = 300u(1-u), its top
    (50, 75) at u = 1/2.  With 4 samples (u = 0, 1/3, 2/3, 1) the middle leg runs at
    y = 200/3, so the arch strays 75 - 200/3 = 25/3 from it; the zone centred 8 above the top
    with radius 10 is 16.3 from that leg, and the arch enters it by 10 - 8 = 2.  The samples are
    even in the parameter (``path.spacing: "parameter"``), where these figures are worked out."""
    heights = np.zeros((120, 120))
    if block is not None:
        (i0, i1), (j0, j1), h = block
        heights[j0:j1, i0:i1] = h
    zones = [] if zone is None else [dict(zip(("x", "y", "radius"), zone, strict=True))]
    return {
        "name": "arch",
        "unit": "km",
        "bounds": {"x": [-10, 110], "y": [-10, 110], "z": [0, 1]},
        "start": {"x": 0, "y": 0, "z": 0.5},
        "goal": {"x": 100, "y": 0, "z": 0.5},
        "terrain": {"type": "grid", "origin": [-10, -10], "cell": 1.0, "heights": heights.tolist()},
        "radars": [],
        "artillery": [],
        "no_fly_zones": zones,
        "uav": {"max_curvature": 1.0, "max_climb_deg": 30, "min_clearance": 0.03},
        "path": {"control_points": 2, "samples": samples, "spacing": "parameter"},
    }


ARCH_FREE = [[0.0, 100.0, 0.5], [100.0, 100.0, 0.5]]


def arch(samples=4, **kw):
    scenario = parse_scenario(bezier_scenario(samples, **kw))
    return hand_laid_plan(scenario, ARCH_FREE)


def test_the_arch_clips_a_zone_its_samples_clear():
    plan = arch()
    assert plan.feasible and plan.constraints.no_fly == 0
    check = plan.flown_check
    assert check.no_fly == pytest.approx(2.0, abs=1e-9)
    assert check.no_fly_at[:2] == pytest.approx((50.0, 75.0), abs=1e-9)
    assert check.no_fly_zone == 0
    assert check.max_deviation == pytest.approx(25 / 3, abs=1e-9)
    assert check.terrain == 0 and check.terrain_at is None
    # legs of at most one cell (arch speed <= 300 per unit u) and >= 10x the samples
    assert check.samples == 301
    doc = plan.model_dump(mode="json")
    assert not flown_feasible(doc)
    assert "; WARNING: the flown spline enters no_fly_zones[0] by 2 km at (50, 75)" in summary(doc)
    assert summary(doc).endswith("between samples (raise path.samples)")


def test_the_arch_passes_below_a_block_its_samples_clear():
    """Cells x 49..51, y 74..76 raised to 0.49: under the arch's top (z 0.5, clearance 0.03)
    the flown path is 0.02 below clearance; the sampled legs (y <= 200/3) never cross them."""
    plan = arch(zone=None, block=((59, 61), (84, 86), 0.49))
    assert plan.feasible and plan.constraints.terrain == 0
    assert plan.flown_check.terrain == pytest.approx(0.02, abs=1e-9)
    x, y, _ = plan.flown_check.terrain_at
    assert 49 <= x <= 51 and 74 <= y <= 76
    assert plan.flown_check.no_fly == 0
    (broken,) = breaches(plan.flown_check.model_dump(), 1000.0, "km")
    assert broken.startswith("passes 0.02 km below the terrain clearance at (")


def test_the_arch_well_sampled_sees_the_zone_itself_and_agrees():
    """201 samples: the model's own legs now enter the zone (u = 1/2 is a sample, 2 deep),
    and the dense check agrees within the sagitta of a dense leg (u = 1/2 is not on its grid
    of 2010 points)."""
    plan = arch(samples=201)
    assert not plan.feasible and plan.constraints.no_fly > 0
    assert 2.0 - 1e-4 < plan.flown_check.no_fly <= 2.0
    assert plan.flown_check.max_deviation < 0.01
    assert plan.flown_check.samples == 2010


def test_the_arch_bends_tighter_at_its_top_than_its_samples_say():
    """The arch's curvature |r' x r''| / |r'|^3 peaks at its top, u = 1/2: r' = (150, 0),
    r'' = (0, -600), so 90 000 / 150^3 = 1/37.5 per km; at the samples u = 1/3, 2/3 it is
    100 000 / (500/3)^3 = 0.0216 and at the ends 0.0067.  A limit of 0.025 (a 40 km radius) holds
    at every sample and is broken by 1/(37.5 * 0.025) - 1 = 6.67 % at the top: the dense check
    says so, and so does the model, which reads each span's highest curvature (the arch is one
    span): 1/37.5 - 0.025 over the middle leg, at the top."""
    doc = bezier_scenario(zone=None)
    doc["uav"]["max_curvature"] = 0.025
    plan = hand_laid_plan(parse_scenario(doc), ARCH_FREE)
    assert plan.flown_check.curvature == pytest.approx(1 / (37.5 * 0.025) - 1, abs=1e-9)
    assert plan.flown_check.curvature_at == pytest.approx([50.0, 75.0, 0.5], abs=1e-9)
    assert not plan.feasible
    assert plan.constraints.curvature == pytest.approx(1 / 37.5 - 0.025, rel=1e-9)
    (v,) = plan.violations
    assert (v.constraint, v.i_start, v.i_end) == ("curvature", 1, 2)
    assert (v.x, v.y, v.z) == pytest.approx((50.0, 75.0, 0.5), abs=1e-9)
    doc = plan.model_dump(mode="json")
    assert not flown_feasible(doc)
    assert "INFEASIBLE (violation 0.001667: curvature 0.001667)" in summary(doc)
    assert "bends 6.67 % tighter than uav.max_curvature allows at (50, 75)" in summary(doc)


def test_a_hump_climbs_steeper_at_its_foot_than_its_first_leg():
    """x = 100 u, z = 0.5 + 0.9 u (1 - u) (control heights 0.5, 0.8, 0.8, 0.5): the tangent at
    the start climbs atan(0.9 / 100) = 0.516 degrees, the first sampled leg (to u = 1/3, 0.2 km
    up over 33.3 km) atan(0.006) = 0.344.  A limit of 0.4 degrees holds on the legs and is
    broken by 0.116 at the foot (more than the 0.1 degree slack): the dense check says so, and
    so does the model, which reads each span's steepest tangent (the hump is one span; the
    foot and the descent at its end are as steep, the search keeps the first)."""
    doc = bezier_scenario(zone=None)
    doc["goal"] = {"x": 100, "y": 0, "z": 0.5}
    doc["uav"]["max_climb_deg"] = 0.4
    free = [[100 / 3, 0.0, 0.8], [200 / 3, 0.0, 0.8]]
    plan = hand_laid_plan(parse_scenario(doc), free)
    foot = np.degrees(np.arctan(0.9 / 100))
    assert not plan.feasible and plan.constraints.terrain == plan.constraints.curvature == 0
    assert plan.constraints.climb == pytest.approx(np.radians(foot - 0.4), rel=1e-9)
    (v,) = plan.violations
    assert v.constraint == "climb" and (v.i_start, v.i_end) in ((0, 1), (2, 3))
    assert (v.x, v.z) in ((pytest.approx(0.0, abs=1e-9), 0.5), (pytest.approx(100.0), 0.5))
    assert plan.flown_check.climb == pytest.approx(foot - 0.4, abs=1e-9)
    at = plan.flown_check.climb_at
    assert at[0] in (pytest.approx(0.0, abs=1e-9), pytest.approx(100.0, abs=1e-9))
    (broken,) = breaches(plan.flown_check.model_dump(), 1000.0, "km")
    assert broken.startswith("climbs or dives 0.116 degrees steeper than uav.max_climb_deg")


def test_a_flown_exposure_the_samples_miss_is_noted():
    """The arch's top (50, 75) flies 2 km into a radar circle centred 8 above it, r 10, whose
    edge the sampled legs (y <= 200/3) keep 16.3 - 10 = 6.3 km from: the cost reads no radar."""
    doc = bezier_scenario(zone=None)
    doc["radars"] = [{"x": 50.0, "y": 83.0, "radius": 10.0, "weight": 1.0}]
    plan = hand_laid_plan(parse_scenario(doc), ARCH_FREE)
    assert plan.terms.radar == 0 and plan.exposure.radar == 0
    assert plan.flown_check.exposure.radar > 10  # km: a chord of the circle 2 deep is 12
    line = summary(plan.model_dump(mode="json"))
    assert "; NOTE: between samples the flown spline flies" in line
    assert "inside radar circles (the samples: 0 km)" in line


def red_12(spacing: str) -> PathProblem:
    doc = load_scenario(RED_12).model_dump()
    doc["path"]["spacing"] = spacing
    return PathProblem(parse_scenario(doc))


def test_red_12s_flown_spline_enters_zone_0_nearly_a_kilometre():
    # the tester's figures, read with the samples even in the spline parameter
    problem = red_12("parameter")
    ctrl = np.array(RED_12_CTRL)
    x = problem.canonical(ctrl[1:-1].ravel()[None])
    terms = dict(zip(TERMS, problem.terms(x)[0], strict=True))
    assert terms["no_fly"] == 0  # the model's legs, between 8 samples, miss the zone
    # ... and the curve turns 580 times tighter than the limit near its end, which the
    # samples missed too (feasible before the model read each span's highest curvature)
    assert terms["curvature"] > 0 and terms["terrain"] == terms["climb"] == 0
    check = flown_check(problem, ctrl)
    assert check["curvature"] > 500
    assert check["no_fly"] == pytest.approx(0.9194, abs=1e-3)
    assert check["no_fly_zone"] == 0
    x, y, _ = check["no_fly_at"]
    assert np.hypot(x - 150, y - 20) == pytest.approx(22 - check["no_fly"], abs=1e-9)
    assert check["max_deviation"] == pytest.approx(19.29, abs=0.01)
    assert check["terrain"] == 0


def test_red_12s_eight_samples_even_along_the_curve_see_zone_0():
    """The same spline with its 8 samples evenly spread along it (the default): its legs
    come into the zone the flown spline enters, and stray less from the curve."""
    problem = red_12("arc")
    ctrl = np.array(RED_12_CTRL)
    x = problem.canonical(ctrl[1:-1].ravel()[None])
    terms = dict(zip(TERMS, problem.terms(x)[0], strict=True))
    assert 0 < terms["no_fly"] <= flown_check(problem, ctrl)["no_fly"]
    assert flown_check(problem, ctrl)["max_deviation"] < 19.29


def test_the_shipped_paper_plan_passes_and_strays_little():
    check = paper_plan().flown_check
    assert check.no_fly == 0 and check.terrain == 0
    assert 0 < check.max_deviation < 0.5  # km, with 100 samples over ~1100 km
    assert check.samples >= 1000


def test_exposure_of_a_straight_path_is_its_chord_in_the_circle():
    """Straight flight y = 0 through a radar at (50, 6) r 10: inside for 2 * 8 = 16."""
    doc = bezier_scenario(zone=None)
    doc["radars"] = [{"x": 50, "y": 6, "radius": 10, "weight": 1.0}]
    problem = PathProblem(parse_scenario(doc))
    ctrl = np.array([[0, 0, 0.5], [30, 0, 0.5], [70, 0, 0.5], [100, 0, 0.5]])
    check = flown_check(problem, ctrl)
    assert check["exposure"]["radar"] == pytest.approx(16.0, abs=1e-6)
    assert check["exposure"]["artillery"] == 0 and check["max_deviation"] < 1e-9


# -- refusing to export ---------------------------------------------------------------------


def test_export_refuses_the_arch_naming_zone_and_depth_unless_forced():
    plan = arch()
    with pytest.raises(ExportRefused, match=r"enters no_fly_zones\[0\] by 2 km at \(50, 75\)"):
        export_with_mission(plan, ORIGIN, "wpl")
    notes = export_with_mission(plan, ORIGIN, "wpl", force=True)[3].notes
    assert "exported by force although plan: its flown spline enters" in notes[0]


def test_export_checks_afresh_a_document_written_without_the_check():
    doc = arch().model_dump(mode="json")
    del doc["flown_check"]
    old = parse_plan(doc)
    assert old.flown_check is None
    with pytest.raises(ExportRefused, match=r"no_fly_zones\[0\] by 2 km"):
        export_with_mission(old, ORIGIN, "wpl")


def test_cli_plan_of_red_12_exits_1_when_its_spline_breaks_a_zone(tmp_path):
    """Whatever the optimizer finds: exit 1 and the warning exactly when the flown spline
    breaks a hard constraint (on the tester's run it entered zone 0 by 0.92 km)."""
    out = tmp_path / "plan.json"
    run = _cli("plan", str(RED_12), "--out", str(out))
    doc = json.loads(out.read_text())
    broken = not flown_feasible(doc)
    assert run.returncode == (1 if broken or not doc["feasible"] else 0), run.stderr
    assert ("WARNING: the flown spline" in run.stderr) == broken
    assert doc["flown_check"]["samples"] >= 80


def test_cli_export_refuses_the_arch_in_one_line(tmp_path):
    plan_file, out = tmp_path / "arch.json", tmp_path / "m.waypoints"
    plan_file.write_text(arch().model_dump_json())
    run = _cli("export", str(plan_file), "--origin", "47,8,400", "--out", str(out))
    assert run.returncode == 1 and not out.exists()
    assert run.stderr.count("\n") == 1 and "Traceback" not in run.stderr
    assert "refused: plan: its flown spline enters no_fly_zones[0] by 2 km" in run.stderr
    run = _cli("export", str(plan_file), "--origin", "47,8,400", "--out", str(out), "--force")
    assert run.returncode == 0, run.stderr
    assert out.read_text().startswith("QGC WPL 110")


@pytest.mark.parametrize("seed", range(4))
def test_deviation_to_the_own_stretch_is_the_deviation_to_the_whole_polyline(seed):
    """For a path that never comes back near itself (control points in order along x) the
    windowed measure equals the distance to every segment, computed pair by pair."""
    rng = np.random.default_rng(seed)
    n = 12
    ctrl = np.column_stack([np.sort(rng.uniform(0, 100, n)), rng.uniform(0, 30, n)])
    curve = SplineBasis.build(n, 400).values @ ctrl
    polyline = SplineBasis.build(n, 17).values @ ctrl
    a, s = polyline[:-1], np.diff(polyline, axis=0)
    rel = curve[:, None] - a
    t = np.clip((rel * s).sum(-1) / (s * s).sum(-1), 0, 1)
    brute = np.sqrt(((rel - t[..., None] * s) ** 2).sum(-1).min(1).max())
    assert max_deviation(curve, polyline) == pytest.approx(brute, rel=1e-12)


def test_a_document_from_before_the_spacing_reads_its_path_in_the_parameter():
    """Plans written before ``path.spacing`` sampled evenly in the spline parameter: parsed,
    their scenario says so, and the exporter's check that the spline passes through the path
    holds; a new document says where its own samples are."""
    doc = paper_plan().model_dump(mode="json")
    assert doc["scenario"]["path"]["spacing"] == "arc"
    old = {**doc, "scenario": {**doc["scenario"], "path": dict(doc["scenario"]["path"])}}
    del old["scenario"]["path"]["spacing"]
    ctrl = np.array(doc["control_points"])
    old["path"] = SplineBasis.build(len(ctrl), len(doc["path"])).evaluate(ctrl[None])[0][0].tolist()
    assert parse_plan(old).scenario.path.spacing == "parameter"
    assert parse_plan(doc).scenario.path.spacing == "arc"
    export_with_mission(parse_plan(old), ORIGIN, "wpl")
    with pytest.raises(UserError, match="misses path"):
        export_with_mission(parse_plan({**old, "path": doc["path"]}), ORIGIN, "wpl")


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning", "ignore:invalid:RuntimeWarning")
def test_a_control_point_beyond_floats_is_an_inconsistent_plan_not_a_crash():
    doc = paper_plan().model_dump(mode="json")
    doc["control_points"][3][0] = 1e300
    with pytest.raises(UserError, match="control_points: their clamped cubic B-spline misses"):
        export_with_mission(parse_plan(doc), ORIGIN, "plan")
