"""The vehicle side of the mission protocol: receive, store and serve a mission per profile,
and (``fence_store``) the fence and rally lists, as ArduPilot keeps them."""

from __future__ import annotations

import copy
import dataclasses
import logging
import math
from enum import Enum
from typing import Any

from gcs_planner.link.mav import (
    FIELD_RESULTS,
    Message,
    Peer,
    addressed_to,
    item_to_msg,
    mavlink,
    msg_to_item,
)
from gcs_planner.link.sim.fence_store import FenceStore, ListServer, RallyStore, list_storage
from gcs_planner.link.sim.profiles import VehicleProfile
from gcs_planner.mission.commands import DO_JUMP, FRAME_MISSION, NAV_WAYPOINT
from gcs_planner.mission.items import ItemValueError, MissionItem
from gcs_planner.vehicles.altitude import ardupilot_centimetres
from gcs_planner.vehicles.mission_commands import (
    CommandTable,
    ardupilot_altitude,
    command_table,
    px4_frame_ok,
    stored_param,
    stored_xy,
    stored_z,
)

__all__ = ["ServerState", "MissionServer", "validate_item"]

logger = logging.getLogger(__name__)

_MISSION_MSGS = frozenset({"MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM",
                           "MISSION_REQUEST_LIST", "MISSION_REQUEST_INT", "MISSION_REQUEST",
                           "MISSION_ACK", "MISSION_CLEAR_ALL"})


class ServerState(Enum):
    """What the vehicle's mission protocol is doing."""

    IDLE = "idle"
    RECEIVING = "receiving"
    SENDING = "sending"


_LOCATION_ALT_MAX_M = 83000  # AP_Mission: |z| at or above this is INVALID_PARAM7
_LAT_MAX, _LON_MAX = 900_000_000, 1_800_000_000  # check_lat / check_lng, degE7


def validate_item(item: MissionItem, profile: VehicleProfile, count: int,
                  table: CommandTable | None = None) -> int | None:
    """The MAV_MISSION_RESULT the autopilot would answer ``item`` with, or None if fine.

    With the firmware's ``table`` (``vehicles.mission_commands``) the command and frame
    rules are the firmware's own; without, the profile's ``commands`` list and frames."""
    if table is not None:
        return _validate_by_table(item, profile, count, table)
    if item.command not in profile.commands:
        return mavlink.MAV_MISSION_UNSUPPORTED
    if item.positional and item.frame not in profile.positional_frames:
        return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
    if (not item.positional and profile.command_frames is not None
            and item.frame not in profile.command_frames):
        return mavlink.MAV_MISSION_UNSUPPORTED  # PX4: DO_ items only in MAV_FRAME_MISSION
    return _jump_error(item, profile, count, item.param1)


def _validate_by_table(item: MissionItem, profile: VehicleProfile, count: int,
                       table: CommandTable) -> int | None:
    if table.by_frame and not px4_frame_ok(item.frame):
        return mavlink.MAV_MISSION_UNSUPPORTED_FRAME  # PX4 looks at the frame first
    form = table.form(item.command, item.frame)
    if form is None:
        return mavlink.MAV_MISSION_UNSUPPORTED
    if form.location and not table.by_frame:  # AP_Mission: stored_in_location checks
        if item.frame not in profile.positional_frames:
            return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
        if abs(item.x) > _LAT_MAX:
            return mavlink.MAV_MISSION_INVALID_PARAM5_X
        if abs(item.y) > _LON_MAX:
            return mavlink.MAV_MISSION_INVALID_PARAM6_Y
        if abs(item.z) >= _LOCATION_ALT_MAX_M:
            return mavlink.MAV_MISSION_INVALID_PARAM7
    target = stored_param(form, 1, item.params) if profile.home_item else item.param1
    return _jump_error(item, profile, count, target)


def _jump_error(item: MissionItem, profile: VehicleProfile, count: int, target: float
                ) -> int | None:
    """DO_JUMP to an item the mission does not have: ArduPilot (MissionItemProtocol_
    Waypoints::append_item) refuses a target (as stored, uint16) of 0 (home) or >= COUNT;
    PX4 and the generic profile a target outside the list or not whole."""
    if item.command != DO_JUMP:
        return None
    low = 1 if profile.home_item else 0
    if not (low <= target < count and target.is_integer()):
        return mavlink.MAV_MISSION_ERROR
    return None


class MissionServer:
    """Pure protocol logic; ``on_message``/``on_tick`` return the messages to send."""

    def __init__(self, profile: VehicleProfile, me: Peer, *, capacity: int | None = None,
                 mission: tuple[MissionItem, ...] = (),
                 list_bytes: tuple[int, int] = list_storage(plane=False),
                 commands: CommandTable | None = None) -> None:
        """``list_bytes``: the fence's and the rally points' storage (``list_storage``);
        ``commands``: what the firmware accepts and how it stores it (None: the table of
        the profile's firmware, ArduCopter's for ArduPilot; the generic profile has none
        and keeps items as sent)."""
        self.profile, self.me = profile, me
        self.commands = commands if commands is not None else command_table(profile.firmware)
        self.capacity = profile.capacity if capacity is None else capacity
        self.mission: list[MissionItem] = list(mission)
        self.version = 0  # bumped whenever the stored mission changes
        self.state = ServerState.IDLE
        self.partner: Peer | None = None
        self.busy_check = lambda: False  # set by the vehicle: True while flying AUTO
        self._incoming: list[MissionItem] = []
        self._count = self._expected = 0
        self._heard_at = self._asked_at = 0.0
        self._last_upload: tuple[Peer, int] | None = None
        timers = {"request_int": profile.request_int, "rerequest_s": profile.rerequest_s,
                  "abort_s": profile.abort_s}
        self.fence = FenceStore(list_bytes[0])
        self.rally = RallyStore(list_bytes[1])
        self.lists = {1: ListServer(self.fence, me, **timers),  # type: ignore[arg-type]
                      2: ListServer(self.rally, me, **timers)}  # type: ignore[arg-type]
        """mission_type -> the server of that list (MAV_MISSION_TYPE_FENCE, _RALLY)."""

    def handles(self, msg: Message) -> bool:
        return msg.get_type() in _MISSION_MSGS and addressed_to(msg, self.me)

    def on_message(self, msg: Message, now: float) -> list[Message]:
        if not self.handles(msg):
            return []
        sender = Peer(msg.get_srcSystem(), msg.get_srcComponent())
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type in self.lists:
            return self.lists[mission_type].on_message(msg, sender, now)
        if mission_type not in (0, 255):
            return [self._ack(sender, mavlink.MAV_MISSION_UNSUPPORTED, mission_type)]
        handler = getattr(self, "_on_" + msg.get_type().lower())
        return handler(msg, sender, now)

    def _ack(self, to: Peer, code: int, mission_type: int = 0) -> Message:
        return mavlink.MAVLink_mission_ack_message(to.system, to.component, code, mission_type)

    def _deny(self, sender: Peer) -> list[Message]:
        """Someone else than the transfer partner, or out of turn: ArduPilot says DENIED,
        PX4 stays silent."""
        return [] if self.profile.atomic else [self._ack(sender, mavlink.MAV_MISSION_DENIED)]

    def _request(self, now: float) -> list[Message]:
        assert self.partner is not None
        self._asked_at = now
        cls = (mavlink.MAVLink_mission_request_int_message if self.profile.request_int
               else mavlink.MAVLink_mission_request_message)
        return [cls(self.partner.system, self.partner.component, self._expected, 0)]

    # --- upload (GCS -> vehicle) -------------------------------------------------------
    def _on_mission_count(self, msg: Message, sender: Peer, now: float) -> list[Message]:
        if self.state is ServerState.RECEIVING and self.profile.atomic:
            return self._count_while_receiving_atomic(sender, now)
        if self.state is not ServerState.IDLE and sender != self.partner:
            # ArduPilot (handle_mission_count): "someone is already uploading", DENIED to the
            # newcomer; the partner itself may restart (below). Also during our downloads.
            return [self._ack(sender, mavlink.MAV_MISSION_ERROR if self.profile.atomic
                              else mavlink.MAV_MISSION_DENIED)]
        if msg.count > self.capacity:
            return [self._ack(sender, mavlink.MAV_MISSION_NO_SPACE)]
        if msg.count == 0:
            self._store([])
            self.state = ServerState.IDLE
            return [self._ack(sender, mavlink.MAV_MISSION_ACCEPTED)]
        self.state, self.partner = ServerState.RECEIVING, sender
        self._count, self._expected, self._heard_at = msg.count, 0, now
        self._incoming = []
        if not self.profile.atomic:  # ArduPilot truncates at COUNT (ArduPilot/ardupilot#138)
            self._store(self.mission[:msg.count])
        return self._request(now)

    def _count_while_receiving_atomic(self, sender: Peer, now: float) -> list[Message]:
        """PX4 (mavlink_mission.cpp, GETLIST): a COUNT from anyone re-requests item 0 while none
        has arrived, else is refused with ERROR "busy" sent to the transfer partner, not to the
        sender; the transfer goes on. The generic profile answers the sender."""
        to_partner = self.profile.busy_answers_partner
        if self._expected == 0 and (sender == self.partner or to_partner):
            return self._request(now)
        assert self.partner is not None
        return [self._ack(self.partner if to_partner else sender, mavlink.MAV_MISSION_ERROR)]

    def _on_mission_item(self, msg: Message, sender: Peer, now: float) -> list[Message]:
        return self._on_mission_item_int(msg, sender, now)

    def _on_mission_item_int(self, msg: Message, sender: Peer, now: float) -> list[Message]:
        if self.state is not ServerState.RECEIVING:
            return self._item_when_idle(msg, sender)
        if sender != self.partner:
            return self._deny(sender)
        self._heard_at = now
        if msg.seq != self._expected:
            return ([self._ack(sender, mavlink.MAV_MISSION_INVALID_SEQUENCE)]
                    if self.profile.nack_out_of_order else [])
        code, item = self._decode(msg)
        if code is not None:
            self.state = ServerState.IDLE  # both autopilots end the upload here
            return [self._ack(sender, code)]
        self._accept(item)
        if self._expected < self._count:
            return self._request(now)
        if self.profile.atomic:
            self._store(self._incoming)
        self.state = ServerState.IDLE
        self._last_upload = (sender, self._count - 1)
        return [self._ack(sender, mavlink.MAV_MISSION_ACCEPTED)]

    def _item_when_idle(self, msg: Message, sender: Peer) -> list[Message]:
        if self.profile.reack_last and self._last_upload == (sender, msg.seq):
            # PX4 re-ACKs a lost final ACK (#9547)
            return [self._ack(sender, mavlink.MAV_MISSION_ACCEPTED)]
        return [self._ack(sender, mavlink.MAV_MISSION_ERROR)]

    def _decode(self, msg: Message) -> tuple[int | None, MissionItem]:
        placeholder = MissionItem(seq=0, frame=FRAME_MISSION, command=NAV_WAYPOINT)
        table = self.commands
        if table is not None and not table.by_frame:
            # ArduPilot converts by command first (sanity_check_params aside) and looks at
            # the frame only of commands it stores with a location
            form = table.form(msg.command, msg.frame)
            if form is None:
                return _unsupported_result(msg), placeholder
            if not form.location and msg.frame != 0:
                msg = copy.copy(msg)
                msg.frame = 0  # ignored, and read back as 0
        try:
            item = msg_to_item(msg)
        except ItemValueError as err:
            code = FIELD_RESULTS.get(err.field, mavlink.MAV_MISSION_INVALID)
            return code, placeholder
        return validate_item(item, self.profile, self._count, table), item

    def _accept(self, item: MissionItem) -> None:
        stored = self._as_stored(item)
        if self.profile.atomic:
            self._incoming.append(stored)
        elif item.seq < len(self.mission):
            self._store(self.mission[:item.seq] + [stored] + self.mission[item.seq + 1:])
        else:
            self._store(self.mission + [stored])
        self._expected += 1

    def _as_stored(self, item: MissionItem) -> MissionItem:
        """What the vehicle keeps (ArduPilot: altitude as int32 cm, truncated; autocontinue
        not kept; NaN params, such as yaw, as 0); with the firmware's command table each
        field in its stored form, and the frame it reads back in."""
        p = self.profile
        changes: dict[str, Any] = {"current": 0}
        params = item.params
        if p.nan_params_as_zero:
            params = _nan_as_zero(params)
            changes.update({f"param{i}": v for i, v in enumerate(params, start=1)})
        if not p.keeps_autocontinue:
            changes["autocontinue"] = 1
        form = self.commands.form(item.command, item.frame) if self.commands else None
        if form is None:
            if p.centimetre_altitudes and item.positional:
                changes["z"] = ardupilot_centimetres(item.z) / 100
            return dataclasses.replace(item, **changes)
        changes.update({f"param{i}": stored_param(form, i, params) for i in range(1, 5)})
        if form.location:
            if p.centimetre_altitudes:
                changes["z"] = ardupilot_altitude(item.z)
            if p.command_frame_readback is not None and item.frame == FRAME_MISSION:
                changes["frame"] = 0  # ArduPilot: MISSION is absolute, read back as GLOBAL
        else:
            changes["x"], changes["y"] = stored_xy(form, item.x, item.y)
            changes["z"] = stored_z(form, item.z)
            if p.command_frame_readback is not None:
                changes["frame"] = p.command_frame_readback
        return _replaced(item, changes)

    def _store(self, items: list[MissionItem]) -> None:
        self.mission = list(items)
        self.version += 1

    # --- download, clear ---------------------------------------------------------------
    def _on_mission_request_list(self, msg: Message, sender: Peer, now: float
                                 ) -> list[Message]:
        if self.state is ServerState.RECEIVING:
            return self._deny(sender)
        self.state, self.partner = ServerState.SENDING, sender
        self._heard_at = now
        return [mavlink.MAVLink_mission_count_message(sender.system, sender.component,
                                                      len(self.mission), 0)]

    def _on_mission_request(self, msg: Message, sender: Peer, now: float) -> list[Message]:
        return self._on_mission_request_int(msg, sender, now)

    def _on_mission_request_int(self, msg: Message, sender: Peer, now: float
                                ) -> list[Message]:
        if self.state is ServerState.RECEIVING:
            return self._deny(sender)
        if msg.seq >= len(self.mission):
            return [self._ack(sender, mavlink.MAV_MISSION_ERROR if self.profile.atomic
                              else mavlink.MAV_MISSION_INVALID_SEQUENCE)]
        self._heard_at = now
        item = self.mission[msg.seq]
        readback = self.profile.command_frame_readback
        if readback is not None and not item.positional and self.commands is None:
            # ArduPilot: DO_ items in frame 0 (with a command table: set when stored)
            item = dataclasses.replace(item, frame=readback)
        return [item_to_msg(item, sender, round_up=False)]

    def _on_mission_ack(self, msg: Message, sender: Peer, now: float) -> list[Message]:
        if sender != self.partner:
            return []
        if self.state is ServerState.SENDING:
            self.state = ServerState.IDLE
        elif (self.state is ServerState.RECEIVING
              and msg.type == mavlink.MAV_MISSION_OPERATION_CANCELLED):
            # The GCS cancels (NOTES 1.7): go idle. Non-atomic storage keeps the items written
            # so far (a mix), atomic storage drops the incoming list. (Real ArduPilot ignores
            # a GCS's MISSION_ACK and ends only on its 8 s timeout; the GCS must not rely on it.)
            logger.info("mission upload cancelled by the GCS at item %d", self._expected)
            self.state, self._incoming = ServerState.IDLE, []
        return []

    def _on_mission_clear_all(self, msg: Message, sender: Peer, now: float) -> list[Message]:
        if self.profile.atomic and self.state is not ServerState.IDLE:
            return []  # PX4: "IGN CLEAR CMD: Busy" and no ack (NOTES 1.5)
        if self.busy_check():
            # ArduPilot: not while flying AUTO
            return [self._ack(sender, mavlink.MAV_MISSION_ERROR, msg.mission_type)]
        self.state = ServerState.IDLE
        self._store([])
        return [self._ack(sender, mavlink.MAV_MISSION_ACCEPTED, msg.mission_type)]

    def on_tick(self, now: float) -> list[Message]:
        out = [m for server in self.lists.values() for m in server.on_tick(now)]
        return out + self._tick_mission(now)

    def _tick_mission(self, now: float) -> list[Message]:
        if self.state is ServerState.SENDING and now - self._heard_at > self.profile.abort_s:
            self.state = ServerState.IDLE
        if self.state is not ServerState.RECEIVING:
            return []
        if now - self._heard_at > self.profile.abort_s:
            self.state = ServerState.IDLE
            logger.info("mission upload timeout at item %d", self._expected)
            if self.profile.abort_ack:
                assert self.partner is not None
                return [self._ack(self.partner, mavlink.MAV_MISSION_OPERATION_CANCELLED)]
            return []
        if now - self._asked_at >= self.profile.rerequest_s:
            return self._request(now)
        return []


def _unsupported_result(msg: Message) -> int:
    """ArduPilot's answer to a command it has no conversion for: sanity_check_params runs
    first (a non-finite param n is INVALID_PARAMn, as SITL answers a NaN param1 of any
    command), else UNSUPPORTED."""
    for i in range(1, 5):
        if not math.isfinite(getattr(msg, f"param{i}")):
            return int(FIELD_RESULTS[f"param{i}"])
    return int(mavlink.MAV_MISSION_UNSUPPORTED)


def _nan_as_zero(params: tuple[float, float, float, float]
                 ) -> tuple[float, float, float, float]:
    a, b, c, d = (0.0 if math.isnan(v) else v for v in params)
    return a, b, c, d


def _replaced(item: MissionItem, changes: dict[str, Any]) -> MissionItem:
    """``item`` with ``changes``; a stored param no MissionItem may hold (ArduPilot's
    float16 NAV_SCRIPT_TIME args overflow to inf, as SITL reads them back) is set after
    validation, so the download carries it as the firmware does."""
    raw = {k: v for k, v in changes.items() if isinstance(v, float) and math.isinf(v)}
    stored = dataclasses.replace(item, **{**changes, **dict.fromkeys(raw, 0.0)})
    for name, value in raw.items():
        object.__setattr__(stored, name, value)
    return stored
