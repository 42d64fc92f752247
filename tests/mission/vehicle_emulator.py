"""A loopback vehicle for the mission-protocol tests, written with pymavlink.

It listens on ``udpin:127.0.0.1:<free port>``, sends a fixed-wing ArduPilot heartbeat at 1 Hz, and
serves the vehicle side of the MAVLink 2 mission protocol for the mission, fence and rally types:
upload (MISSION_COUNT -> MISSION_REQUEST_INT ... -> MISSION_ACK) and download
(MISSION_REQUEST_LIST -> MISSION_COUNT, MISSION_REQUEST_INT -> MISSION_ITEM_INT).

Behaviours for the tests:

- ``capacity``: a count above it is refused with ``MAV_MISSION_NO_SPACE``, as ArduPilot does;
- ``drop_rate``: each mission-protocol message in either direction is lost with this probability
  (drawn from the explicit ``seed``), so the ground station's retries are exercised;
- ``silent``: no heartbeat and no answers at all;
- ``mute``: heartbeats, but no answer to the mission protocol.
"""

from __future__ import annotations

import os
import threading
import time

os.environ["MAVLINK20"] = "1"

import numpy as np  # noqa: E402
from pymavlink import mavutil  # noqa: E402

if mavutil.mavlink.WIRE_PROTOCOL_VERSION != "2.0":
    mavutil.set_dialect("ardupilotmega")
mavlink = mavutil.mavlink

REQUEST_TIMEOUT_S = 0.3


class VehicleEmulator:
    def __init__(self, capacity=724, drop_rate=0.0, seed=0, silent=False, mute=False):
        self.capacity = capacity
        self.drop_rate = drop_rate
        self.rng = np.random.default_rng(seed)
        self.silent = silent
        self.mute = mute
        self.stores: dict[int, list] = {0: [], 1: [], 2: []}
        self.dropped = 0
        self.acks_sent: list[tuple[int, int]] = []  # (mission_type, result)
        self._upload: dict | None = None
        self.heard_gcs = threading.Event()  # set by the first message from a ground station
        self._stop = threading.Event()
        self.conn = mavutil.mavlink_connection(
            "udpin:127.0.0.1:0", source_system=1, source_component=1
        )
        self.port = self.conn.port.getsockname()[1]
        self._thread = threading.Thread(target=self._run, daemon=True)

    @property
    def url(self) -> str:
        return f"udpout:127.0.0.1:{self.port}"

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join(timeout=5)
        self.conn.close()

    # -- the loop -------------------------------------------------------------------------
    def _run(self):
        next_beat = 0.0
        while not self._stop.is_set():
            now = time.monotonic()
            if not self.silent and now >= next_beat:
                self.conn.mav.heartbeat_send(
                    mavlink.MAV_TYPE_FIXED_WING, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 0
                )
                next_beat = now + 1.0
            msg = self.conn.recv_match(blocking=True, timeout=0.05)
            if msg is not None and msg.get_type() != "BAD_DATA":
                self.heard_gcs.set()
            if msg is not None and not self.silent and not self.mute:
                self._handle(msg)
            self._check_upload_timeout()

    def _lost(self) -> bool:
        lost = self.drop_rate > 0 and self.rng.random() < self.drop_rate
        self.dropped += int(lost)
        return lost

    def _send(self, name: str, *fields):
        if not self._lost():
            getattr(self.conn.mav, name + "_send")(*fields)

    def _handle(self, msg):
        kind = msg.get_type()
        handler = {
            "MISSION_COUNT": self._on_count,
            "MISSION_ITEM_INT": self._on_item,
            "MISSION_REQUEST_LIST": self._on_request_list,
            "MISSION_REQUEST_INT": self._on_request,
        }.get(kind)
        if handler is None or getattr(msg, "target_system", 1) != 1 or self._lost():
            return
        self.peer = (msg.get_srcSystem(), msg.get_srcComponent())
        handler(msg)

    # -- upload (vehicle side) ------------------------------------------------------------
    def _on_count(self, msg):
        mt = msg.mission_type
        if msg.count > self.capacity:
            self._ack(mt, mavlink.MAV_MISSION_NO_SPACE)
            return
        self._upload = {"type": mt, "count": msg.count, "items": [], "done": msg.count == 0}
        if msg.count == 0:
            self.stores[mt] = []
            self._ack(mt, mavlink.MAV_MISSION_ACCEPTED)
        else:
            self._request_next()

    def _on_item(self, msg):
        up = self._upload
        if up is None or msg.mission_type != up["type"]:
            return
        if up["done"]:
            if msg.seq == up["count"] - 1:  # our ACK was lost; the GCS re-sent the last item
                self._ack(up["type"], mavlink.MAV_MISSION_ACCEPTED)
            return
        if msg.seq == len(up["items"]):
            up["items"].append(msg)
        if len(up["items"]) == up["count"]:
            up["done"] = True
            self.stores[up["type"]] = up["items"]
            self._ack(up["type"], mavlink.MAV_MISSION_ACCEPTED)
        else:
            self._request_next()

    def _request_next(self):
        up = self._upload
        up["asked_at"] = time.monotonic()
        self._send("mission_request_int", *self.peer, len(up["items"]), up["type"])

    def _check_upload_timeout(self):
        up = self._upload
        if up and not up["done"] and time.monotonic() - up["asked_at"] > REQUEST_TIMEOUT_S:
            self._request_next()

    def _ack(self, mission_type, result):
        self.acks_sent.append((mission_type, result))
        self._send("mission_ack", *self.peer, result, mission_type)

    # -- download (vehicle side) ----------------------------------------------------------
    def _on_request_list(self, msg):
        self._send(
            "mission_count", *self.peer, len(self.stores[msg.mission_type]), msg.mission_type
        )

    def _on_request(self, msg):
        items = self.stores[msg.mission_type]
        if not 0 <= msg.seq < len(items):
            return
        m = items[msg.seq]
        self._send(
            "mission_item_int",
            *self.peer,
            m.seq,
            m.frame,
            m.command,
            m.current,
            m.autocontinue,
            m.param1,
            m.param2,
            m.param3,
            m.param4,
            m.x,
            m.y,
            m.z,
            msg.mission_type,
        )
