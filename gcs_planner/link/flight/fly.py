"""Fly an uploaded mission as a ground station does, and watch it to the end: the flight's
machines run through the link's one receive loop (``VehicleLink.run``), nothing else here
reads the link."""

from __future__ import annotations

import contextlib
import queue

from gcs_planner.errors import Interrupted, OperationError
from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.flight.machine import Step
from gcs_planner.link.flight.mission import FlightMachine
from gcs_planner.link.flight.phases import WatchState
from gcs_planner.link.flight.ready import ReadyMachine
from gcs_planner.link.flight.record import FlightRecord
from gcs_planner.link.flight.start import arm_step, check_start_item
from gcs_planner.link.flight.state import FlightLog, OnAlarm, WatchOptions
from gcs_planner.link.flight.steps import COMMAND_TIMEOUTS, TelemetryRequest
from gcs_planner.link.mav import Message
from gcs_planner.link.vehicle_terrain import require_vehicle_terrain
from gcs_planner.mission.commands import FRAME_TERRAIN
from gcs_planner.mission.items import MissionItem
from gcs_planner.progress import ProgressFn
from gcs_planner.terrain.dem import Terrain

__all__ = ["fly_mission", "wait_ready_to_fly", "request_telemetry", "arm_when_ready"]

_START_S = 90.0  # every start command's re-sends, the telemetry request, the item to fly from
_LISTEN_S = 1.0  # after Ctrl-C: what the vehicle says of itself, heard this long


def request_telemetry(link: VehicleLink, *, position_hz: float = 5.0) -> None:
    """Ask for positions, the current item and the landed state (``TelemetryRequest``)."""
    machine = TelemetryRequest(link.require_vehicle().peer, position_hz=position_hz, me=link.me)
    link.run(machine, wait_s=4 * COMMAND_TIMEOUTS.ack_s * 3).result()


def wait_ready_to_fly(link: VehicleLink, *, timeout_s: float = 120.0,
                      progress: ProgressFn | None = None, ekf_wait_s: float = 3.0) -> None:
    """Return once the vehicle has the position estimate arming needs, without arming it
    (``ReadyMachine``). A fleet waits for this before its departure clock starts: on
    ArduCopter SITL the holds otherwise ran out while the vehicles waited for GPS, and they
    all armed together. Raises OperationError (NOT_READY) when not ready within
    ``timeout_s``."""
    machine = ReadyMachine(link.require_vehicle().peer, timeout_s=timeout_s,
                           ekf_wait_s=ekf_wait_s, progress=progress, me=link.me)
    link.run(machine, wait_s=timeout_s + 10.0).result()


def arm_when_ready(link: VehicleLink, texts: queue.Queue[Message] | None = None, *,
                   timeout_s: float, progress: ProgressFn | None = None,
                   retry_s: float = 1.0) -> None:
    """ARM, retried every ``retry_s`` until accepted; meanwhile the vehicle's reason (its
    latest STATUSTEXT, e.g. "Arm: Need Position Estimate") goes to ``progress``. ``texts``:
    STATUSTEXTs heard before (a ``subscribe`` queue), whose latest is the reason until the
    vehicle says another. Raises OperationError with that reason when ``timeout_s``
    passes."""
    reason = ""
    while texts is not None and not texts.empty():
        reason = texts.get_nowait().text
    machine = arm_step(link.require_vehicle().peer, timeout_s=timeout_s, progress=progress,
                       retry_s=retry_s, reason=reason, me=link.me)
    link.run(machine, wait_s=timeout_s + 4 * COMMAND_TIMEOUTS.ack_s * 2).result()


def fly_mission(link: VehicleLink, items: tuple[MissionItem, ...], *, timeout_s: float,
                progress: ProgressFn | None = None, terrain: Terrain | None = None,
                arm_timeout_s: float = 60.0, link_loss_s: float = 5.0,
                land_timeout_s: float = 120.0, terrain_check_s: float = 60.0,
                start_item: int | None = None, on_alarm: OnAlarm = "loiter",
                required_clearance_m: float | None = None, alarm_margin_m: float = 10.0,
                stall_s: float = 30.0, ground_contact_m: float = 2.0) -> FlightLog:
    """Start the uploaded mission ``items`` (the wire list, as uploaded) and follow it.

    Asks for telemetry, arms when the vehicle is ready, starts the mission as its firmware
    needs (its profile's ``FlightStart``: ``StartMachine``) and returns when the last item
    is reached; for a LAND or RTL once the vehicle is on the ground and disarmed (ArduPilot
    reports no MISSION_ITEM_REACHED for a final LAND), for a LOITER_UNLIM once it is
    loitering there (it never completes). Disarms and mode changes are judged from the
    first HEARTBEAT that shows the vehicle armed in its mission mode, so one sent before
    the start cannot end the flight. ``terrain`` gives the AGL of every position. A mission
    with terrain-frame items is started only once the vehicle reports terrain along all of
    it (``require_vehicle_terrain``, within ``terrain_check_s``).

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
    takeoff is complete; a vehicle in the air (``AirborneCheck``), a PX4 or a generic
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
    Interrupted
        Ctrl-C: says whether the vehicle is still armed and flying without us.
    """
    vehicle = link.require_vehicle()
    options = WatchOptions(timeout_s, link_loss_s, land_timeout_s, stall_s, ground_contact_m,
                           alarm_margin_m, required_clearance_m, on_alarm)
    check_start_item(items, start_item, vehicle.profile)
    if any(i.positional and i.frame == FRAME_TERRAIN for i in items):
        require_vehicle_terrain(link, items, timeout_s=terrain_check_s, progress=progress)
    machine = FlightMachine(vehicle, items, options, ready_s=arm_timeout_s, terrain=terrain,
                            start_item=start_item, heartbeat=link.heartbeats.get(vehicle.peer),
                            legacy_set_current=vehicle.peer in link.legacy_set_current,
                            progress=progress, me=link.me)
    longest = (2 * arm_timeout_s + _START_S + timeout_s + land_timeout_s + link_loss_s
               + 2 * options.verify_s)
    try:
        link.run(machine, wait_s=longest)
    except KeyboardInterrupt:
        raise _interrupted(link, machine) from None
    finally:
        started = machine.started
        if started is not None and started.legacy_set_current:
            link.legacy_set_current.add(vehicle.peer)
    return machine.result()


class _Listen(Step[None]):
    """What the vehicle says of itself for ``listen_s``, into ``record``."""

    def __init__(self, record: FlightRecord, listen_s: float) -> None:
        super().__init__(record.vehicle.peer)
        self.record, self.listen_s, self._until = record, listen_s, 0.0

    def _begin(self, now: float) -> list[Message]:
        self._until = now + self.listen_s
        return []

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        self.record.note(msg, now)
        return []

    def _on_tick(self, now: float) -> list[Message]:
        if now >= self._until:
            self._finish(None)
        return []


def _interrupted(link: VehicleLink, machine: FlightMachine) -> Interrupted:
    """Ctrl-C: what the vehicle last said about itself, heard for up to a second more, so
    the operator knows whether it is still armed and flying without us."""
    watch = machine.watch
    last = link.heartbeats.get(watch.vehicle.peer)
    if watch.heartbeat is None and last is not None:
        watch.note(last, link.clock())
    if watch.state is WatchState.IDLE:  # interrupted while starting: what it said then
        watch.texts.extend(machine.starting.texts)
    # a second Ctrl-C, or the link died: say what we have
    with contextlib.suppress(KeyboardInterrupt, OperationError):
        link.run(_Listen(watch, _LISTEN_S), wait_s=_LISTEN_S)
    if watch.heartbeat is None:
        now = "nothing heard from the vehicle yet: it may be armed"
    elif watch.armed:
        now = f"the vehicle is ARMED and flying its mission without us ({watch.state_text()})"
    else:
        now = f"the vehicle is disarmed ({watch.state_text()})"
    return Interrupted(f"interrupted while flying: {now}; its mission stays uploaded")
