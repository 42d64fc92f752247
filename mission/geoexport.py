"""A plan for Google Earth and QGIS: KML 2.2 and GeoJSON (RFC 7946) of the planned path, the
mission's waypoints, the threats as circles with their kinds, and the no-fly zones.

Positions come from the shared frame (:class:`mission.geo.GeoFrame`), so they match the mission
files.  Heights are metres above mean sea level throughout: KML's ``absolute`` altitude mode
means exactly that.  GeoJSON's third coordinate is by RFC 7946 a height above the WGS84
ellipsoid; ours stay above MSL (the geoid's undulation, up to about 100 m, would need a geoid
grid this project does not ship), and the collection says so in its ``uavplan`` member.

- the path: the plan's B-spline, a point every :data:`PATH_SPACING_M` or at most
  :data:`PATH_POINTS` points, at ``ALT + z``;
- the waypoints: every mission item with a position, at the height the vehicle flies it (home
  is on the ground; the others are relative to it in the mission file, here above MSL);
- threats and no-fly zones: circles of :data:`CIRCLE_VERTICES` vertices drawn in the local
  frame, so they are the circles the planner avoided.  Threats lie on the ground (KML
  ``clampToGround``); no-fly zones are walls from the ground up to the scenario's ceiling
  (``bounds.z`` upper), extruded in KML.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

import numpy as np
from uavplan.mission.geo import GeoFrame, Origin
from uavplan.mission.waypoints import (
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_LOITER_UNLIM,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    Mission,
    spline_points_m,
)
from uavplan.planner.plandoc import PlanDocument

PATH_POINTS = 2000
PATH_SPACING_M = 50.0
CIRCLE_VERTICES = 72
KML_NS = "http://www.opengis.net/kml/2.2"
ALTITUDES = "metres above mean sea level (not above the WGS84 ellipsoid of RFC 7946)"
ITEM_KINDS = {
    MAV_CMD_NAV_TAKEOFF: "takeoff",
    MAV_CMD_NAV_WAYPOINT: "waypoint",
    MAV_CMD_NAV_LOITER_UNLIM: "loiter",
    MAV_CMD_NAV_LAND: "land",
}
# KML colours are aabbggrr: the project's drawing style (radars blue, artillery red, no-fly
# zones grey with a dark edge, the path neither blue nor red)
KML_STYLES = {
    "path": {"line": "ff000000", "width": "3"},
    "radar": {"line": "ffff0000", "width": "2", "fill": "00000000"},
    "artillery": {"line": "ff0000ff", "width": "2", "fill": "00000000"},
    "no_fly": {"line": "ff303030", "width": "2", "fill": "80909090"},
    "waypoint": {"icon": "ff00c0ff"},
}


class _Layers:
    """What both formats draw, in lon/lat/height above MSL."""

    def __init__(self, plan: PlanDocument, mission: Mission, origin: Origin):
        sc = plan.scenario
        self.mpu = mpu = sc.metres_per_unit
        self.frame = GeoFrame.for_scenario(origin, sc)
        self.origin = origin
        self.name = sc.name
        self.path = self._path(plan)
        self.waypoints = self._waypoints(mission)
        self.ceiling_m = origin.alt + sc.bounds.z[1] * mpu
        self.circles = [
            (kind, k, c, self._ring(c.x * mpu, c.y * mpu, c.radius * mpu))
            for kind, group in (
                ("radar", sc.radars),
                ("artillery", sc.artillery),
                ("no_fly", sc.no_fly_zones),
            )
            for k, c in enumerate(group, 1)
        ]

    def _path(self, plan: PlanDocument) -> np.ndarray:
        pts = spline_points_m(plan, PATH_SPACING_M, PATH_POINTS)
        lat, lon = self.frame.to_geodetic(pts[:, 0], pts[:, 1])
        return np.column_stack([lon, lat, self.origin.alt + pts[:, 2]])

    def _waypoints(self, mission: Mission) -> list[dict]:
        home = mission.home
        out = [{"seq": 0, "kind": "home", "lon": home.lon, "lat": home.lat, "amsl": home.alt}]
        for seq, item in enumerate(mission.items[1:], 1):
            if item.frame not in (MAV_FRAME_GLOBAL, MAV_FRAME_GLOBAL_RELATIVE_ALT):
                continue  # no position (return to launch)
            relative = item.frame == MAV_FRAME_GLOBAL_RELATIVE_ALT
            amsl = home.alt + item.alt if relative else item.alt
            kind = ITEM_KINDS.get(item.command, f"command {item.command}")
            out.append({"seq": seq, "kind": kind, "lon": item.lon, "lat": item.lat, "amsl": amsl})
        return out

    def _ring(self, x: float, y: float, r: float) -> np.ndarray:
        t = np.linspace(0.0, 2 * math.pi, CIRCLE_VERTICES + 1)
        t[-1] = 0.0  # closed exactly
        lat, lon = self.frame.to_geodetic(x + r * np.cos(t), y + r * np.sin(t))
        return np.column_stack([lon, lat])

    def circle_properties(self, kind: str, k: int, c) -> dict:
        lat, lon = self.frame.to_geodetic(c.x * self.mpu, c.y * self.mpu)
        props = {"kind": kind, "name": f"{kind.replace('_', '-')} {k}"}
        props |= {"centre": [round(lon, 7), round(lat, 7)], "radius_m": c.radius * self.mpu}
        if kind == "no_fly":
            props |= {"floor": "ground", "ceiling_amsl_m": round(self.ceiling_m, 2)}
        else:
            props["weight"] = c.weight
        return props


def geojson_text(plan: PlanDocument, mission: Mission, origin: Origin) -> str:
    """A FeatureCollection: the path (LineString), the waypoints (Points), the circles
    (Polygons, counter-clockwise), each with ``kind`` in its properties."""
    layers = _Layers(plan, mission, origin)
    features = [
        _feature(
            "LineString",
            [_xyz(p) for p in layers.path],
            {"kind": "path", "name": f"{layers.name} planned path"},
        )
    ]
    for w in layers.waypoints:
        props = {"kind": w["kind"], "seq": w["seq"], "amsl_m": round(w["amsl"], 2)}
        features.append(_feature("Point", _xyz((w["lon"], w["lat"], w["amsl"])), props))
    for kind, k, c, ring in layers.circles:
        coords = [[round(lon, 7), round(lat, 7)] for lon, lat in ring]
        features.append(_feature("Polygon", [coords], layers.circle_properties(kind, k, c)))
    doc = {
        "type": "FeatureCollection",
        "uavplan": {
            "scenario": layers.name,
            "origin": {"lat": origin.lat, "lon": origin.lon, "alt": origin.alt},
            "altitudes": ALTITUDES,
        },
        "features": features,
    }
    return json.dumps(doc, indent=1) + "\n"


def _feature(kind: str, coordinates, properties: dict) -> dict:
    geometry = {"type": kind, "coordinates": coordinates}
    return {"type": "Feature", "geometry": geometry, "properties": properties}


def _xyz(p) -> list[float]:
    return [round(float(p[0]), 7), round(float(p[1]), 7), round(float(p[2]), 2)]


def kml_text(plan: PlanDocument, mission: Mission, origin: Origin) -> str:
    """A KML 2.2 document: folders path, waypoints, threats and no-fly zones; every placemark
    carries its ``kind`` in ExtendedData."""
    layers = _Layers(plan, mission, origin)
    ET.register_namespace("", KML_NS)
    kml = ET.Element(_k("kml"))
    doc = _sub(kml, "Document")
    _sub(doc, "name", layers.name)
    _sub(doc, "description", f"uavplan mission; altitudes in {ALTITUDES.split(' (')[0]}")
    for name, style in KML_STYLES.items():
        _style(doc, name, style)

    folder = _folder(doc, "path")
    mark = _placemark(folder, f"{layers.name} planned path", "path", {"kind": "path"})
    line = _sub(mark, "LineString")
    _sub(line, "altitudeMode", "absolute")
    _sub(line, "coordinates", _coords(layers.path))

    folder = _folder(doc, "waypoints")
    for w in layers.waypoints:
        data = {"kind": w["kind"], "seq": w["seq"], "amsl_m": round(w["amsl"], 2)}
        mark = _placemark(folder, f"{w['seq']} {w['kind']}", "waypoint", data)
        point = _sub(mark, "Point")
        _sub(point, "altitudeMode", "absolute")
        _sub(point, "coordinates", _coords([(w["lon"], w["lat"], w["amsl"])]))

    folders = {"radar": _folder(doc, "threats"), "no_fly": _folder(doc, "no-fly zones")}
    folders["artillery"] = folders["radar"]
    for kind, k, c, ring in layers.circles:
        props = layers.circle_properties(kind, k, c)
        data = {key: v for key, v in props.items() if key not in ("name", "centre")}
        mark = _placemark(folders[kind], props["name"], kind, data)
        polygon = _sub(mark, "Polygon")
        if kind == "no_fly":
            _sub(polygon, "extrude", "1")
            _sub(polygon, "altitudeMode", "absolute")
            height = np.full((len(ring), 1), layers.ceiling_m)
            coords = _coords(np.hstack([ring, height]))
        else:
            _sub(polygon, "altitudeMode", "clampToGround")
            coords = _coords(np.hstack([ring, np.zeros((len(ring), 1))]))
        ring_el = _sub(_sub(polygon, "outerBoundaryIs"), "LinearRing")
        _sub(ring_el, "coordinates", coords)
    ET.indent(kml, space=" ")
    return ET.tostring(kml, encoding="unicode", xml_declaration=True) + "\n"


def _k(tag: str) -> str:
    return f"{{{KML_NS}}}{tag}"


def _sub(parent, tag: str, text: str | None = None):
    el = ET.SubElement(parent, _k(tag))
    if text is not None:
        el.text = text
    return el


def _folder(doc, name: str):
    folder = _sub(doc, "Folder")
    _sub(folder, "name", name)
    return folder


def _placemark(folder, name: str, style: str, data: dict):
    mark = _sub(folder, "Placemark")
    _sub(mark, "name", name)
    _sub(mark, "styleUrl", f"#{style}")
    extended = _sub(mark, "ExtendedData")
    for key, value in data.items():
        field = _sub(extended, "Data")
        field.set("name", key)
        _sub(field, "value", str(value))
    return mark


def _style(doc, name: str, style: dict) -> None:
    el = _sub(doc, "Style")
    el.set("id", name)
    if "line" in style:
        line = _sub(el, "LineStyle")
        _sub(line, "color", style["line"])
        _sub(line, "width", style["width"])
    if "fill" in style:
        _sub(_sub(el, "PolyStyle"), "color", style["fill"])
    if "icon" in style:
        _sub(_sub(el, "IconStyle"), "color", style["icon"])


def _coords(points) -> str:
    return " ".join(f"{p[0]:.7f},{p[1]:.7f},{p[2]:.2f}" for p in points)
