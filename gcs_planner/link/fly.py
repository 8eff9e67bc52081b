"""Fly an uploaded mission as a ground station does, and watch it to the end.

Real autopilots need more than "arm, AUTO": ArduPilot sends no position on a link that has
not asked for it, refuses to arm until its checks pass (saying why in STATUSTEXT), and in
AUTO on the ground with zero throttle does not take off and disarms again unless the ground
station sends MAV_CMD_MISSION_START. So ``fly_mission`` asks for telemetry, retries ARM
until the vehicle accepts, starts the mission the way its firmware needs (its profile's
``FlightStart``), and then runs the flight watch (``FlightWatch``, sans-IO) over the link:
a crash, a stall, a vehicle below its clearance, a disarm, a mode change or a lost link
ends the flight with what was last observed, never with a guess, and never silently.
"""

from __future__ import annotations

import contextlib
import queue

from gcs_planner.errors import InputError, Interrupted, OperationError
from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.flight_state import (
    ARMED,
    FlightLog,
    OnAlarm,
    Position,
    WatchOptions,
    in_mission_mode,
    mode_name,
    set_mode_command,
)
from gcs_planner.link.flight_watch import FlightWatch
from gcs_planner.link.mav import Message, is_from, mavlink, result_name
from gcs_planner.link.ops import set_current
from gcs_planner.link.vehicle_terrain import (
    TerrainCheck,
    require_vehicle_terrain,
    terrain_check_points,
)
from gcs_planner.mission.commands import FRAME_TERRAIN, command_name
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.profiles import PROFILES, FirmwareProfile
from gcs_planner.progress import ProgressEvent, ProgressFn, report
from gcs_planner.terrain.dem import Terrain

__all__ = ["Position", "FlightLog", "fly_mission", "request_telemetry", "arm_when_ready",
           "mode_name", "in_mission_mode", "wait_ready_to_fly", "vehicle_airborne",
           "TerrainCheck", "terrain_check_points", "require_vehicle_terrain"]

_TELEMETRY = (mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, mavlink.MAVLINK_MSG_ID_MISSION_CURRENT,
              mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE)
_KINDS = ("HEARTBEAT", "MISSION_ITEM_REACHED", "GLOBAL_POSITION_INT", "STATUSTEXT",
          "EXTENDED_SYS_STATE", "MISSION_CURRENT", "COMMAND_ACK")
_REPORTED = frozenset({"GLOBAL_POSITION_INT", "MISSION_ITEM_REACHED"})
_NAV_LAST = 95  # MAV_CMD_NAV_LAST
_IN_AIR = frozenset({mavlink.MAV_LANDED_STATE_IN_AIR, mavlink.MAV_LANDED_STATE_TAKEOFF,
                     mavlink.MAV_LANDED_STATE_LANDING})
_FLYING_STATUS = frozenset({mavlink.MAV_STATE_ACTIVE, mavlink.MAV_STATE_CRITICAL,
                            mavlink.MAV_STATE_EMERGENCY})


def _check(result: int, what: str) -> None:
    if result != mavlink.MAV_RESULT_ACCEPTED:
        raise OperationError(f"vehicle refused to {what}", stage="fly",
                             result=result_name(result, "MAV_RESULT"))


def request_telemetry(link: VehicleLink, *, position_hz: float = 5.0) -> None:
    """Ask for GLOBAL_POSITION_INT, MISSION_CURRENT and EXTENDED_SYS_STATE:
    SET_MESSAGE_INTERVAL, else (not accepted or not answered) the older REQUEST_DATA_STREAM,
    as MAVProxy does."""
    interval_us = 1e6 / position_hz
    try:
        results = [link.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, float(message),
                                interval_us, retries=1) for message in _TELEMETRY]
    except OperationError:  # no COMMAND_ACK
        results = []
    if results and all(r == mavlink.MAV_RESULT_ACCEPTED for r in results):
        return
    vehicle = link.require_vehicle()
    for stream in (mavlink.MAV_DATA_STREAM_POSITION, mavlink.MAV_DATA_STREAM_EXTENDED_STATUS):
        link.send(mavlink.MAVLink_request_data_stream_message(
            vehicle.peer.system, vehicle.peer.component, stream, round(position_hz), 1))


_EKF_REPORT = mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT
_HAS_POSITION = mavlink.EKF_POS_HORIZ_ABS | mavlink.EKF_PRED_POS_HORIZ_ABS


def wait_ready_to_fly(link: VehicleLink, *, timeout_s: float = 120.0,
                      progress: ProgressFn | None = None, ekf_wait_s: float = 3.0) -> None:
    """Return once the vehicle has the position estimate arming needs, without arming it.

    ArduPilot refuses to arm ("Need Position Estimate") until its EKF has an absolute
    horizontal position outside constant-position mode; its EKF_STATUS_REPORT says when
    (asked for here, since a fresh link gets none). A vehicle that sends no such report within
    ``ekf_wait_s`` (PX4, the simulator) is ready once it reports a position other than 0, 0.
    A fleet waits for this before its departure clock starts: on ArduCopter SITL the holds
    otherwise ran out while the vehicles waited for GPS, and they all armed together.
    Raises OperationError when not ready within ``timeout_s``.
    """
    vehicle = link.require_vehicle()
    with link.subscribe("EKF_STATUS_REPORT", "GLOBAL_POSITION_INT") as inbox:
        with contextlib.suppress(OperationError):  # no COMMAND_ACK: the fallback decides
            link.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, float(_EKF_REPORT), 1e6,
                         retries=1)
        start = link.clock()
        ekf_seen = False
        note = "waiting for a position estimate"
        while (now := link.clock()) - start < timeout_s:
            report(progress, ProgressEvent("ready", 0, 1, info=note))
            msg = link.next_message(inbox, 0.5)
            if msg is None or not is_from(msg, vehicle.peer):
                continue
            if msg.get_type() == "EKF_STATUS_REPORT":
                ekf_seen = True
                if msg.flags & _HAS_POSITION and not msg.flags & mavlink.EKF_CONST_POS_MODE:
                    return
                note = f"EKF flags 0x{msg.flags:x}: no absolute position yet"
            elif not ekf_seen and now - start >= ekf_wait_s and (msg.lat or msg.lon):
                return
    raise OperationError(f"the vehicle had no position estimate within {timeout_s:g} s "
                         f"({note})", stage="fly", result="NOT_READY")


def arm_when_ready(link: VehicleLink, texts: queue.Queue[Message], *, timeout_s: float,
                   progress: ProgressFn | None = None, retry_s: float = 1.0) -> None:
    """ARM, retried every ``retry_s`` until accepted; meanwhile the vehicle's reason (its
    latest STATUSTEXT, e.g. "Arm: Need Position Estimate") goes to ``progress``. Raises
    OperationError with that reason when ``timeout_s`` passes."""
    _until_accepted(link, texts, "arm", (mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0),
                    timeout_s=timeout_s,
                    progress=progress, retry_s=retry_s)


def _until_accepted(link: VehicleLink, texts: queue.Queue[Message], what: str,
                    command: tuple[float, ...], *, timeout_s: float,
                    progress: ProgressFn | None, retry_s: float = 1.0) -> None:
    """COMMAND_LONG ``command`` re-sent every ``retry_s`` until ACCEPTED or ``timeout_s``
    (a vehicle refuses to arm, or PX4 to enter mission mode, until its checks pass)."""
    end = link.clock() + timeout_s
    reason, tries = "", 0
    while True:
        tries += 1
        result = link.command(int(command[0]), *command[1:])
        if result == mavlink.MAV_RESULT_ACCEPTED:
            report(progress, ProgressEvent("arm", 1, 1, info=f"{what}: accepted"))
            return
        wait_until = min(end, link.clock() + retry_s)
        while (left := wait_until - link.clock()) > 0:
            msg = link.next_message(texts, min(left, 0.1))
            if msg is not None:
                reason = msg.text
        report(progress, ProgressEvent("arm", 0, 1, info=reason or f"waiting to {what}"))
        if link.clock() >= end:
            said = f": the vehicle says {reason!r}" if reason else ""
            raise OperationError(f"vehicle refused to {what} for {timeout_s:g} s ({tries} "
                                 f"tries){said}", stage="fly",
                                 result=result_name(result, "MAV_RESULT"))


def _start(link: VehicleLink, profile: FirmwareProfile, texts: queue.Queue[Message],
           ready_s: float, progress: ProgressFn | None) -> None:
    """Each firmware's way in: ArduPilot GUIDED, arm, AUTO, MISSION_START; PX4 mission mode
    (refused until its position is good, so retried), arm; generic arm, MISSION_START."""
    start = profile.start
    if start.arm_mode is not None:
        _check(link.command(*set_mode_command(profile, start.arm_mode)),
               f"switch to {profile.mode_name(start.arm_mode)}")
    mode = set_mode_command(profile, start.auto_mode) if start.auto_mode is not None else None
    if mode is not None and not start.mission_start:  # PX4: mission mode first, then arm
        _until_accepted(link, texts, "enter mission mode", mode, timeout_s=ready_s,
                        progress=progress)
    arm_when_ready(link, texts, timeout_s=ready_s, progress=progress)
    if mode is not None and start.mission_start:
        _check(link.command(*mode), "switch to AUTO")
    if start.mission_start:
        _check(link.command(mavlink.MAV_CMD_MISSION_START, 0.0, 0.0), "start the mission")


def fly_mission(link: VehicleLink, items: tuple[MissionItem, ...], *, timeout_s: float,
                progress: ProgressFn | None = None, terrain: Terrain | None = None,
                arm_timeout_s: float = 60.0, link_loss_s: float = 5.0,
                land_timeout_s: float = 120.0, terrain_check_s: float = 60.0,
                start_item: int | None = None, on_alarm: OnAlarm = "loiter",
                required_clearance_m: float | None = None, alarm_margin_m: float = 10.0,
                stall_s: float = 30.0, ground_contact_m: float = 2.0) -> FlightLog:
    """Start the uploaded mission ``items`` (the wire list, as uploaded) and follow it.

    Asks for telemetry, arms when the vehicle is ready, starts the mission as its firmware
    needs (its profile's ``FlightStart``) and returns when the last item is reached; for a
    LAND or RTL once the vehicle is on the ground and disarmed (ArduPilot reports no
    MISSION_ITEM_REACHED for a final LAND), for a LOITER_UNLIM once it is loitering there
    (it never completes). Disarms and mode changes are judged from the first HEARTBEAT that
    shows the vehicle armed in its mission mode, so one sent before the start cannot end
    the flight. ``terrain`` gives the AGL of every position. A mission with terrain-frame
    items is started only once the vehicle reports terrain along all of it
    (``require_vehicle_terrain``, within ``terrain_check_s``).

    The flight watch (``FlightWatch``) ends the wait on an alarm: ground contact (AGL below
    ``ground_contact_m`` en route, a crash STATUSTEXT, EXTENDED_SYS_STATE on the ground
    before the final landing), no progress for ``stall_s`` (no item reached, not closer to
    the next, altitude steady; plus the item's hold time), or below
    ``required_clearance_m`` - ``alarm_margin_m`` between the first waypoint reached and
    the last (None: not watched). ``on_alarm`` is what we command then: the firmware's own
    LOITER (PX4 Hold), RTL (PX4 Return), or nothing. The default is "loiter": it stops a
    descent into terrain at once and leaves the next decision to the operator, where RTL
    climbs only to RTL_ALT above home and flies straight back, which need not clear the
    terrain between (our DEM knows it; the firmware's RTL does not look).

    ``start_item`` flies from that wire item on (``fly --from-item N``), verified by
    MISSION_CURRENT. An ArduPilot copter on the ground takes off only on its NAV_TAKEOFF
    (ModeAuto refuses AUTO, "Auto: Missing Takeoff Cmd", and holds on the ground with a
    waypoint current), so there it starts normally and the item is made current once the
    takeoff is complete; a vehicle in the air (``vehicle_airborne``), a PX4 or a generic
    one gets it before the start. DO items between are skipped (a DO_CHANGE_SPEED too).

    Raises
    ------
    InputError
        ``start_item`` is not a navigation item of ``items``.
    OperationError
        The vehicle lacks terrain for a terrain-frame mission, refused to arm or start,
        disarmed or left the mission mode before the end, the link was silent for
        ``link_loss_s``, the end was not reached within ``timeout_s``, or an alarm (result
        GROUND_CONTACT, STALLED, LOW_CLEARANCE; the message says where, when, what was
        commanded and whether the vehicle took it).
    """
    vehicle = link.require_vehicle()
    options = WatchOptions(timeout_s, link_loss_s, land_timeout_s, stall_s, ground_contact_m,
                           alarm_margin_m, required_clearance_m, on_alarm)
    _check_start_item(items, start_item, PROFILES[vehicle.firmware])
    if any(i.positional and i.frame == FRAME_TERRAIN for i in items):
        require_vehicle_terrain(link, items, timeout_s=terrain_check_s, progress=progress)
    watch = FlightWatch(vehicle, items, options, terrain=terrain, start_item=start_item,
                        me=link.me, legacy_set_current=vehicle.peer in link.legacy_set_current)
    with link.subscribe(*_KINDS) as inbox:
        try:
            request_telemetry(link)
            if start_item is not None:
                watch.airborne = vehicle_airborne(link, inbox, texts=watch.texts)
                if not watch.waits_for_takeoff:
                    set_current(link, start_item)
            with link.subscribe("STATUSTEXT") as texts:
                _start(link, PROFILES[vehicle.firmware], texts, arm_timeout_s, progress)
            _drain(inbox, watch)  # what was heard before the start says nothing of the flight
            _follow(link, inbox, watch, watch.begin(link.clock()), progress)
        except KeyboardInterrupt:
            raise _interrupted(link, inbox, watch) from None
    return watch.result()


def _follow(link: VehicleLink, inbox: queue.Queue[Message], watch: FlightWatch,
            out: list[Message], progress: ProgressFn | None) -> None:
    """The blocking loop over the watch: messages and ticks in, what it says to send out."""
    while True:
        for msg in out:
            link.send(msg)
        if watch.done:
            return
        msg = link.next_message(inbox, 0.2)
        now = link.clock()
        out = [] if msg is None else watch.on_message(msg, now)
        out += watch.on_tick(now)
        if msg is not None and msg.get_type() in _REPORTED and is_from(msg, watch.vehicle.peer):
            report(progress, watch.flight_event())


def _check_start_item(items: tuple[MissionItem, ...], start_item: int | None,
                      profile: FirmwareProfile) -> None:
    if start_item is None:
        return
    item = next((i for i in items if i.seq == start_item), None)
    body = [i.seq for i in items if i.seq >= profile.seq_offset]
    if item is None or item.seq < profile.seq_offset:
        raise InputError(f"item {start_item} is not in the mission (items {body[0]}-"
                         f"{body[-1]})", field="from_item")
    if item.command > _NAV_LAST:
        raise InputError(f"item {start_item} is {command_name(item.command)}, not a "
                         "navigation item: name the waypoint to fly to", field="from_item")


def vehicle_airborne(link: VehicleLink, inbox: queue.Queue[Message], *, wait_s: float = 1.5,
                     texts: list[str] | None = None) -> bool:
    """Whether the vehicle is flying now: armed, and EXTENDED_SYS_STATE says in the air
    (waited for up to ``wait_s``; telemetry asked for already), else its HEARTBEAT says
    ACTIVE (ArduCopter reports STANDBY while landed, armed or not). STATUSTEXTs read from
    ``inbox`` meanwhile go to ``texts``."""
    peer = link.require_vehicle().peer
    heartbeat = link.heartbeats.get(peer)
    landed_state = None
    end = link.clock() + wait_s
    while heartbeat is not None and heartbeat.base_mode & ARMED and landed_state is None:
        left = end - link.clock()
        if left <= 0:
            break
        msg = link.next_message(inbox, left)
        if msg is None or not is_from(msg, peer):
            continue
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            heartbeat = msg
        elif kind == "EXTENDED_SYS_STATE":
            landed_state = msg.landed_state
        elif kind == "STATUSTEXT" and texts is not None:
            texts.append(msg.text)
    if heartbeat is None or not heartbeat.base_mode & ARMED:
        return False
    if landed_state not in (None, mavlink.MAV_LANDED_STATE_UNDEFINED):
        return landed_state in _IN_AIR
    return heartbeat.system_status in _FLYING_STATUS


def _drain(inbox: queue.Queue[Message], watch: FlightWatch) -> None:
    """Drop the messages heard while starting, keeping what the vehicle said."""
    while True:
        try:
            msg = inbox.get_nowait()
        except queue.Empty:
            return
        if msg.get_type() == "STATUSTEXT" and is_from(msg, watch.vehicle.peer):
            watch.texts.append(msg.text)


def _interrupted(link: VehicleLink, inbox: queue.Queue[Message], watch: FlightWatch
                 ) -> Interrupted:
    """Ctrl-C: what the vehicle last said about itself, heard for up to a second more, so
    the operator knows whether it is still armed and flying without us."""
    end = link.clock() + 1.0
    try:
        while link.clock() < end:
            msg = link.next_message(inbox, end - link.clock())
            if msg is not None and is_from(msg, watch.vehicle.peer):
                watch.note(msg, link.clock())
    except (KeyboardInterrupt, OperationError):
        pass  # a second Ctrl-C, or the link died: say what we have
    if watch.heartbeat is None:
        now = "nothing heard from the vehicle yet: it may be armed"
    elif watch.armed:
        now = f"the vehicle is ARMED and flying its mission without us ({watch.state_text()})"
    else:
        now = f"the vehicle is disarmed ({watch.state_text()})"
    return Interrupted(f"interrupted while flying: {now}; its mission stays uploaded")
