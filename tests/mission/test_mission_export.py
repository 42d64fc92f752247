"""`uavplan export`: refusing plans not to be flown, the origin as typed, KML and GeoJSON."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from uavplan.mission.geo import GeoFrame
from uavplan.mission.geoexport import CIRCLE_VERTICES
from uavplan.mission.mavlink import export_with_mission

from tests.mission.test_waypoints import ORIGIN, _cli, infeasible_plan, paper_plan

KML = "{http://www.opengis.net/kml/2.2}"


@pytest.fixture
def files(tmp_path):
    good, bad = tmp_path / "good.json", tmp_path / "bad.json"
    good.write_text(paper_plan().model_dump_json())
    bad.write_text(infeasible_plan().model_dump_json())
    return good, bad, tmp_path / "uavplan.mission.waypoints"


def one_line(run) -> str:
    assert run.stderr.count("\n") == 1 and "Traceback" not in run.stderr, run.stderr
    return run.stderr


# -- refusing -------------------------------------------------------------------------------


def test_cli_refuses_an_infeasible_plan_in_one_line_and_writes_nothing(files):
    _, bad, out = files
    run = _cli("export", str(bad), "--origin", "47,8,400", "--out", str(out))
    assert run.returncode == 1
    assert "refused: plan: infeasible" in one_line(run) and "force" in run.stderr
    assert not out.exists()


def test_cli_force_exports_it_and_says_so(files):
    _, bad, out = files
    run = _cli("export", str(bad), "--origin", "47,8,400", "--force", "--out", str(out))
    assert run.returncode == 0, run.stderr
    assert "note: exported by force although plan: infeasible" in run.stderr
    assert out.read_text().startswith("QGC WPL 110")


def report(flyable: bool, start=(100.0, 50.0)) -> dict:
    """A report as uavplan validate writes it, its track beginning at ``start`` (km)."""
    violations = [] if flyable else [{"limit": "climb"}, {"limit": "curvature"}]
    track = [[0.0, *start, 0.15, 50.0, 0.0, 0.0], [1.0, start[0] + 0.05, start[1], 0.15, 50, 0, 0]]
    return {"aircraft": "c172x", "flyable": flyable, "violations": violations, "track": track}


def test_cli_refuses_a_plan_its_report_calls_not_flyable(files, tmp_path):
    good, _, out = files
    not_flyable = tmp_path / "report.json"
    not_flyable.write_text(json.dumps(report(False)))
    run = _cli("export", str(good), "--origin", "47,8,400", "--report", str(not_flyable))
    assert run.returncode == 1
    assert "the c172x cannot fly it (climb, curvature)" in one_line(run)
    flyable = tmp_path / "flyable.json"
    flyable.write_text(json.dumps(report(True)))
    run = _cli("export", str(good), "--origin", "47,8,400", "--report", str(flyable))
    assert run.returncode == 0, run.stderr


def test_cli_another_plans_report_is_bad_input(files, tmp_path):
    good, _, out = files
    other = tmp_path / "other.json"
    other.write_text(json.dumps(report(True, start=(400.0, 300.0))))
    run = _cli(
        "export", str(good), "--origin", "47,8,400", "--report", str(other), "--out", str(out)
    )
    assert run.returncode == 2 and "another plan's report" in one_line(run)
    assert not out.exists()


def test_cli_a_report_that_is_not_one_is_bad_input(files):
    good, bad, _ = files
    run = _cli("export", str(good), "--origin", "47,8,400", "--report", str(bad))
    assert run.returncode == 2 and "is a plan, not a report" in one_line(run)


# -- the origin as typed --------------------------------------------------------------------


@pytest.mark.parametrize("form", [["--origin", "-33.9,151.2,10"], ["--origin=-33.9,151.2,10"]])
def test_a_southern_origin_is_taken_as_written(files, form):
    good, _, out = files
    run = _cli("export", str(good), *form, "--out", str(out))
    assert run.returncode == 0, run.stderr
    home = out.read_text().splitlines()[1].split("\t")
    assert float(home[8]) == pytest.approx(-33.9 + 0.45, abs=0.1)  # 50 km north of the origin
    assert float(home[10]) == pytest.approx(10.0, abs=0.1)  # ALT + terrain(start) = 10 + 0.0


def test_an_origin_without_alt_is_refused_naming_it(files):
    good, _, out = files
    run = _cli("export", str(good), "--origin", "47,8", "--out", str(out))
    assert run.returncode == 2 and "LAT,LON,ALT" in one_line(run)
    assert not out.exists()


# -- KML and GeoJSON ------------------------------------------------------------------------


def local_of(frame, lon_lat) -> np.ndarray:
    lon, lat = np.asarray(lon_lat, dtype=float).T[:2]
    return np.column_stack(frame.to_local(lat, lon))


def test_geojson_holds_path_waypoints_threats_and_zones():
    plan = paper_plan()
    content, media_type, filename, mission = export_with_mission(plan, ORIGIN, "geojson")
    assert (media_type, filename) == ("application/geo+json", "paper-table3.geojson")
    doc = json.loads(content)
    assert doc["type"] == "FeatureCollection"
    assert "above mean sea level" in doc["uavplan"]["altitudes"]
    by_kind: dict[str, list] = {}
    for f in doc["features"]:
        by_kind.setdefault(f["properties"]["kind"], []).append(f)
    frame = GeoFrame.for_scenario(ORIGIN, plan.scenario)
    sc = plan.scenario

    (path,) = by_kind["path"]
    coords = np.array(path["geometry"]["coordinates"])
    assert path["geometry"]["type"] == "LineString" and coords.shape[1] == 3
    ends = local_of(frame, coords[[0, -1]])
    planned = np.array([plan.path[0], plan.path[-1]]) * 1000
    assert np.allclose(ends, planned[:, :2], atol=0.05)
    assert coords[[0, -1], 2] == pytest.approx(ORIGIN.alt + planned[:, 2], abs=0.01)

    points = [f for k in ("home", "takeoff", "waypoint", "loiter") for f in by_kind[k]]
    assert len(points) == len(mission.items)
    (home,) = by_kind["home"]
    ground = ORIGIN.alt + float(sc.terrain_map.height(sc.start.x, sc.start.y)) * 1000
    assert home["geometry"]["coordinates"][2] == pytest.approx(ground, abs=0.01)
    for w in by_kind["waypoint"]:
        item = mission.items[w["properties"]["seq"]]
        assert w["geometry"]["coordinates"][2] == pytest.approx(
            mission.home.alt + item.alt, abs=0.01
        )

    for kind, circles in (
        ("radar", sc.radars),
        ("artillery", sc.artillery),
        ("no_fly", sc.no_fly_zones),
    ):
        assert len(by_kind[kind]) == len(circles)
        for f, c in zip(by_kind[kind], circles, strict=True):
            (ring,) = f["geometry"]["coordinates"]
            assert f["geometry"]["type"] == "Polygon" and ring[0] == ring[-1]
            assert len(ring) == CIRCLE_VERTICES + 1
            xy = local_of(frame, ring)
            radii = np.hypot(xy[:, 0] - c.x * 1000, xy[:, 1] - c.y * 1000)
            assert radii == pytest.approx(c.radius * 1000, abs=0.05)
            area = 0.5 * np.sum(xy[:-1, 0] * xy[1:, 1] - xy[1:, 0] * xy[:-1, 1])
            assert area > 0  # counter-clockwise, RFC 7946's right-hand rule
            assert f["properties"]["radius_m"] == c.radius * 1000
    assert (
        by_kind["no_fly"][0]["properties"]["ceiling_amsl_m"] == ORIGIN.alt + sc.bounds.z[1] * 1000
    )


def test_kml_holds_the_same_layers_with_absolute_altitudes():
    plan = paper_plan()
    content, media_type, filename, mission = export_with_mission(plan, ORIGIN, "kml")
    assert media_type == "application/vnd.google-earth.kml+xml" and filename.endswith(".kml")
    root = ET.fromstring(content.encode())
    assert root.tag == f"{KML}kml"
    folders = {f.findtext(f"{KML}name"): f for f in root.iter(f"{KML}Folder")}
    assert set(folders) == {"path", "waypoints", "threats", "no-fly zones"}

    def kinds(folder):
        return [
            m.find(f"{KML}ExtendedData/{KML}Data[@name='kind']/{KML}value").text
            for m in folder.iter(f"{KML}Placemark")
        ]

    def coordinates(el) -> np.ndarray:
        text = el.find(f".//{KML}coordinates").text
        return np.array([[float(v) for v in p.split(",")] for p in text.split()])

    (line,) = folders["path"].iter(f"{KML}LineString")
    assert line.findtext(f"{KML}altitudeMode") == "absolute"
    path = coordinates(line)
    assert path[0, 2] == pytest.approx(ORIGIN.alt + plan.path[0][2] * 1000, abs=0.01)
    frame = GeoFrame.for_scenario(ORIGIN, plan.scenario)
    assert np.allclose(local_of(frame, path[[-1]]), np.array(plan.path[-1][:2]) * 1000, atol=0.05)

    marks = list(folders["waypoints"].iter(f"{KML}Placemark"))
    assert len(marks) == len(mission.items)
    heights = [coordinates(m)[0, 2] for m in marks]
    assert heights[0] == pytest.approx(mission.home.alt, abs=0.01)
    expected = [mission.home.alt + item.alt for item in mission.items[1:]]
    assert heights[1:] == pytest.approx(expected, abs=0.01)

    sc = plan.scenario
    assert kinds(folders["threats"]) == ["radar"] * len(sc.radars) + ["artillery"] * len(
        sc.artillery
    )
    assert kinds(folders["no-fly zones"]) == ["no_fly"] * len(sc.no_fly_zones)
    for mark, zone in zip(
        folders["no-fly zones"].iter(f"{KML}Placemark"), sc.no_fly_zones, strict=True
    ):
        polygon = mark.find(f"{KML}Polygon")
        assert polygon.findtext(f"{KML}extrude") == "1"
        ring = coordinates(polygon)
        assert ring[:, 2] == pytest.approx(ORIGIN.alt + sc.bounds.z[1] * 1000)
        xy = local_of(frame, ring)
        assert np.hypot(xy[:, 0] - zone.x * 1000, xy[:, 1] - zone.y * 1000) == pytest.approx(
            zone.radius * 1000, abs=0.05
        )
    styles = {s.get("id"): s for s in root.iter(f"{KML}Style")}
    assert styles["radar"].findtext(f"{KML}LineStyle/{KML}color") == "ffff0000"  # blue (aabbggrr)
    assert styles["artillery"].findtext(f"{KML}LineStyle/{KML}color") == "ff0000ff"  # red


def test_cli_writes_kml_and_geojson(files):
    good, _, _ = files
    for fmt in ("kml", "geojson"):
        out = good.parent / f"m.{fmt}"
        run = _cli("export", str(good), "--origin", "65,-18,50", "--format", fmt, "--out", str(out))
        assert run.returncode == 0, run.stderr
        text = out.read_text()
        assert (ET.fromstring(text.encode()) if fmt == "kml" else json.loads(text)) is not None


def test_geojson_wraps_longitudes_at_the_date_line():
    from uavplan.mission.geo import Origin

    doc = json.loads(export_with_mission(paper_plan(), Origin(10.0, 179.0, 0.0), "geojson")[0])
    lons = [
        p[0]
        for f in doc["features"]
        if f["properties"]["kind"] == "path"
        for p in f["geometry"]["coordinates"]
    ]
    assert min(lons) >= -180 and max(lons) < 180 and min(lons) < -170  # crossed, wrapped
    steps = np.abs(np.diff(lons))
    assert (np.minimum(steps, 360 - steps) < 1.0).all() and math.isfinite(sum(lons))


@pytest.mark.slow
def test_cli_takes_a_real_report_of_the_plan(tmp_path):
    """plan -> validate -> export --report, as a user chains them (the valley, Aerosonde)."""
    plan, rep, out = tmp_path / "p.json", tmp_path / "r.json", tmp_path / "m.waypoints"
    steps = [
        ("plan", "valley", "--aircraft", "aerosonde", "--out", str(plan)),
        ("validate", str(plan), "--aircraft", "aerosonde", "--origin", "46.5,9.8,1200"),
        ("export", str(plan), "--origin", "46.5,9.8,1200", "--report", str(rep), "--out", str(out)),
    ]
    steps[1] += ("--out", str(rep))
    for args in steps:
        run = _cli(*args)
        assert run.returncode == 0, run.stderr
    assert json.loads(rep.read_text())["flyable"] is True
    assert out.read_text().startswith("QGC WPL 110")
