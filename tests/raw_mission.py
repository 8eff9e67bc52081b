"""The mission protocol spoken message by message, the same way to a real vehicle (SITL over
mavutil) and to our simulator driven in process, so a test can compare exactly what each
answers and stores (tests/sitl/test_sitl_mission_commands.py, test_sitl_corpus.py)."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Protocol

from gcs_planner.link import mav
from gcs_planner.link.mav import Codec, Peer, mavlink

GCS = Peer(255, 190)
VEHICLE = Peer(1, 1)
TARGET = (VEHICLE.system, VEHICLE.component)


class Wire(Protocol):
    def send(self, msg: Any) -> None: ...
    def recv(self, types: tuple[str, ...], timeout_s: float) -> Any | None: ...


class Vehicle(Protocol):
    def on_message(self, msg: Any, now: float) -> Any: ...


@dataclass
class MavutilWire:
    conn: Any

    def send(self, msg: Any) -> None:
        self.conn.mav.send(msg)

    def recv(self, types: tuple[str, ...], timeout_s: float) -> Any | None:
        return self.conn.recv_match(type=list(types), blocking=True, timeout=timeout_s)


class InProcessWire:
    """Our SimVehicle or a MissionServer driven directly: each message packed and parsed as
    on a socket."""

    def __init__(self, vehicle: Vehicle) -> None:
        self.vehicle, self._gcs, self._vehicle = vehicle, Codec(GCS), Codec(VEHICLE)
        self._out: list[Any] = []
        self._now = 0.0

    def send(self, msg: Any) -> None:
        self._now += 0.001
        for parsed in self._vehicle.parse(self._gcs.pack(msg)):
            replies = self.vehicle.on_message(parsed, self._now)
            self._out += [m for r in replies for m in self._gcs.parse(self._vehicle.pack(r))]

    def recv(self, types: tuple[str, ...], timeout_s: float) -> Any | None:
        while self._out:
            msg = self._out.pop(0)
            if msg.get_type() in types:
                return msg
        return None


@contextlib.contextmanager
def mavutil_wire(connection: str) -> Iterator[MavutilWire]:
    """A mavutil link as the ground station ``GCS``, once the vehicle's HEARTBEAT came."""
    conn = mav.mavutil.mavlink_connection(connection, source_system=GCS.system,
                                          source_component=GCS.component)
    try:
        conn.wait_heartbeat(timeout=10)
        yield MavutilWire(conn)
    finally:
        conn.close()


def upload(wire: Wire, count: int, item: Callable[[int], Any]) -> tuple[int, int]:
    """Upload ``count`` items (seq 0 the home row), ``item(seq)`` the message sent for each
    request: the MISSION_ACK type and the last seq requested."""
    wire.send(mavlink.MAVLink_mission_count_message(*TARGET, count, 0))
    last, deadline = -1, time.monotonic() + 20
    while time.monotonic() < deadline:
        msg = wire.recv(("MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"), 2.0)
        if msg is None:
            continue
        if msg.get_type() == "MISSION_ACK":
            return msg.type, last
        last = msg.seq
        wire.send(item(last))
    raise AssertionError("no MISSION_ACK")


def download(wire: Wire) -> list[Any]:
    """Every MISSION_ITEM_INT the vehicle holds, seq 0 (its home) first."""
    wire.send(mavlink.MAVLink_mission_request_list_message(*TARGET, 0))
    count = wire.recv(("MISSION_COUNT",), 5.0)
    assert count is not None
    out = []
    for seq in range(count.count):
        wire.send(mavlink.MAVLink_mission_request_int_message(*TARGET, seq, 0))
        it = wire.recv(("MISSION_ITEM_INT",), 5.0)
        assert it is not None and it.seq == seq
        out.append(it)
    wire.send(mavlink.MAVLink_mission_ack_message(*TARGET, 0, 0))
    return out


def wait_accepting(upload_home: Callable[[], int], timeout_s: float = 30.0) -> None:
    """Until ``upload_home()`` (an upload's MISSION_ACK type) is accepted: SITL answers
    NO_SPACE while its storage comes up."""
    deadline = time.monotonic() + timeout_s
    while upload_home() != mavlink.MAV_MISSION_ACCEPTED:
        assert time.monotonic() < deadline, "SITL never accepted a mission"
        time.sleep(0.3)
