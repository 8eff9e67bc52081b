"""The one place pymavlink is imported: MAVLink 2 dialect, message builders, item conversion.

MAVLink numbers are named from the generated dialect re-exported here
(``mavlink.MAV_CMD_DO_SET_MODE``, ``mavlink.MAV_MISSION_ACCEPTED``,
``mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT``), never typed in as digits; mission command and
frame numbers come from ``gcs_planner.mission.commands``, which the mission package uses
without pymavlink.
"""

from __future__ import annotations

import os

# pymavlink picks v1 or v2 dialect modules at import (NOTES 4.1): set this before mavutil.
os.environ.setdefault("MAVLINK20", "1")

import math  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from typing import Any  # noqa: E402

from pymavlink import mavutil  # noqa: E402

from gcs_planner.mission.items import MissionItem  # noqa: E402
from gcs_planner.vehicles.altitude import wire_altitude  # noqa: E402

__all__ = [
    "mavutil", "mavlink", "Message", "Peer", "GCS", "result_name", "item_to_msg",
    "msg_to_item", "is_from", "addressed_to", "command_long", "Codec", "FIELD_RESULTS",
    "carries_signature",
]

mavlink: Any = mavutil.mavlink
Message = Any  # a decoded pymavlink MAVLink_message; pymavlink ships no type stubs

if mavlink.WIRE_PROTOCOL_VERSION != "2.0":  # pragma: no cover - import-order guard
    raise ImportError("pymavlink was imported before MAVLINK20 was set; import "
                      "gcs_planner.link first")


@dataclass(frozen=True, slots=True)
class Peer:
    """A MAVLink system/component pair (who sent a message, or whom it is for)."""

    system: int
    component: int

    def __str__(self) -> str:
        return f"{self.system}/{self.component}"


GCS = Peer(255, 190)
"""Our ids: GCS system 255, MAV_COMP_ID_MISSIONPLANNER 190 (as QGC; never 0 = broadcast)."""

FIELD_RESULTS = {
    "frame": mavlink.MAV_MISSION_UNSUPPORTED_FRAME, "command": mavlink.MAV_MISSION_UNSUPPORTED,
    "param1": mavlink.MAV_MISSION_INVALID_PARAM1, "param2": mavlink.MAV_MISSION_INVALID_PARAM2,
    "param3": mavlink.MAV_MISSION_INVALID_PARAM3, "param4": mavlink.MAV_MISSION_INVALID_PARAM4,
    "x": mavlink.MAV_MISSION_INVALID_PARAM5_X, "y": mavlink.MAV_MISSION_INVALID_PARAM6_Y,
    "z": mavlink.MAV_MISSION_INVALID_PARAM7,
}
"""Item field -> the MAV_MISSION_RESULT that blames it: what a vehicle answers for a bad
value there, and how a GCS names the field in the error (NOTES 1.10)."""

_PREFIXES = {"MAV_MISSION_RESULT": "MAV_MISSION_", "MAV_RESULT": "MAV_RESULT_"}


def result_name(code: int, enum: str = "MAV_MISSION_RESULT") -> str:
    """A result number to its short name (``NO_SPACE``, ``DENIED``), or ``RESULT_<n>``.

    ``enum`` is ``MAV_MISSION_RESULT`` (mission ACKs) or ``MAV_RESULT`` (COMMAND_ACK);
    codes a newer firmware may send and our dialect lacks still get a name.
    """
    entry = mavlink.enums[enum].get(code)
    return entry.name.removeprefix(_PREFIXES[enum]) if entry else f"RESULT_{code}"


def is_from(msg: Message, peer: Peer) -> bool:
    """True when ``msg`` was sent by ``peer``."""
    return msg.get_srcSystem() == peer.system and msg.get_srcComponent() == peer.component


def addressed_to(msg: Message, me: Peer) -> bool:
    """True when ``msg`` targets ``me`` (or broadcasts, id 0); untargeted messages pass."""
    system = getattr(msg, "target_system", 0)
    component = getattr(msg, "target_component", 0)
    return system in (0, me.system) and component in (0, me.component)


def carries_signature(msg: Message) -> bool:
    """True when ``msg`` arrived with a MAVLink 2 signature, verified or not: a link that
    does not sign still sees that the vehicle does (pymavlink's ``get_signed`` says only
    whether we verified it)."""
    header = getattr(msg, "_header", None)
    return bool(header is not None and header.incompat_flags & mavlink.MAVLINK_IFLAG_SIGNED)


def command_long(target: Peer, command: int, params: Sequence[float], *,
                 confirmation: int = 0) -> Message:
    """COMMAND_LONG ``command`` to ``target`` with up to seven params (the rest 0)."""
    p = [float(x) for x in params] + [0.0] * (7 - len(params))
    return mavlink.MAVLink_command_long_message(target.system, target.component, command,
                                                confirmation, *p)


def item_to_msg(item: MissionItem, target: Peer, *, round_up: bool = True) -> Message:
    """MISSION_ITEM_INT for ``item`` addressed to ``target``: x/y stay exact ints; with
    ``round_up`` (a GCS uploading) a position's altitude never rounds down on the wire or in
    the vehicle (``wire_altitude``), without it (a vehicle reporting) it is the nearest
    float32, as autopilots send what they hold."""
    f = item.to_int_fields()
    z = wire_altitude(float(f["z"])) if round_up and item.positional else f["z"]
    return mavlink.MAVLink_mission_item_int_message(
        target.system, target.component, f["seq"], f["frame"], f["command"], f["current"],
        f["autocontinue"], f["param1"], f["param2"], f["param3"], f["param4"], int(f["x"]),
        int(f["y"]), z, f["mission_type"])


def msg_to_item(msg: Message) -> MissionItem:
    """A MissionItem from MISSION_ITEM_INT, or from the deprecated float MISSION_ITEM.

    Raises ``ItemValueError`` (a ValueError) naming the field for values no item may hold.
    """
    fields = msg.to_dict()
    if msg.get_type() == "MISSION_ITEM":
        item = MissionItem.from_int_fields({**fields, "x": 0, "y": 0})
        if item.positional:
            x, y = round(fields["x"] * 1e7), round(fields["y"] * 1e7)
        else:
            x, y = _raw_int(fields["x"]), _raw_int(fields["y"])
        return MissionItem.from_int_fields({**fields, "x": x, "y": y})
    return MissionItem.from_int_fields(fields)


def _raw_int(value: float) -> int:
    return int(value) if math.isfinite(value) else 0


class Codec:
    """Packs messages as one system/component and parses bytes, without any socket.

    Gives in-memory messages real headers (source ids, sequence) so the fake-clock harness
    exercises exactly what a socket would carry.
    """

    def __init__(self, me: Peer) -> None:
        self.me = me
        self._tx = mavlink.MAVLink(None, srcSystem=me.system, srcComponent=me.component)
        self._rx = mavlink.MAVLink(None)
        self._rx.robust_parsing = True

    def pack(self, msg: Message) -> bytes:
        return bytes(msg.pack(self._tx))

    def parse(self, data: bytes) -> list[Message]:
        out = self._rx.parse_buffer(data) or []
        return [m for m in out if m.get_type() != "BAD_DATA"]
