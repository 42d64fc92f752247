"""MAVLink mission files and upload (docs/design.md section 9): `uavplan export` and
`uavplan upload`.

Files.  ``wpl`` is QGC WPL 110 written by pymavlink's ``mavwp.MAVWPLoader`` (lat/lon with six
decimals, about 0.1 m).  ``plan`` is a QGroundControl ``.plan`` file (QGC's
``docs/en/qgc-dev-guide/file_formats/plan.md``): the items after home as ``SimpleItem``, home as
``plannedHomePosition``, the no-fly zones as exclusion circles in ``geoFence``, no rally points.
Files are written to a temporary file in the target folder and renamed, so none is half-written.

Upload speaks the MAVLink 2 mission protocol as a ground station does: heartbeats until the
vehicle's heartbeat arrives, then per mission type ``MISSION_COUNT``, answering each
``MISSION_REQUEST_INT`` (or legacy ``MISSION_REQUEST``) with the item, until ``MISSION_ACK``.
``timeout`` is how long to wait for each answer before re-sending the last message, ``retries``
how many re-sends in a row to try.  A ``.waypoints`` file carries the mission only; a ``.plan``
file also carries the fence (``mission_type`` FENCE) and rally points, sent when not empty.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

os.environ["MAVLINK20"] = "1"  # before pymavlink: MISSION_ITEM_INT needs mission_type

from pymavlink import mavutil, mavwp  # noqa: E402
from uavplan.mission.geo import Origin  # noqa: E402
from uavplan.mission.waypoints import (  # noqa: E402
    DEFAULT_MAX_ITEMS,
    MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    MAV_CMD_NAV_RALLY_POINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    ExportRefused,
    Mission,
    MissionItem,
    build_mission,
    check_exportable,
)
from uavplan.planner.documents import read_json  # noqa: E402
from uavplan.planner.errors import UserError  # noqa: E402
from uavplan.planner.plandoc import PlanDocument, load_plan  # noqa: E402

if mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0":  # someone imported pymavlink before us
    mavutil.set_dialect("ardupilotmega")
mavlink = mavutil.mavlink

FORMATS = {
    "wpl": ("text/plain; charset=utf-8", ".waypoints"),
    "plan": ("application/json", ".plan"),
    "kml": ("application/vnd.google-earth.kml+xml", ".kml"),
    "geojson": ("application/geo+json", ".geojson"),
}
DEFAULT_AIRCRAFT = "c172x"
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_TYPE_FIXED_WING = 1
QGC_ALTITUDE_MODE_RELATIVE = 1
HOVER_SPEED_MPS = 5.0  # QGC's default; a fixed-wing mission does not use it
MISSION_TYPES = {"mission": 0, "fence": 1, "rally": 2}
MIN_HEARTBEAT_WAIT_S = 2.5
# pymavlink would take any other string for a log file or serial port
CONNECTION_PREFIXES = ("udpout:", "udpin:", "udp:", "udpbcast:", "tcp:", "tcpin:", "/dev/", "COM")

# -- export ---------------------------------------------------------------------------------


def export_mission(
    plan: PlanDocument,
    origin: Origin,
    fmt: str = "wpl",
    *,
    tolerance_m: float | None = None,
    acceptance_radius_m: float | None = None,
    max_items: int = DEFAULT_MAX_ITEMS,
    end: str = "loiter",
    aircraft: str | None = None,
    report: dict | None = None,
    force: bool = False,
) -> tuple[str, str, str]:
    """(file content, media type, suggested file name) of ``plan`` as a ``wpl``, ``plan``,
    ``kml`` or ``geojson`` file; the options are those of :func:`mission.waypoints.build_mission`,
    and ``report``/``force`` those of :func:`mission.waypoints.check_exportable`."""
    return export_with_mission(
        plan,
        origin,
        fmt,
        aircraft=aircraft,
        report=report,
        force=force,
        tolerance_m=tolerance_m,
        acceptance_radius_m=acceptance_radius_m,
        max_items=max_items,
        end=end,
    )[:3]


def export_with_mission(
    plan: PlanDocument,
    origin: Origin,
    fmt: str = "wpl",
    *,
    aircraft: str | None = None,
    report: dict | None = None,
    force: bool = False,
    **mission_options,
):
    """As :func:`export_mission`, plus the :class:`Mission` (notes, waypoint count, deviation).
    Raises :class:`mission.waypoints.ExportRefused` for a plan not to be flown, unless ``force``."""
    from uavplan.mission.geoexport import geojson_text, kml_text

    if fmt not in FORMATS:
        raise UserError(f"format: {fmt!r} is not one of {', '.join(FORMATS)}")
    forced = check_exportable(plan, report, force)
    cruise = cruise_speed_mps(aircraft) if fmt == "plan" else None
    mission = build_mission(plan, origin, aircraft=aircraft, force=force, **mission_options)
    mission.notes[:0] = forced
    if fmt == "wpl":
        content = wpl_text(mission)
    elif fmt == "plan":
        content = qgc_plan_text(mission, cruise)
    else:
        content = (kml_text if fmt == "kml" else geojson_text)(plan, mission, origin)
    media_type, suffix = FORMATS[fmt]
    return content, media_type, _safe_name(plan.scenario.name) + suffix, mission


def cruise_speed_mps(aircraft: str | None) -> float:
    from uavplan.aircraft import load_profile

    return float(load_profile(aircraft or DEFAULT_AIRCRAFT)["cruise_speed_mps"])


def _safe_name(name: str) -> str:
    cleaned = "".join(c if c.isalnum() or c in "-_." else "_" for c in name).strip("._")
    return cleaned or "mission"


def _mission_item_message(item: MissionItem, seq: int, mission_type: int = 0):
    return mavlink.MAVLink_mission_item_message(
        0,
        0,
        seq,
        item.frame,
        item.command,
        int(seq == 0),
        int(item.autocontinue),
        *item.params,
        item.lat,
        item.lon,
        item.alt,
        mission_type,
    )


def wpl_text(mission: Mission) -> str:
    """QGC WPL 110, written by ``mavwp.MAVWPLoader.save``."""
    loader = mavwp.MAVWPLoader()
    for seq, item in enumerate(mission.items):
        loader.add(_mission_item_message(item, seq))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "uavplan.mission.waypoints"
        loader.save(str(path))
        return path.read_text()


def qgc_plan_text(mission: Mission, cruise_speed: float) -> str:
    home = mission.home
    items = [_simple_item(item, jump_id) for jump_id, item in enumerate(mission.items[1:], 1)]
    circles = [
        {
            "circle": {"center": [c.lat, c.lon], "radius": c.radius_m},
            "inclusion": c.inclusion,
            "version": 1,
        }
        for c in mission.fence
    ]
    document = {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "QGroundControl",
        "mission": {
            "version": 2,
            "firmwareType": MAV_AUTOPILOT_ARDUPILOTMEGA,
            "vehicleType": MAV_TYPE_FIXED_WING,
            "globalPlanAltitudeMode": QGC_ALTITUDE_MODE_RELATIVE,
            "cruiseSpeed": cruise_speed,
            "hoverSpeed": HOVER_SPEED_MPS,
            "plannedHomePosition": [home.lat, home.lon, home.alt],
            "items": items,
        },
        "geoFence": {"version": 2, "circles": circles, "polygons": []},
        "rallyPoints": {"version": 2, "points": []},
    }
    return json.dumps(document, indent=2) + "\n"


def _simple_item(item: MissionItem, jump_id: int) -> dict:
    relative = item.frame == MAV_FRAME_GLOBAL_RELATIVE_ALT
    return {
        "type": "SimpleItem",
        "autoContinue": item.autocontinue,
        "command": item.command,
        "doJumpId": jump_id,
        "frame": item.frame,
        "params": [*item.params, item.lat, item.lon, item.alt],
        "Altitude": item.alt,
        "AltitudeMode": QGC_ALTITUDE_MODE_RELATIVE if relative else 2,
        "AMSLAltAboveTerrain": None,
    }


def write_atomically(path: str | Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it over ``path``."""
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent or ".")
    except OSError as err:
        raise UserError(f"out: cannot write in {str(path.parent)!r} ({err.strerror})") from None
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except OSError as err:
        Path(tmp).unlink(missing_ok=True)
        raise UserError(f"out: cannot write {str(path)!r} ({err.strerror})") from None


def export_command(args) -> int:
    """Write the mission file; exit 1 (one line) when the plan is refused, 2 on bad input."""
    plan = load_plan(args.plan)
    origin = Origin.parse(args.origin)
    report = json.loads(read_json(args.report, "report")) if args.report else None
    try:
        content, _, _, mission = export_with_mission(
            plan,
            origin,
            args.format,
            tolerance_m=args.tolerance,
            acceptance_radius_m=args.acceptance_radius,
            max_items=args.max_items,
            end=args.end,
            aircraft=args.aircraft,
            report=report,
            force=args.force,
        )
    except ExportRefused as refused:
        print(f"uavplan export: refused: {refused}", file=sys.stderr)
        return 1
    for note in mission.notes:
        print(f"uavplan export: note: {note}", file=sys.stderr)
    print(
        f"uavplan export: {len(mission.items)} items ({mission.waypoints} waypoints), "
        f"{len(mission.fence)} fence circles, max deviation {mission.max_deviation_m:.1f} m "
        f"(tolerance {mission.tolerance_m:.1f} m); home on the ground under the start at "
        f"{mission.home.alt:.1f} m above MSL: arm there",
        file=sys.stderr,
    )
    if args.out:
        write_atomically(args.out, content)
    else:
        sys.stdout.write(content)
    return 0


# -- reading mission files ------------------------------------------------------------------


def read_mission_file(path: str | Path) -> dict[str, list[MissionItem]]:
    """The items of a ``.waypoints`` (QGC WPL 110) or ``.plan`` file by mission type; the
    ``mission`` list starts with home (seq 0)."""
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or "not text"
        raise UserError(f"file: cannot read {str(path)!r} ({reason})") from None
    if text.lstrip().startswith("{"):
        return _read_plan(text, path)
    if text.startswith("QGC WPL 110"):
        return {"mission": _read_wpl(path)}
    raise UserError(f"file: {path} is neither a QGC WPL 110 nor a QGroundControl .plan file")


def _read_wpl(path: Path) -> list[MissionItem]:
    loader = mavwp.MAVWPLoader()
    try:
        loader.load(str(path))
    except (mavwp.MAVWPError, ValueError) as err:
        raise UserError(f"file: {path}: {getattr(err, 'message', err)}") from None
    return [
        MissionItem(
            w.command,
            w.frame,
            w.x,
            w.y,
            w.z,
            (w.param1, w.param2, w.param3, w.param4),
            bool(w.autocontinue),
        )
        for w in loader.wpoints
    ]


def _uavplan_document(doc) -> str | None:
    """What kind of uavplan document ``doc`` is (plan document, scenario, flyability report),
    or None: given where a mission file belongs, it deserves its own name."""
    if not isinstance(doc, dict):
        return None
    if "control_points" in doc and "scenario" in doc:
        return "plan document"
    if "bounds" in doc and "start" in doc and "goal" in doc:
        return "scenario"
    if "flyable" in doc and "violations" in doc:
        return "flyability report"
    return None


def _read_plan(text: str, path: Path) -> dict[str, list[MissionItem]]:
    try:
        doc = json.loads(text)
        kind = _uavplan_document(doc)
        if kind:
            raise UserError(
                f"file: {path} is a uavplan {kind}, not a mission file (.waypoints or .plan; "
                "uavplan export writes one)"
            )
        if doc.get("fileType") != "Plan":
            raise UserError(f"file: {path} has fileType {doc.get('fileType')!r}, not 'Plan'")
        mission = doc["mission"]
        lat, lon, alt = (float(v) for v in mission["plannedHomePosition"])
        items = [MissionItem(16, MAV_FRAME_GLOBAL, lat, lon, alt)]
        items += [_plan_item(item, k) for k, item in enumerate(mission["items"])]
        fence = _plan_fence(doc.get("geoFence") or {})
        rally = [
            MissionItem(MAV_CMD_NAV_RALLY_POINT, MAV_FRAME_GLOBAL_RELATIVE_ALT, *map(float, p))
            for p in (doc.get("rallyPoints") or {}).get("points", [])
        ]
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        if isinstance(err, UserError):
            raise
        raise UserError(
            f"file: {path} is not a valid .plan file ({type(err).__name__}: {err})"
        ) from None
    return {"mission": items, "fence": fence, "rally": rally}


def _plan_item(item: dict, k: int) -> MissionItem:
    if item.get("type") != "SimpleItem":
        raise UserError(
            f"file: mission.items[{k}] is a {item.get('type')!r}; only SimpleItem is supported"
        )
    p = [0.0 if v is None else float(v) for v in item["params"]]
    if len(p) != 7:
        raise UserError(f"file: mission.items[{k}].params has {len(p)} values, not 7")
    return MissionItem(
        int(item["command"]),
        int(item["frame"]),
        p[4],
        p[5],
        p[6],
        tuple(p[:4]),
        bool(item.get("autoContinue", True)),
    )


def _plan_fence(fence: dict) -> list[MissionItem]:
    items = []
    for c in fence.get("circles", []):
        command = (
            MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
            if c["inclusion"]
            else MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
        )
        lat, lon = (float(v) for v in c["circle"]["center"])
        items.append(
            MissionItem(
                command,
                MAV_FRAME_GLOBAL,
                lat,
                lon,
                0.0,
                (float(c["circle"]["radius"]), 0.0, 0.0, 0.0),
            )
        )
    for poly in fence.get("polygons", []):
        command = (
            MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
            if poly["inclusion"]
            else (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
        )
        vertices = poly["polygon"]
        items += [
            MissionItem(
                command,
                MAV_FRAME_GLOBAL,
                float(v[0]),
                float(v[1]),
                0.0,
                (float(len(vertices)), 0.0, 0.0, 0.0),
            )
            for v in vertices
        ]
    return items


# -- the mission protocol -------------------------------------------------------------------


class VehicleError(UserError):
    """The vehicle refused, or did not answer."""


@dataclass
class Link:
    """A pymavlink connection to one vehicle, found by its heartbeat."""

    conn: object
    target_system: int
    target_component: int
    timeout: float
    retries: int

    def send_item(self, item: MissionItem, seq: int, mission_type: int, as_int: bool = True):
        if as_int:
            self.conn.mav.mission_item_int_send(
                self.target_system,
                self.target_component,
                seq,
                item.frame,
                item.command,
                0,
                int(item.autocontinue),
                *item.params,
                round(item.lat * 1e7),
                round(item.lon * 1e7),
                item.alt,
                mission_type,
            )
        else:
            self.conn.mav.mission_item_send(
                self.target_system,
                self.target_component,
                seq,
                item.frame,
                item.command,
                0,
                int(item.autocontinue),
                *item.params,
                item.lat,
                item.lon,
                item.alt,
                mission_type,
            )

    def receive(self, types: list[str], mission_type: int):
        """The next message of ``types`` from the vehicle about ``mission_type``, or None."""
        deadline = time.monotonic() + self.timeout
        while (left := deadline - time.monotonic()) > 0:
            msg = self.conn.recv_match(type=types, blocking=True, timeout=min(left, 0.2))
            if msg is None or msg.get_srcSystem() != self.target_system:
                continue
            if getattr(msg, "mission_type", mission_type) == mission_type:
                return msg
        return None


def connect(url: str, timeout: float = 5.0, retries: int = 5) -> Link:
    """Open ``url`` and wait for a vehicle's heartbeat (``timeout`` s, but at least
    ``MIN_HEARTBEAT_WAIT_S``: vehicles beat at 1 Hz), sending ours at 1 Hz."""
    if not (math.isfinite(timeout) and timeout > 0):
        raise UserError(f"timeout: must be a positive number of seconds, got {timeout}")
    if retries < 0:
        raise UserError(f"retries: must be 0 or more, got {retries}")
    if not url.startswith(CONNECTION_PREFIXES):
        raise UserError(
            f"connect: {url!r} is not a connection string such as udpout:127.0.0.1:14550 "
            f"(one of {', '.join(CONNECTION_PREFIXES)}…)"
        )
    try:
        conn = mavutil.mavlink_connection(
            url, source_system=255, source_component=190, autoreconnect=False
        )
    except Exception as err:  # pymavlink raises anything from ValueError to OSError here
        raise UserError(f"connect: cannot open {url!r} ({err})") from None
    wait = max(timeout, MIN_HEARTBEAT_WAIT_S)
    deadline = time.monotonic() + wait
    while time.monotonic() < deadline:
        conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        msg = conn.recv_match(
            type="HEARTBEAT", blocking=True, timeout=min(1.0, max(0.0, deadline - time.monotonic()))
        )
        if msg is not None and msg.type != mavlink.MAV_TYPE_GCS:
            return Link(conn, msg.get_srcSystem(), msg.get_srcComponent(), timeout, retries)
    conn.close()
    raise VehicleError(f"no heartbeat from a vehicle at {url} within {wait:g} s; is it running?")


def upload_items(link: Link, items: list[MissionItem], kind: str = "mission") -> None:
    """Send ``items`` as mission type ``kind``; return on MISSION_ACK accepted, else raise."""
    mission_type = MISSION_TYPES[kind]
    count = len(items)

    def send_count():
        link.conn.mav.mission_count_send(
            link.target_system, link.target_component, count, mission_type
        )

    resend, misses, highest = send_count, 0, -1
    resend()
    while True:
        msg = link.receive(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], mission_type)
        if msg is None:
            misses += 1
            if misses > link.retries:
                where = "to MISSION_COUNT" if highest < 0 else f"after item {highest}"
                raise VehicleError(
                    f"{kind} upload: no answer from the vehicle {where} "
                    f"({link.retries} re-sends, {link.timeout:g} s each)"
                )
            resend()
            continue
        misses = 0
        if msg.get_type() == "MISSION_ACK":
            if msg.type != mavlink.MAV_MISSION_ACCEPTED:
                raise VehicleError(f"{kind} upload refused by the vehicle: {_result(msg.type)}")
            if highest == count - 1:
                return
            raise VehicleError(
                f"{kind} upload: vehicle acknowledged after only {highest + 1} of {count} items"
            )
        if not 0 <= msg.seq < count:
            raise VehicleError(f"{kind} upload: vehicle asked for item {msg.seq} of {count}")
        as_int = msg.get_type() == "MISSION_REQUEST_INT"

        def resend(seq=msg.seq, as_int=as_int):
            link.send_item(items[seq], seq, mission_type, as_int)

        highest = max(highest, msg.seq)
        resend()


def download_items(link: Link, kind: str = "mission") -> list[MissionItem]:
    """Read the vehicle's ``kind`` items back (MISSION_REQUEST_LIST ... MISSION_ACK)."""
    mission_type = MISSION_TYPES[kind]
    ts, tc = link.target_system, link.target_component
    msg = _ask(
        link,
        lambda: link.conn.mav.mission_request_list_send(ts, tc, mission_type),
        "MISSION_COUNT",
        mission_type,
        f"{kind} download: no MISSION_COUNT",
    )
    items = []
    for seq in range(msg.count):

        def ask(seq=seq):
            link.conn.mav.mission_request_int_send(ts, tc, seq, mission_type)

        while True:
            m = _ask(link, ask, "MISSION_ITEM_INT", mission_type, f"{kind} download: no item {seq}")
            if m.seq == seq:
                break
        items.append(item_from_message(m))
    link.conn.mav.mission_ack_send(ts, tc, mavlink.MAV_MISSION_ACCEPTED, mission_type)
    return items


def item_from_message(m) -> MissionItem:
    """A MISSION_ITEM_INT message as a MissionItem (lat/lon back from degE7)."""
    params = (m.param1, m.param2, m.param3, m.param4)
    return MissionItem(m.command, m.frame, m.x / 1e7, m.y / 1e7, m.z, params, bool(m.autocontinue))


def _ask(link: Link, send, reply: str, mission_type: int, failure: str):
    for _ in range(link.retries + 1):
        send()
        msg = link.receive([reply], mission_type)
        if msg is not None:
            return msg
    raise VehicleError(f"{failure} ({link.retries} re-sends, {link.timeout:g} s each)")


def _result(code: int) -> str:
    entry = mavlink.enums["MAV_MISSION_RESULT"].get(code)
    if entry is None:
        return f"result {code}"
    return f"{entry.name} ({entry.description.rstrip('.')})"


def upload_file(
    path: str | Path, url: str, timeout: float = 5.0, retries: int = 5, report=print
) -> dict[str, int]:
    """Upload the mission (and fence, rally points) of a file; returns the item counts sent."""
    content = read_mission_file(path)
    link = connect(url, timeout, retries)
    sent = {}
    try:
        for kind, items in content.items():
            if kind != "mission" and not items:
                continue
            upload_items(link, items, kind)
            sent[kind] = len(items)
            report(f"{kind}: {len(items)} items accepted by system {link.target_system}")
    finally:
        link.conn.close()
    return sent


def upload_command(args) -> int:
    try:
        upload_file(
            args.file,
            args.connect,
            args.timeout,
            args.retries,
            report=lambda line: print(f"uavplan upload: {line}", file=sys.stderr),
        )
    except VehicleError as err:
        print(f"uavplan upload: error: {err}", file=sys.stderr)
        return 1
    return 0
