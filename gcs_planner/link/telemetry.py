"""Read what a vehicle says about itself: the messages a ground station reads before acting.

``read_state`` asks once for each message (MAV_CMD_REQUEST_MESSAGE, which ArduPilot SITL
answers at once; streams by SET_MESSAGE_INTERVAL / REQUEST_DATA_STREAM for a vehicle that
does not) and listens long enough to hear every other ground station's 1 Hz HEARTBEAT, so a
duplicate GCS system id is seen. ``StateCollector`` turns the messages into a
``preflight.VehicleState``; it is fed by the receive loop's subscriber queue and holds no
socket or clock.
"""

from __future__ import annotations

import math
import queue
from collections.abc import Callable, Iterator

from gcs_planner.errors import OperationError
from gcs_planner.link.connection import NOT_VEHICLES, VehicleLink
from gcs_planner.link.flight.modes import ARMED, mode_name
from gcs_planner.link.mav import Message, Peer, command_long, is_from, mavlink
from gcs_planner.preflight import VehicleState
from gcs_planner.progress import ProgressEvent, ProgressFn, report

__all__ = ["StateCollector", "read_state", "watch_states", "STATE_MESSAGES", "request_streams",
           "state_messages"]

STATE_MESSAGES = ("HEARTBEAT", "SYS_STATUS", "EKF_STATUS_REPORT", "ESTIMATOR_STATUS",
                  "GPS_RAW_INT", "GLOBAL_POSITION_INT", "HOME_POSITION", "BATTERY_STATUS",
                  "EXTENDED_SYS_STATE", "MISSION_CURRENT")
_ASKED = ("SYS_STATUS", "GPS_RAW_INT", "GLOBAL_POSITION_INT", "HOME_POSITION",
          "BATTERY_STATUS", "EXTENDED_SYS_STATE", "MISSION_CURRENT")
# EKF_STATUS_REPORT and ESTIMATOR_STATUS share these bit values (ATTITUDE, VELOCITY_HORIZ,
# POS_HORIZ_ABS, POS_VERT_ABS; CONST_POS_MODE 128; UNINITIALIZED 1024 on ArduPilot).
_EKF_NEEDED = (mavlink.EKF_ATTITUDE | mavlink.EKF_VELOCITY_HORIZ | mavlink.EKF_POS_HORIZ_ABS
               | mavlink.EKF_POS_VERT_ABS)
MIN_LISTEN_S = 1.2  # over one 1 Hz GCS heartbeat period


def _enum_name(enum: str, value: int, prefix: str) -> str:
    entry = mavlink.enums[enum].get(value)
    return entry.name.removeprefix(prefix) if entry else str(value)


def message_id(name: str) -> int:
    return int(getattr(mavlink, f"MAVLINK_MSG_ID_{name}"))


class StateCollector:
    """The latest of each ``STATE_MESSAGES`` from ``vehicle``, and the other systems heard.

    ``mode_of`` names a HEARTBEAT's flight mode (the firmware's own names).
    """

    def __init__(self, vehicle: Peer, me: Peer, mode_of: Callable[[Message], str]) -> None:
        self.vehicle, self.me, self.mode_of = vehicle, me, mode_of
        self.latest: dict[str, Message] = {}
        self.gcs: set[int] = set()
        self.vehicles: set[int] = set()

    def on_message(self, msg: Message) -> None:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.type == mavlink.MAV_TYPE_GCS:
                self.gcs.add(msg.get_srcSystem())
            elif msg.type not in NOT_VEHICLES and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID:
                self.vehicles.add(msg.get_srcSystem())
        if is_from(msg, self.vehicle) or (kind == "HOME_POSITION"
                                          and msg.get_srcSystem() == self.vehicle.system):
            self.latest[kind] = msg

    def missing(self, wanted: tuple[str, ...]) -> list[str]:
        return [name for name in wanted if name not in self.latest]

    def state(self) -> VehicleState:
        """What has been heard so far (``HEARTBEAT`` must have been)."""
        got = self.latest
        hb = got["HEARTBEAT"]
        values: dict[str, object] = {}
        if (gps := got.get("GPS_RAW_INT")) is not None:
            values.update(gps_fix=int(gps.fix_type), satellites=_known(gps.satellites_visible,
                                                                        255))
        if (pos := got.get("GLOBAL_POSITION_INT")) is not None and (pos.lat or pos.lon):
            values.update(lat_deg=pos.lat / 1e7, lon_deg=pos.lon / 1e7,
                          alt_amsl_m=pos.alt / 1000, relative_alt_m=pos.relative_alt / 1000)
        if (home := got.get("HOME_POSITION")) is not None:
            values["home"] = (home.latitude / 1e7, home.longitude / 1e7, home.altitude / 1000)
        values.update(_battery(got.get("BATTERY_STATUS"), got.get("SYS_STATUS")))
        values.update(_estimator(got.get("EKF_STATUS_REPORT"), got.get("ESTIMATOR_STATUS")))
        if (ext := got.get("EXTENDED_SYS_STATE")) is not None:
            landed = int(ext.landed_state)
            if landed != mavlink.MAV_LANDED_STATE_UNDEFINED:
                values["in_air"] = landed != mavlink.MAV_LANDED_STATE_ON_GROUND
            values["landed_state"] = _enum_name("MAV_LANDED_STATE", landed, "MAV_LANDED_STATE_")
        if (current := got.get("MISSION_CURRENT")) is not None:
            values["mission_current"] = int(current.seq)
            total = getattr(current, "total", 0)
            values["mission_total"] = None if total in (0, 0xFFFF) else int(total)
        return VehicleState(
            system=self.vehicle.system, component=self.vehicle.component,
            autopilot=_enum_name("MAV_AUTOPILOT", hb.autopilot, "MAV_AUTOPILOT_"),
            mav_type=int(hb.type), mav_type_name=_enum_name("MAV_TYPE", hb.type, "MAV_TYPE_"),
            armed=bool(hb.base_mode & ARMED), mode=self.mode_of(hb),
            system_status=_enum_name("MAV_STATE", hb.system_status, "MAV_STATE_"),
            gcs_sysid=self.me.system, other_gcs=tuple(sorted(self.gcs)),
            vehicles=tuple(sorted(self.vehicles)), heard=tuple(sorted(got)),
            **values)  # type: ignore[arg-type]


def _known(value: int, unknown: int) -> int | None:
    return None if value == unknown else int(value)


def _battery(battery: Message | None, status: Message | None) -> dict[str, float | None]:
    """Charge and voltage: BATTERY_STATUS (first cell voltage sum), else SYS_STATUS; -1 or
    UINT16_MAX mean unknown."""
    pct: float | None = None
    volts: float | None = None
    if battery is not None:
        pct = None if battery.battery_remaining < 0 else float(battery.battery_remaining)
        cells = [v for v in battery.voltages if v != 0xFFFF]
        volts = sum(cells) / 1000 if cells else None
    if status is not None:
        if pct is None and status.battery_remaining >= 0:
            pct = float(status.battery_remaining)
        if volts is None and status.voltage_battery not in (0xFFFF, 0):
            volts = status.voltage_battery / 1000
    return {"battery_pct": pct, "voltage_v": volts}


def _estimator(ekf: Message | None, estimator: Message | None) -> dict[str, object]:
    msg = ekf if ekf is not None else estimator
    if msg is None:
        return {}
    flags = int(msg.flags)
    missing = [name for bit, name in ((mavlink.EKF_ATTITUDE, "attitude"),
                                      (mavlink.EKF_VELOCITY_HORIZ, "velocity"),
                                      (mavlink.EKF_POS_HORIZ_ABS, "horizontal position"),
                                      (mavlink.EKF_POS_VERT_ABS, "vertical position"))
               if not flags & bit]
    const_pos = bool(flags & mavlink.EKF_CONST_POS_MODE)
    ok = not missing and not const_pos and not (ekf is not None and flags
                                                 & mavlink.EKF_UNINITIALIZED)
    source = "EKF_STATUS_REPORT" if ekf is not None else "ESTIMATOR_STATUS"
    if ok:
        note = f"healthy ({source} flags 0x{flags:x})"
    else:
        lacks = ", ".join(missing) or ("constant position mode" if const_pos
                                       else "uninitialised")
        note = f"no {lacks} ({source} flags 0x{flags:x})" if missing else \
            f"{lacks} ({source} flags 0x{flags:x})"
    return {"ekf_ok": ok, "ekf_note": note}


def _ask(link: VehicleLink, names: list[str]) -> None:
    """MAV_CMD_REQUEST_MESSAGE for each of ``names`` (answers are not waited for: the
    message itself is the answer)."""
    target = link.require_vehicle().peer
    for name in names:
        link.send(command_long(target, mavlink.MAV_CMD_REQUEST_MESSAGE,
                               (float(message_id(name)),)))


def request_streams(link: VehicleLink, *, hz: float = 2.0) -> None:
    """Stream the state messages (for ``watch_states``): SET_MESSAGE_INTERVAL for each, and
    the older REQUEST_DATA_STREAM groups that carry them, as MAVProxy does."""
    vehicle = link.require_vehicle()
    for name in state_messages(link):
        link.send(command_long(vehicle.peer, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                               (float(message_id(name)), 1e6 / hz)))
    for stream in (mavlink.MAV_DATA_STREAM_POSITION, mavlink.MAV_DATA_STREAM_EXTENDED_STATUS,
                   mavlink.MAV_DATA_STREAM_EXTRA3):
        link.send(mavlink.MAVLink_request_data_stream_message(
            vehicle.peer.system, vehicle.peer.component, stream, max(1, round(hz)), 1))


def _collector(link: VehicleLink) -> StateCollector:
    vehicle = link.require_vehicle()
    collector = StateCollector(vehicle.peer, link.me, lambda hb: mode_name(vehicle, hb))
    for hb in list(link.heartbeats.values()):  # heard before we subscribed
        collector.on_message(hb)
    return collector


def state_messages(link: VehicleLink, *, full: bool = True) -> tuple[str, ...]:
    """The messages a state read waits for: all (before a flight, for ``status``) or only
    those that say whether it is flying and what (before a mission change)."""
    if not full:
        return ("EXTENDED_SYS_STATE", "MISSION_CURRENT")
    return (*_ASKED, link.require_vehicle().profile.telemetry.estimator)


def read_state(link: VehicleLink, *, wanted: tuple[str, ...] | None = None,
               timeout_s: float = 4.0, listen_s: float | None = None,
               progress: ProgressFn | None = None) -> VehicleState:
    """The vehicle's state: each of ``wanted`` (default ``state_messages``) asked for once
    and re-asked every second, until all came and the link has been open ``listen_s`` (so
    every other ground station's HEARTBEAT was heard), or ``timeout_s``; what never came
    stays None.

    Raises OperationError when the vehicle sent no HEARTBEAT at all.
    """
    wanted = state_messages(link) if wanted is None else wanted
    if listen_s is None:  # every other GCS heartbeat heard, and our probe over
        listen_s = max(link.probe_s, MIN_LISTEN_S)
    with link.subscribe(*STATE_MESSAGES) as inbox:
        collector = _collector(link)
        start = link.clock()
        listen_until = max(start, link.opened_at + listen_s)
        asked_at = -math.inf
        streamed = False
        while (now := link.clock()) - start < timeout_s:
            missing = collector.missing(wanted)
            if now >= listen_until and not missing:
                break
            if now - asked_at >= 1.0:
                _ask(link, missing)
                asked_at = now
                if now - start >= 2.0 and not streamed:  # no REQUEST_MESSAGE: streams
                    request_streams(link)
                    streamed = True
            report(progress, ProgressEvent("preflight", len(collector.latest),
                                           len(collector.latest) + len(missing),
                                           info="reading the vehicle's state"))
            _drain_into(link, inbox, collector, 0.1)
    if "HEARTBEAT" not in collector.latest:
        raise OperationError("the vehicle sent no HEARTBEAT while its state was read",
                             stage="preflight", result="LINK_LOST")
    return collector.state()


def _drain_into(link: VehicleLink, inbox: queue.Queue[Message], collector: StateCollector,
                wait_s: float) -> None:
    msg = link.next_message(inbox, wait_s)
    while msg is not None:
        collector.on_message(msg)
        try:
            msg = inbox.get_nowait()
        except queue.Empty:
            return


def watch_states(link: VehicleLink, *, period_s: float = 1.0, hz: float = 2.0
                 ) -> Iterator[VehicleState]:
    """A state every ``period_s`` from streamed messages, until the caller stops (Ctrl-C);
    raises OperationError when the vehicle has been silent for 5 s."""
    with link.subscribe(*STATE_MESSAGES) as inbox:
        collector = _collector(link)
        request_streams(link, hz=hz)
        heard_at = link.clock()
        due = link.clock()
        while True:
            before = collector.latest.get("HEARTBEAT")
            _drain_into(link, inbox, collector, 0.1)
            now = link.clock()
            if collector.latest.get("HEARTBEAT") is not before:
                heard_at = now
            if now - heard_at > 5.0:
                raise OperationError("no HEARTBEAT from the vehicle for 5 s", stage="status",
                                     result="LINK_LOST")
            if now >= due and "HEARTBEAT" in collector.latest:
                due = now + period_s
                yield collector.state()
