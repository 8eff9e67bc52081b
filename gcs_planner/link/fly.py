"""Fly an uploaded mission as a ground station does, and watch it to the end.

Real autopilots need more than "arm, AUTO": ArduPilot sends no position on a link that has
not asked for it, refuses to arm until its checks pass (saying why in STATUSTEXT), and in
AUTO on the ground with zero throttle does not take off and disarms again unless the ground
station sends MAV_CMD_MISSION_START. So ``fly_mission`` asks for telemetry, retries ARM
until the vehicle accepts, starts the mission the way its firmware needs (its profile's
``FlightStart``), and then watches HEARTBEAT (armed, mode), the items reached and the
position: a disarm, a mode change or a lost link ends the flight with what was last
observed, never with a guess.
"""

from __future__ import annotations

import contextlib
import math
import queue
from collections.abc import Callable
from dataclasses import dataclass, field

from gcs_planner.errors import InputError, Interrupted, OperationError
from gcs_planner.link.connection import Vehicle, VehicleLink
from gcs_planner.link.mav import Message, is_from, mavlink, result_name
from gcs_planner.mission.commands import (
    FRAME_TERRAIN,
    NAV_LAND,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
    NAV_VTOL_LAND,
    NAV_WAYPOINT,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.profiles import PROFILES, FirmwareProfile
from gcs_planner.progress import ProgressEvent, ProgressFn, report
from gcs_planner.terrain.dem import Terrain, local_radii_m

__all__ = ["Position", "FlightLog", "fly_mission", "request_telemetry", "arm_when_ready",
           "mode_name", "in_mission_mode", "vehicle_position", "check_start_distance",
           "wait_ready_to_fly",
           "START_TOLERANCE_M", "TerrainCheck", "terrain_check_points", "require_vehicle_terrain"]

ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
START_TOLERANCE_M = 50.0  # farther from the mission's start, the first leg is not the checked one
_TELEMETRY = (mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, mavlink.MAVLINK_MSG_ID_MISSION_CURRENT,
              mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE)


def mode_name(vehicle: Vehicle, heartbeat: Message) -> str:
    """The vehicle's flight mode as its firmware names it (a number when unknown)."""
    name = PROFILES[vehicle.firmware].mode_name(int(heartbeat.custom_mode))
    if name is not None:
        return name
    return "AUTO" if heartbeat.base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED else "not AUTO"


def in_mission_mode(vehicle: Vehicle, heartbeat: Message) -> bool:
    """True when ``heartbeat`` reports the firmware's mission mode (generic: the AUTO flag)."""
    profile = PROFILES[vehicle.firmware]
    auto = profile.start.auto_mode
    if auto is None:
        return bool(heartbeat.base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED)
    return profile.mode_params(int(heartbeat.custom_mode)) == profile.mode_params(auto)


def _set_mode(profile: FirmwareProfile, custom_mode: int) -> tuple[int, ...]:
    """The DO_SET_MODE command (number and params) that selects ``custom_mode``."""
    return (mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            *profile.mode_params(custom_mode))


@dataclass(frozen=True, slots=True)
class Position:
    """A GLOBAL_POSITION_INT: time since boot (s), degrees, metres AMSL, metres above our
    DEM there (NaN without a DEM or off it), and when we received it on the link's clock
    (``received_s``; NaN unknown): one clock for several vehicles, whose boot times differ."""

    t_s: float
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    agl_m: float = math.nan
    received_s: float = math.nan


@dataclass(frozen=True, slots=True)
class FlightLog:
    """What a flight reported: reached seqs in order (duplicates removed), positions, whether
    it ended on the ground and disarmed (a LAND or RTL), the lowest AGL seen en route
    (between the first waypoint and the last, over our DEM; NaN if unknown) and the
    vehicle's STATUSTEXTs."""

    reached: tuple[int, ...]
    positions: tuple[Position, ...]
    landed: bool = False
    min_agl_m: float = math.nan
    texts: tuple[str, ...] = ()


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


def _position(msg: Message, terrain: Terrain | None, received_s: float = math.nan
              ) -> Position:
    """A GLOBAL_POSITION_INT as a Position, with its AGL over ``terrain``."""
    lat, lon, alt = msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000
    agl = math.nan if terrain is None else alt - terrain.height_at(lat, lon)
    return Position(msg.time_boot_ms / 1000, lat, lon, alt, agl, received_s)


@dataclass
class _Watch:
    """What the flight loop has observed so far (only what the vehicle said), in order."""

    vehicle: Vehicle
    terrain: Terrain | None
    clock: Callable[[], float] | None = None  # stamps each position as received
    reached: list[int] = field(default_factory=list)
    positions: list[Position] = field(default_factory=list)
    texts: list[str] = field(default_factory=list)
    timeline: list[int | Position] = field(default_factory=list)  # seqs reached, positions
    heartbeat: Message | None = None
    heard_at: float = -math.inf
    finished_at: float | None = None
    landed: bool = False
    started: bool = False  # a HEARTBEAT has shown the vehicle armed in its mission mode
    begun_at: float = math.inf  # when the start commands were all accepted
    on_last: bool = False  # MISSION_CURRENT (or the items reached) got to the last item
    ground: bool | None = None  # EXTENDED_SYS_STATE: on the ground (None: never sent)
    disarmed_at: float | None = None  # disarmed on the last item, not yet seen on the ground

    @property
    def armed(self) -> bool:
        return self.heartbeat is not None and bool(self.heartbeat.base_mode & ARMED)

    def position(self, msg: Message) -> Position:
        pos = _position(msg, self.terrain,
                        math.nan if self.clock is None else self.clock())
        self.positions.append(pos)
        self.timeline.append(pos)
        return pos

    def reach(self, seq: int) -> bool:
        """Record MISSION_ITEM_REACHED; False for PX4's repeats of the same item."""
        if self.reached and seq == self.reached[-1]:
            return False
        self.reached.append(seq)
        self.timeline.append(seq)
        return True

    def lowest_agl(self, first_wp: int, last_wp: int) -> float:
        """Lowest AGL heard after reaching ``first_wp`` and before reaching ``last_wp``."""
        low, flying = math.inf, False
        for event in self.timeline:
            if isinstance(event, int):
                if event == last_wp:
                    break
                flying = flying or event == first_wp
            elif flying and not math.isnan(event.agl_m):
                low = min(low, event.agl_m)
        return low if math.isfinite(low) else math.nan

    def state(self) -> str:
        """The last observed state, for messages: armed, mode, last item, position, AGL."""
        hb = self.heartbeat
        parts = []
        if hb is not None:
            armed = "armed" if self.armed else "disarmed"
            parts.append(f"last heard {armed} in {mode_name(self.vehicle, hb)}")
        parts.append(f"last item reached {self.reached[-1]}" if self.reached
                     else "no item reached")
        if self.positions:
            p = self.positions[-1]
            agl = "" if math.isnan(p.agl_m) else f", {p.agl_m:.0f} m above our DEM"
            parts.append(f"at {p.lat_deg:.6f}, {p.lon_deg:.6f}, {p.alt_amsl_m:.0f} m AMSL{agl}")
        if self.texts:
            parts.append(f"it last said {self.texts[-1]!r}")
        return "; ".join(parts)


def _start(link: VehicleLink, profile: FirmwareProfile, texts: queue.Queue[Message],
           ready_s: float, progress: ProgressFn | None) -> None:
    """Telemetry, then each firmware's way in: ArduPilot GUIDED, arm, AUTO, MISSION_START;
    PX4 mission mode (refused until its position is good, so retried), arm; generic arm,
    MISSION_START."""
    request_telemetry(link)
    start = profile.start
    if start.arm_mode is not None:
        _check(link.command(*_set_mode(profile, start.arm_mode)),
               f"switch to {profile.mode_name(start.arm_mode)}")
    mode = _set_mode(profile, start.auto_mode) if start.auto_mode is not None else None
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
                land_timeout_s: float = 120.0, terrain_check_s: float = 60.0) -> FlightLog:
    """Start the uploaded mission ``items`` (the wire list, as uploaded) and follow it.

    Asks for telemetry, arms when the vehicle is ready, starts the mission as its firmware
    needs (its profile's ``FlightStart``) and returns when the last item is reached; for a
    LAND or RTL once the vehicle is on the ground and disarmed (ArduPilot reports no
    MISSION_ITEM_REACHED for a final LAND), for a LOITER_UNLIM once it is loitering there
    (it never completes).
    Disarms and mode changes are judged from the first HEARTBEAT that shows the vehicle
    armed in its mission mode, so one sent before the start cannot end the flight.
    ``terrain`` gives the AGL of every position. A mission with terrain-frame items is
    started only once the vehicle reports terrain along all of it
    (``require_vehicle_terrain``, within ``terrain_check_s``).

    Raises
    ------
    OperationError
        The vehicle lacks terrain for a terrain-frame mission, refused to arm or start,
        disarmed or left the mission mode before the end, the link was silent for
        ``link_loss_s``, or the end was not reached within ``timeout_s``; the message says
        what was last observed.
    """
    vehicle = link.require_vehicle()
    last = items[-1].seq
    lands = items[-1].command in _LANDS
    watch = _Watch(vehicle, terrain, clock=link.clock)
    if any(i.positional and i.frame == FRAME_TERRAIN for i in items):
        require_vehicle_terrain(link, items, timeout_s=terrain_check_s, progress=progress)
    kinds = ("HEARTBEAT", "MISSION_ITEM_REACHED", "GLOBAL_POSITION_INT", "STATUSTEXT",
             "EXTENDED_SYS_STATE", "MISSION_CURRENT")
    with link.subscribe(*kinds) as inbox:
        try:
            with link.subscribe("STATUSTEXT") as texts:
                _start(link, PROFILES[vehicle.firmware], texts, arm_timeout_s, progress)
            _drain(inbox, watch)  # what was heard before the start says nothing of the flight
            watch.begun_at = link.clock()
            end = link.clock() + timeout_s
            watch.heard_at = link.clock()
            while not (watch.finished_at is not None and (watch.landed or not lands)):
                _check_deadlines(link.clock(), watch, end, timeout_s, link_loss_s,
                                 land_timeout_s, last)
                msg = link.next_message(inbox, 0.2)
                if msg is not None and is_from(msg, vehicle.peer):
                    _observe(msg, link.clock(), watch, items, progress)
        except KeyboardInterrupt:
            raise _interrupted(link, inbox, watch) from None
    waypoints = [i.seq for i in items if i.command == NAV_WAYPOINT and i.seq > 0]
    low = watch.lowest_agl(waypoints[0], waypoints[-1]) if waypoints else math.nan
    return FlightLog(tuple(watch.reached), tuple(watch.positions), watch.landed, low,
                     tuple(watch.texts))


def _interrupted(link: VehicleLink, inbox: queue.Queue[Message], watch: _Watch
                 ) -> Interrupted:
    """Ctrl-C: what the vehicle last said about itself, heard for up to a second more, so
    the operator knows whether it is still armed and flying without us."""
    end = link.clock() + 1.0
    try:
        while link.clock() < end:
            msg = link.next_message(inbox, end - link.clock())
            if msg is not None and is_from(msg, watch.vehicle.peer):
                _note(msg, watch)
    except (KeyboardInterrupt, OperationError):
        pass  # a second Ctrl-C, or the link died: say what we have
    if watch.heartbeat is None:
        now = "nothing heard from the vehicle yet: it may be armed"
    elif watch.armed:
        now = f"the vehicle is ARMED and flying its mission without us ({watch.state()})"
    else:
        now = f"the vehicle is disarmed ({watch.state()})"
    return Interrupted(f"interrupted while flying: {now}; its mission stays uploaded")


def _note(msg: Message, watch: _Watch) -> bool:
    """Record a message's facts (state, position, text, item reached) without judging the
    flight; False for what is not new (PX4's repeats of the same item reached)."""
    kind = msg.get_type()
    if kind == "HEARTBEAT":
        watch.heartbeat = msg
    elif kind == "GLOBAL_POSITION_INT":
        watch.position(msg)
    elif kind == "STATUSTEXT":
        watch.texts.append(msg.text)
    elif kind == "MISSION_ITEM_REACHED":
        return watch.reach(msg.seq)
    return True


def vehicle_position(link: VehicleLink, *, timeout_s: float = 5.0,
                     terrain: Terrain | None = None) -> Position | None:
    """The vehicle's GLOBAL_POSITION_INT (telemetry asked for first), or None when it sends
    none within ``timeout_s`` or reports 0, 0 (no position estimate yet)."""
    vehicle = link.require_vehicle()
    with link.subscribe("GLOBAL_POSITION_INT") as inbox:
        request_telemetry(link)
        end = link.clock() + timeout_s
        while (left := end - link.clock()) > 0:
            msg = link.next_message(inbox, left)
            if msg is not None and is_from(msg, vehicle.peer) and (msg.lat or msg.lon):
                return _position(msg, terrain)
    return None


def check_start_distance(position: Position | None, items: tuple[MissionItem, ...], *,
                         tolerance_m: float = START_TOLERANCE_M, force: bool = False
                         ) -> str | None:
    """Refuse (InputError) a vehicle farther than ``tolerance_m`` from the mission's start:
    it would fly an unchecked leg to the route. With ``force`` that is a warning instead.
    Returns the warning (also when its position is unknown), else None."""
    first = next((i for i in items if i.positional and (i.x or i.y)), None)
    if first is None:
        return None
    if position is None:
        return ("the vehicle sent no position: cannot tell whether it stands at the "
                "mission's start")
    away = _horizontal_m(position, first)
    if away <= tolerance_m:
        return None
    problem = (f"the vehicle is {away:,.0f} m from the mission's start ({first.lat_deg:.6f}, "
               f"{first.lon_deg:.6f}; it is at {position.lat_deg:.6f}, "
               f"{position.lon_deg:.6f}), more than {tolerance_m:g} m: its way to the route "
               "is not a leg we checked")
    if force:
        return f"--force: {problem}"
    raise InputError(f"{problem} (move it, plan from where it is, or --force)",
                     field="connect")


def _drain(inbox: queue.Queue[Message], watch: _Watch) -> None:
    """Drop the messages heard while starting, keeping what the vehicle said."""
    while True:
        try:
            msg = inbox.get_nowait()
        except queue.Empty:
            return
        if msg.get_type() == "STATUSTEXT":
            watch.texts.append(msg.text)


def _check_deadlines(now: float, watch: _Watch, end: float, timeout_s: float,
                     link_loss_s: float, land_timeout_s: float, last: int) -> None:
    if watch.disarmed_at is not None and now - watch.disarmed_at > _STALE_S:
        raise OperationError(f"the vehicle disarmed in the air (EXTENDED_SYS_STATE) before "
                             f"the end; {watch.state()}", stage="fly", result="DISARMED")
    if watch.finished_at is not None and now - watch.finished_at > land_timeout_s:
        raise OperationError(f"item {last} reached but the vehicle has not landed and disarmed "
                             f"within {land_timeout_s:g} s; {watch.state()}", stage="fly",
                             result="TIMEOUT")
    if watch.finished_at is None and now > end:
        raise OperationError(f"item {last} not reached within {timeout_s:g} s; "
                             f"{watch.state()}", stage="fly", result="TIMEOUT")
    if now - watch.heard_at > link_loss_s:
        raise OperationError(f"lost the link: no HEARTBEAT for {link_loss_s:g} s; "
                             f"{watch.state()}", stage="fly", result="LINK_LOST")


_LANDS = frozenset({NAV_LAND, NAV_VTOL_LAND, NAV_RETURN_TO_LAUNCH})
_LOITER_RADIUS_M = 10.0  # "loitering at the last item": this close, horizontally
_STALE_S = 2.0  # a HEARTBEAT from before the start can still arrive this late


def _observe(msg: Message, now: float, watch: _Watch, items: tuple[MissionItem, ...],
             progress: ProgressFn | None) -> None:
    fresh = _note(msg, watch)
    kind = msg.get_type()
    last = items[-1]
    if kind == "HEARTBEAT":
        watch.heard_at = now
        _judge_heartbeat(msg, now, watch, last)
    elif kind == "GLOBAL_POSITION_INT":
        if last.command == NAV_LOITER_UNLIM and watch.on_last and _over(watch, last):
            watch.finished_at = watch.finished_at or now  # it loiters there for good
        _report_flight(progress, watch, items)
    elif kind == "EXTENDED_SYS_STATE":
        watch.ground = msg.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
        if watch.ground and watch.disarmed_at is not None:
            _landed(watch, now)
    elif kind == "MISSION_CURRENT":
        watch.on_last = watch.on_last or (watch.started and msg.seq == last.seq)
    elif kind == "MISSION_ITEM_REACHED" and fresh:
        if len(items) > 1 and msg.seq == items[-2].seq:
            watch.on_last = True  # on to the last item (MISSION_CURRENT may not be streamed)
        if msg.seq == last.seq:
            watch.on_last = True
            watch.finished_at = watch.finished_at or now
        _report_flight(progress, watch, items)


def _judge_heartbeat(msg: Message, now: float, watch: _Watch, last: MissionItem) -> None:
    if not watch.started:
        watch.started = watch.armed and in_mission_mode(watch.vehicle, msg)
        if not watch.started and not watch.armed and now - watch.begun_at > _STALE_S:
            raise OperationError(f"the vehicle disarmed as the mission started; "
                                 f"{watch.state()}", stage="fly", result="DISARMED")
        return
    if watch.armed:
        if watch.finished_at is None and not in_mission_mode(watch.vehicle, msg):
            raise OperationError(f"the vehicle left its mission mode; {watch.state()}: "
                                 "take control", stage="fly", result="MODE")
        return
    if last.command in _LANDS and watch.on_last:
        if watch.ground is not False:
            _landed(watch, now)
        else:  # its last EXTENDED_SYS_STATE said in the air: wait for the next one
            watch.disarmed_at = watch.disarmed_at or now
        return
    raise OperationError(f"the vehicle disarmed before the end; {watch.state()}",
                         stage="fly", result="DISARMED")


def _landed(watch: _Watch, now: float) -> None:
    """The LAND (or RTL) ended in a disarm on the ground: EXTENDED_SYS_STATE says so, or the
    vehicle never sends it (then the disarm during the last item must do)."""
    watch.finished_at = watch.finished_at or now
    watch.landed = True
    watch.disarmed_at = None


def _over(watch: _Watch, item: MissionItem) -> bool:
    return _horizontal_m(watch.positions[-1], item) <= max(_LOITER_RADIUS_M, item.param2)


def _horizontal_m(p: Position, item: MissionItem) -> float:
    """Ground distance from position ``p`` to a positional item (local flat frame)."""
    north, east = local_radii_m(p.lat_deg)
    return math.hypot(math.radians(item.lat_deg - p.lat_deg) * north,
                      math.radians(item.lon_deg - p.lon_deg) * east)


def _report_flight(progress: ProgressFn | None, watch: _Watch,
                   items: tuple[MissionItem, ...]) -> None:
    """Items reached, and from the last position the distance to the next item and AGL."""
    if progress is None:
        return
    notes = []
    if watch.positions:
        p = watch.positions[-1]
        after = watch.reached[-1] if watch.reached else -1
        ahead = [i for i in items if i.seq > after and i.positional and (i.x or i.y)]
        if ahead:
            notes.append(f"{_horizontal_m(p, ahead[0]):.0f} m to item {ahead[0].seq}")
        if not math.isnan(p.agl_m):
            notes.append(f"{p.agl_m:.0f} m AGL")
    report(progress, ProgressEvent("fly", len(watch.reached), items[-1].seq + 1 - items[0].seq,
                                   seq=watch.reached[-1] if watch.reached else None,
                                   info=", ".join(notes) or None))


TERRAIN_CHECK_STEP_M = 1000.0
"""Along a terrain-frame leg, a TERRAIN_CHECK at least this often: ArduPilot's grid blocks
are 2.4 x 2.8 km at its default 100 m spacing, so no block a leg crosses goes unchecked."""


@dataclass(frozen=True, slots=True)
class TerrainCheck:
    """The vehicle had terrain at all ``points`` checked; its last TERRAIN_REPORT said
    ``pending`` blocks still missing (0: all it wants is loaded) and ``loaded``."""

    points: int
    pending: int
    loaded: int


def terrain_check_points(items: tuple[MissionItem, ...], *,
                         step_m: float = TERRAIN_CHECK_STEP_M) -> dict[tuple[int, int], int]:
    """Where to TERRAIN_CHECK a mission: every terrain-frame item's position, and points
    along the leg into it at most ``step_m`` apart; (lat_e7, lon_e7) -> the item's seq."""
    points: dict[tuple[int, int], int] = {}
    before: MissionItem | None = None
    for item in items:
        if not (item.positional and (item.x or item.y)):
            continue
        if item.frame == FRAME_TERRAIN:
            if before is not None:
                north, east = local_radii_m(item.lat_deg)
                length = math.hypot(math.radians(item.lat_deg - before.lat_deg) * north,
                                    math.radians(item.lon_deg - before.lon_deg) * east)
                n = math.ceil(length / step_m)
                for k in range(1, n):
                    t = k / n
                    points.setdefault((round(before.x + t * (item.x - before.x)),
                                       round(before.y + t * (item.y - before.y))), item.seq)
            points.setdefault((item.x, item.y), item.seq)
        before = item
    return points


def require_vehicle_terrain(link: VehicleLink, items: tuple[MissionItem, ...], *,
                            timeout_s: float = 60.0, retry_s: float = 1.0,
                            progress: ProgressFn | None = None) -> TerrainCheck:
    """TERRAIN_CHECK the mission's terrain-frame points (``terrain_check_points``) until the
    vehicle's TERRAIN_REPORT for each says it has terrain there (``spacing`` not 0), then
    until it reports nothing pending (or ``timeout_s`` ends: blocks it wants beside the
    route may be ones no one can serve).

    A vehicle flying heights above its own terrain without terrain there falls back on
    extrapolation or a failsafe, never on our DEM; so this is checked before arming.
    Raises OperationError (stage ``terrain``) naming the items still without terrain.
    """
    vehicle = link.require_vehicle()
    missing = terrain_check_points(items)
    total, pending, loaded = len(missing), -1, 0
    end = link.clock() + timeout_s
    ask_at = -math.inf
    with link.subscribe("TERRAIN_REPORT") as inbox:
        while missing or pending != 0:
            now = link.clock()
            if now >= end:
                if missing:
                    raise _no_terrain(missing, pending, timeout_s)
                break
            if now >= ask_at:
                ask_at = now + retry_s
                for lat, lon in missing or list(terrain_check_points(items))[:1]:
                    link.send(mavlink.MAVLink_terrain_check_message(lat, lon))
            msg = link.next_message(inbox, 0.1)
            if msg is None or not is_from(msg, vehicle.peer):
                continue
            pending, loaded = int(msg.pending), int(msg.loaded)
            if msg.spacing:
                missing.pop((int(msg.lat), int(msg.lon)), None)
            report(progress, ProgressEvent(
                "terrain", total - len(missing), total,
                info=f"vehicle terrain: {pending} blocks pending, {loaded} loaded"))
    return TerrainCheck(total, max(pending, 0), loaded)


def _no_terrain(missing: dict[tuple[int, int], int], pending: int,
                timeout_s: float) -> OperationError:
    seqs = sorted(set(missing.values()))
    lat, lon = next(iter(missing))
    if pending < 0:
        why = ("it answered no TERRAIN_CHECK: it does not take terrain over MAVLink "
               "(ArduPilot with TERRAIN_ENABLE=1 does)")
    else:
        why = (f"no terrain at {len(missing)} point(s), first {lat / 1e7:.6f}, "
               f"{lon / 1e7:.6f} (its report: {pending} blocks pending; outside our DEM "
               "or a void?)")
    return OperationError(f"not flying a terrain-frame mission over ground the vehicle does "
                          f"not know: after {timeout_s:g} s {why}; legs into item(s) "
                          f"{', '.join(map(str, seqs))}", stage="terrain", result="NO_TERRAIN")
