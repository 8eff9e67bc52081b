"""The simulated vehicle's fence and rally lists, kept as ArduPilot keeps them (May 2025):
``MissionItemProtocol`` (the transfer), ``MissionItemProtocol_Fence`` with
``AC_PolyFence_loader`` (the fence) and ``MissionItemProtocol_Rally`` with ``AP_Rally``.

- Transfer (both lists): MISSION_COUNT above the list's capacity is NO_SPACE; during an upload
  a COUNT from another sender is DENIED and one from the same sender restarts it;
  REQUEST_LIST and REQUEST_INT while receiving are DENIED; an item out of turn is
  INVALID_SEQUENCE (the upload goes on); a refused item ends the upload with its result;
  items are requested with MISSION_REQUEST, again after 1 s of silence, and 8 s without an
  item ends the upload (STATUSTEXT "Fence upload timeout", MISSION_ACK OPERATION_CANCELLED).
  A GCS's MISSION_ACK is ignored (ArduPilot ends only on its timeout). CLEAR_ALL while
  receiving is ERROR.
- Fence: frames 0, 3, 5, 6, 10, 11 (else UNSUPPORTED_FRAME); commands 5000 (return point),
  5001/5002 (polygon vertex, param1 the vertex count in [0, 255], else INVALID_PARAM1),
  5003/5004 (circle, param1 the radius), else UNSUPPORTED; a non-finite param1 is
  INVALID_PARAM1. Items go to a buffer; after the last one the whole list is validated
  (``validate_fence``: polygons of >= 3 vertices of one type and count, circles of radius > 0,
  one return point, valid lat/lon) and must fit the storage, else MISSION_ACK ERROR and the
  old fence stays. Read back in frame 0 with z 0 and the radius as float32;
  FENCE_TOTAL = polygon vertices + circles + 2 (0 below 3).
- Rally: only NAV_RALLY_POINT (5100, else UNSUPPORTED) in frame 3 or 6 (else
  UNSUPPORTED_FRAME), lat/lon valid (INVALID_PARAM5_X / 6_Y), z in int16 (INVALID_PARAM7),
  kept as int16 metres (truncated). MISSION_COUNT truncates the list (RALLY_TOTAL) and each
  item is written as it arrives, so a broken upload leaves old and new points mixed. Read
  back in frame 3.

Capacities are ArduCopter's on a 32 KiB board (``StorageManager``): 560 fence bytes (70
items), 690 rally bytes (46 points); ArduPlane has 672 (84) and 750 (50), which a simulated
plane gets (``list_storage``). The vehicle keeps its FENCE_TOTAL and RALLY_TOTAL parameters
equal to ``FenceStore.total`` and ``RallyStore.total`` (``SimVehicle``), sent unasked when
they change, as ``set_and_save`` does.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import struct
from dataclasses import dataclass

from gcs_planner.link.mav import Message, Peer, item_to_msg, mavlink, msg_to_item
from gcs_planner.mission.items import ItemValueError, MissionItem

__all__ = ["FenceStore", "RallyStore", "ListServer", "COPTER_FENCE_BYTES",
           "COPTER_RALLY_BYTES", "PLANE_FENCE_BYTES", "PLANE_RALLY_BYTES", "list_storage"]

logger = logging.getLogger(__name__)

COPTER_FENCE_BYTES, COPTER_RALLY_BYTES = 48 + 256 + 256, 90 + 300 + 300
PLANE_FENCE_BYTES, PLANE_RALLY_BYTES = 160 + 256 + 256, 150 + 300 + 300
_RALLY_SIZE = 15  # sizeof(RallyLocation)


def list_storage(plane: bool) -> tuple[int, int]:
    """(fence bytes, rally bytes) of ArduPlane (``plane``) or ArduCopter's storage layout."""
    if plane:
        return PLANE_FENCE_BYTES, PLANE_RALLY_BYTES
    return COPTER_FENCE_BYTES, COPTER_RALLY_BYTES
_FENCE_FRAMES = frozenset({0, 3, 5, 6, 10, 11})
_RALLY_FRAMES = frozenset({3, 6})
_RETURN, _POLY_IN, _POLY_OUT, _CIRCLE_IN, _CIRCLE_OUT = 5000, 5001, 5002, 5003, 5004
_RALLY_POINT = 5100
_UPLOAD_TIMEOUT_S, _REREQUEST_S = 8.0, 1.0
_ACCEPTED = mavlink.MAV_MISSION_ACCEPTED
_ERROR = mavlink.MAV_MISSION_ERROR


def _f32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def _lat_ok(lat_e7: int) -> bool:
    return abs(lat_e7) <= 900_000_000


def _lon_ok(lon_e7: int) -> bool:
    return abs(lon_e7) <= 1_800_000_000


@dataclass(frozen=True, slots=True)
class _FenceItem:
    """One AC_PolyFenceItem: command, polygon vertex count, position, circle radius."""

    command: int
    x: int
    y: int
    vertex_count: int = 0
    radius: float = 0.0


class FenceStore:
    """ArduPilot's fence: a buffered upload, validated and written whole at the end."""

    mission_type = 1
    name = "Fence"
    total_param = "FENCE_TOTAL"

    def __init__(self, storage_bytes: int = COPTER_FENCE_BYTES) -> None:
        self.storage_bytes = storage_bytes
        self.items: list[_FenceItem] = []
        self.total = 0  # FENCE_TOTAL
        self._buffer: list[_FenceItem | None] = []

    @property
    def capacity(self) -> int:
        return min(255, self.storage_bytes // 8)  # max_items: sizeof(Vector2l) per item

    def count(self, receiving: bool) -> int:
        return len(self._buffer) if receiving else len(self.items)

    def begin(self, count: int) -> None:
        self._buffer = [None] * count

    def put(self, seq: int, item: MissionItem) -> int:
        """convert_MISSION_ITEM_INT_to_AC_PolyFenceItem into the buffer."""
        if item.frame not in _FENCE_FRAMES:
            return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
        if not math.isfinite(item.param1):
            return mavlink.MAV_MISSION_INVALID_PARAM1
        if item.command in (_POLY_IN, _POLY_OUT):
            if not 0 <= item.param1 <= 255:
                return mavlink.MAV_MISSION_INVALID_PARAM1
            self._buffer[seq] = _FenceItem(item.command, item.x, item.y, int(item.param1))
        elif item.command in (_CIRCLE_IN, _CIRCLE_OUT):
            self._buffer[seq] = _FenceItem(item.command, item.x, item.y,
                                           radius=_f32(item.param1))
        elif item.command == _RETURN:
            self._buffer[seq] = _FenceItem(item.command, item.x, item.y)
        else:
            return mavlink.MAV_MISSION_UNSUPPORTED
        return _ACCEPTED

    def complete(self) -> int:
        """write_fence: validate, check the storage, then replace the stored fence."""
        new = [i for i in self._buffer if i is not None]
        self._buffer = []
        if not _valid_fence(new) or _fence_bytes(new) > self.storage_bytes:
            return _ERROR
        self.items = new
        # write_fence's total_vertex_count: polygon vertices and circles (a uint8_t)
        vertices = sum(1 for i in new if i.command != _RETURN) % 256
        self.total = vertices + 2 if vertices >= 3 else 0
        return _ACCEPTED

    def abandon(self) -> None:
        self._buffer = []

    def clear(self) -> None:
        self.items, self.total = [], 0

    def read(self, seq: int) -> MissionItem | None:
        """get_item_as_mission_item: frame 0, z 0, autocontinue 0."""
        if seq >= len(self.items):
            return None
        f = self.items[seq]
        param1 = float(f.vertex_count) if f.command in (_POLY_IN, _POLY_OUT) else f.radius
        return MissionItem(seq, 0, f.command, autocontinue=0, param1=param1, x=f.x, y=f.y,
                           mission_type=self.mission_type)


def _valid_fence(items: list[_FenceItem]) -> bool:
    """AC_PolyFence_loader::validate_fence."""
    expecting, left, count, returns = 0, 0, 0, 0
    for item in items:
        if item.command in (_POLY_IN, _POLY_OUT):
            if item.vertex_count < 3:
                return False
            if left == 0:
                expecting, left, count = item.command, item.vertex_count, item.vertex_count
            elif item.command != expecting or item.vertex_count != count:
                return False
            left -= 1
        elif left:
            return False  # a circle or return point inside a polygon's run
        elif item.command in (_CIRCLE_IN, _CIRCLE_OUT) and not item.radius > 0:
            return False
        elif item.command == _RETURN:
            returns += 1
            if returns > 1:
                return False
        if not (_lat_ok(item.x) and _lon_ok(item.y)):
            return False
    return left == 0


def _fence_bytes(items: list[_FenceItem]) -> int:
    """fence_storage_space_required: a 4-byte header, then per fence its type byte and
    a count + 8 per vertex (polygon), 12 (circle) or 8 (return point)."""
    total, i = 4, 0
    while i < len(items):
        item = items[i]
        if item.command in (_POLY_IN, _POLY_OUT):
            total += 2 + 8 * item.vertex_count
            i += item.vertex_count
            continue
        total += 13 if item.command in (_CIRCLE_IN, _CIRCLE_OUT) else 9
        i += 1
    return total


class RallyStore:
    """ArduPilot's rally points: truncated at COUNT, each written as it arrives."""

    mission_type = 2
    name = "Rally"
    total_param = "RALLY_TOTAL"

    def __init__(self, storage_bytes: int = COPTER_RALLY_BYTES) -> None:
        self.storage_bytes = storage_bytes
        self.points: list[tuple[int, int, int]] = []  # (lat_e7, lon_e7, alt m)

    @property
    def capacity(self) -> int:
        return min(255, self.storage_bytes // _RALLY_SIZE)  # get_rally_max

    @property
    def total(self) -> int:
        return len(self.points)  # RALLY_TOTAL

    def count(self, receiving: bool) -> int:
        return len(self.points)

    def begin(self, count: int) -> None:
        del self.points[count:]  # AP_Rally::truncate never grows the list

    def put(self, seq: int, item: MissionItem) -> int:
        """convert_MISSION_ITEM_INT_to_RallyLocation, then replace or append."""
        if item.command != _RALLY_POINT:
            return mavlink.MAV_MISSION_UNSUPPORTED
        if item.frame not in _RALLY_FRAMES:
            return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
        if not _lat_ok(item.x):
            return mavlink.MAV_MISSION_INVALID_PARAM5_X
        if not _lon_ok(item.y):
            return mavlink.MAV_MISSION_INVALID_PARAM6_Y
        if not -(2**15) <= item.z <= 2**15 - 1:
            return mavlink.MAV_MISSION_INVALID_PARAM7
        point = (item.x, item.y, math.trunc(item.z))
        if seq >= self.capacity:
            return _ERROR
        if seq < len(self.points):
            self.points[seq] = point
        else:
            self.points.append(point)
        return _ACCEPTED

    def complete(self) -> int:
        return _ACCEPTED

    def abandon(self) -> None:
        return None  # what was written stays

    def clear(self) -> None:
        self.points = []

    def read(self, seq: int) -> MissionItem | None:
        if seq >= len(self.points) or self.points[seq][:2] == (0, 0):
            return None  # get_rally_point_with_index: (0, 0) is "no point"
        lat, lon, alt = self.points[seq]
        return MissionItem(seq, 3, _RALLY_POINT, autocontinue=0, x=lat, y=lon, z=float(alt),
                           mission_type=self.mission_type)


Store = FenceStore | RallyStore


class ListServer:
    """ArduPilot's MissionItemProtocol for one list (``store``); ``on_message`` takes the
    messages of its mission_type addressed to the vehicle, ``on_tick`` runs its timers."""

    def __init__(self, store: Store, me: Peer, *, request_int: bool = False,
                 rerequest_s: float = _REREQUEST_S, abort_s: float = _UPLOAD_TIMEOUT_S
                 ) -> None:
        self.store, self.me = store, me
        self.request_int, self.rerequest_s, self.abort_s = request_int, rerequest_s, abort_s
        self.receiving = False
        self.partner: Peer | None = None
        self.version = 0  # bumped whenever the stored list changes
        self._expected = self._last = 0
        self._heard_at = self._asked_at = 0.0

    def _ack(self, to: Peer, code: int) -> Message:
        return mavlink.MAVLink_mission_ack_message(to.system, to.component, code,
                                                   self.store.mission_type)

    def _request(self, now: float) -> list[Message]:
        assert self.partner is not None
        self._asked_at = now
        cls = (mavlink.MAVLink_mission_request_int_message if self.request_int
               else mavlink.MAVLink_mission_request_message)
        return [cls(self.partner.system, self.partner.component, self._expected,
                    self.store.mission_type)]

    def on_message(self, msg: Message, sender: Peer, now: float) -> list[Message]:
        kind = msg.get_type()
        if kind == "MISSION_COUNT":
            return self._on_count(msg.count, sender, now)
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            return self._on_item(msg, sender, now)
        if kind == "MISSION_REQUEST_LIST":
            if self.receiving:
                return [self._ack(sender, mavlink.MAV_MISSION_DENIED)]
            return [mavlink.MAVLink_mission_count_message(
                sender.system, sender.component, self.store.count(False),
                self.store.mission_type)]
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            return self._on_request(msg.seq, sender)
        if kind == "MISSION_CLEAR_ALL":
            if self.receiving:
                return [self._ack(sender, _ERROR)]
            self.store.clear()
            self.version += 1
            return [self._ack(sender, _ACCEPTED)]
        return []  # MISSION_ACK: ArduPilot ignores a GCS's

    def _on_count(self, count: int, sender: Peer, now: float) -> list[Message]:
        if self.receiving and sender != self.partner:
            return [self._ack(sender, mavlink.MAV_MISSION_DENIED)]
        if self.receiving:
            self.store.abandon()  # the same GCS restarts: free_upload_resources
            self.receiving = False
        if count > self.store.capacity:
            return [self._ack(sender, mavlink.MAV_MISSION_NO_SPACE)]
        self.store.begin(count)
        self.version += 1
        if count == 0:
            return [self._ack(sender, self._complete())]
        self.receiving, self.partner = True, sender
        self._expected, self._last, self._heard_at = 0, count - 1, now
        return self._request(now)

    def _complete(self) -> int:
        result = self.store.complete()
        self.version += 1
        logger.info("%s list upload complete: %s", self.store.name, result)
        return int(result)

    def _on_item(self, msg: Message, sender: Peer, now: float) -> list[Message]:
        if not self.receiving:
            return [self._ack(sender, _ERROR)]
        if msg.seq != self._expected:
            return [self._ack(sender, mavlink.MAV_MISSION_INVALID_SEQUENCE)]
        if sender != self.partner:
            return [self._ack(sender, mavlink.MAV_MISSION_DENIED)]
        try:
            item = msg_to_item(msg)
        except ItemValueError:
            code = mavlink.MAV_MISSION_INVALID
        else:
            code = self.store.put(msg.seq, item)
        if code != _ACCEPTED:
            self.receiving = False
            self.store.abandon()
            self.version += 1
            return [self._ack(sender, code)]
        self._heard_at = now
        self._expected += 1
        if self._expected > self._last:
            self.receiving = False
            return [self._ack(sender, self._complete())]
        return self._request(now)

    def _on_request(self, seq: int, sender: Peer) -> list[Message]:
        if self.receiving:
            return [self._ack(sender, mavlink.MAV_MISSION_DENIED)]
        item = self.store.read(seq)
        if item is None:
            return [self._ack(sender, mavlink.MAV_MISSION_INVALID_SEQUENCE)]
        # the fence's get_item rebuilds the whole packet: its target ids are 0 (broadcast)
        to = Peer(0, 0) if isinstance(self.store, FenceStore) else sender
        return [item_to_msg(dataclasses.replace(item, seq=seq), to, round_up=False)]

    def on_tick(self, now: float) -> list[Message]:
        if not self.receiving:
            return []
        assert self.partner is not None
        if now - self._heard_at > self.abort_s:
            self.receiving = False
            self.store.abandon()
            self.version += 1
            text = f"{self.store.name} upload timeout".encode()
            return [mavlink.MAVLink_statustext_message(4, text),
                    self._ack(self.partner, mavlink.MAV_MISSION_OPERATION_CANCELLED)]
        if now - self._asked_at > self.rerequest_s:
            return self._request(now)
        return []
