"""The start of a flight as one machine: telemetry, the item to fly from, mode, arming and
the mission's start, in the order the vehicle's firmware needs.

Real autopilots need more than "arm, AUTO": ArduPilot sends no position on a link that has
not asked for it, refuses to arm until its checks pass (saying why in STATUSTEXT), and in
AUTO on the ground with zero throttle does not take off and disarms again unless the ground
station sends MAV_CMD_MISSION_START. So each firmware's ``FlightStart`` gives the steps:
ArduPilot GUIDED, arm, AUTO, MISSION_START; PX4 mission mode (refused until its position is
good, so retried), arm; generic arm, MISSION_START.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Protocol

from gcs_planner.errors import InputError, OperationError
from gcs_planner.link.connection import Vehicle
from gcs_planner.link.control import SetCurrentMachine
from gcs_planner.link.flight.machine import Step
from gcs_planner.link.flight.modes import set_mode_command
from gcs_planner.link.flight.phases import jumps_after_takeoff
from gcs_planner.link.flight.state import NAV_LAST
from gcs_planner.link.flight.steps import AirborneCheck, Checked, TelemetryRequest, UntilAccepted
from gcs_planner.link.mav import GCS, Message, Peer, mavlink
from gcs_planner.link.transfer import Transfer
from gcs_planner.mission.commands import command_name
from gcs_planner.mission.items import MissionItem
from gcs_planner.progress import ProgressFn
from gcs_planner.vehicles.profile import FirmwareProfile

__all__ = ["Started", "StartMachine", "start_steps", "check_start_item", "arm_step"]


class _Running(Transfer, Protocol):
    @property
    def error(self) -> OperationError | None: ...


@dataclass(frozen=True, slots=True)
class Started:
    """What the start found: the vehicle was already in the air, what it said meanwhile
    (STATUSTEXT, in order), and whether making the start item current needed the legacy
    MISSION_SET_CURRENT (None: no item was set)."""

    airborne: bool
    texts: tuple[str, ...]
    legacy_set_current: bool | None


def arm_step(vehicle: Peer, *, timeout_s: float, progress: ProgressFn | None = None,
             retry_s: float = 1.0, reason: str = "", me: Peer = GCS) -> UntilAccepted:
    """ARM, retried every ``retry_s`` until accepted, for up to ``timeout_s``."""
    return UntilAccepted(vehicle, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, (1.0,), "arm",
                         timeout_s=timeout_s, retry_s=retry_s, progress=progress,
                         reason=reason, me=me)


def start_steps(vehicle: Peer, profile: FirmwareProfile, *, ready_s: float,
                progress: ProgressFn | None = None, me: Peer = GCS) -> list[Step[None]]:
    """The mode, arming and start commands of ``profile.start``, in order; mission mode
    (PX4) and arming are retried for up to ``ready_s`` while the vehicle refuses."""
    start = profile.start
    steps: list[Step[None]] = []
    if start.arm_mode is not None:
        steps.append(Checked(vehicle, *_split(set_mode_command(profile, start.arm_mode)),
                             f"switch to {profile.mode_name(start.arm_mode)}", me=me))
    mode = (_split(set_mode_command(profile, start.auto_mode))
            if start.auto_mode is not None else None)
    if mode is not None and not start.mission_start:  # PX4: mission mode first, then arm
        steps.append(UntilAccepted(vehicle, *mode, "enter mission mode", timeout_s=ready_s,
                                   progress=progress, me=me))
    steps.append(arm_step(vehicle, timeout_s=ready_s, progress=progress, me=me))
    if mode is not None and start.mission_start:
        steps.append(Checked(vehicle, *mode, "switch to AUTO", me=me))
    if start.mission_start:
        steps.append(Checked(vehicle, mavlink.MAV_CMD_MISSION_START, (0.0, 0.0),
                             "start the mission", me=me))
    return steps


def _split(command: tuple[int, ...]) -> tuple[int, tuple[float, ...]]:
    return command[0], tuple(map(float, command[1:]))


def check_start_item(items: tuple[MissionItem, ...], start_item: int | None,
                     profile: FirmwareProfile) -> None:
    """Raise InputError (nothing sent) unless ``start_item`` is a navigation item of
    ``items`` (None: the first)."""
    if start_item is None:
        return
    item = next((i for i in items if i.seq == start_item), None)
    body = [i.seq for i in items if i.seq >= profile.seq_offset]
    if item is None or item.seq < profile.seq_offset:
        raise InputError(f"item {start_item} is not in the mission (items {body[0]}-"
                         f"{body[-1]})", field="from_item")
    if item.command > NAV_LAST:
        raise InputError(f"item {start_item} is {command_name(item.command)}, not a "
                         "navigation item: name the waypoint to fly to", field="from_item")


class StartMachine(Step[Started]):
    """Telemetry asked for (``TelemetryRequest``); with a ``start_item``, whether the vehicle
    is in the air (``AirborneCheck`` from ``heartbeat``, its latest) and, unless the watch
    sets it after the takeoff (``jumps_after_takeoff``), that item made current (verified
    by MISSION_CURRENT; ``legacy_set_current`` for a vehicle known to need the old
    message); then ``start_steps``. Fails with the first step's error."""

    def __init__(self, vehicle: Vehicle, items: tuple[MissionItem, ...], *,
                 ready_s: float, start_item: int | None = None,
                 heartbeat: Message | None = None, legacy_set_current: bool = False,
                 progress: ProgressFn | None = None, me: Peer = GCS) -> None:
        super().__init__(vehicle.peer, me=me)
        self.items = items
        self.profile = vehicle.profile
        self.ready_s, self.start_item, self.heartbeat = ready_s, start_item, heartbeat
        self.legacy, self.progress = legacy_set_current, progress
        self.texts: list[str] = []
        self.airborne = False
        self.legacy_used: bool | None = None
        self._plan = self._steps()
        self.step: _Running | None = None

    def _steps(self) -> Iterator[_Running]:
        """The steps in order; each is finished when the next is asked for."""
        yield TelemetryRequest(self.vehicle, me=self.me)
        if self.start_item is not None:
            check = AirborneCheck(self.vehicle, self.heartbeat, me=self.me)
            yield check
            self.airborne = check.result()
            if not jumps_after_takeoff(self.items, self.profile, self.start_item,
                                       airborne=self.airborne):
                jump = SetCurrentMachine(self.vehicle, self.start_item, me=self.me,
                                         legacy=self.legacy)
                yield jump
                self.legacy_used = bool(jump.result())
        yield from start_steps(self.vehicle, self.profile, ready_s=self.ready_s,
                               progress=self.progress, me=self.me)

    def _begin(self, now: float) -> list[Message]:
        return self._advance(now)

    def _advance(self, now: float) -> list[Message]:
        """The next step once the current one is done (or the start's end)."""
        out: list[Message] = []
        while self.step is None or self.step.done:
            if self.step is not None and self.step.error is not None:
                self._fail(self.step.error)
                return out
            self.step = next(self._plan, None)
            if self.step is None:
                self._finish(Started(self.airborne, tuple(self.texts), self.legacy_used))
                return out
            out += self.step.start(now)
        return out

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        kind = msg.get_type()
        if kind == "STATUSTEXT":
            self.texts.append(msg.text)
        elif kind == "HEARTBEAT":
            self.heartbeat = msg
        assert self.step is not None
        return self.step.on_message(msg, now) + self._advance(now)

    def _on_tick(self, now: float) -> list[Message]:
        assert self.step is not None
        return self.step.on_tick(now) + self._advance(now)
