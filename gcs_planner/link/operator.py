"""Operator commands: change the flight mode, arm, disarm, each verified by a HEARTBEAT.

An accepted COMMAND_ACK only says the vehicle took the command; the proof is its next
HEARTBEAT showing the new mode or arming state (a mode can be left again at once, e.g. a
failsafe), so every command here waits for that HEARTBEAT and says what it showed.
"""

from __future__ import annotations

import queue
from dataclasses import dataclass

from gcs_planner.errors import InputError, OperationError
from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.flight_state import ARMED, mode_name, mode_table
from gcs_planner.link.mav import Message, is_from, mavlink, result_name
from gcs_planner.mission.profiles import PROFILES

__all__ = ["set_mode", "arm", "disarm", "Switched", "FORCE_DISARM_MAGIC"]

FORCE_DISARM_MAGIC = 21196.0  # COMPONENT_ARM_DISARM param2: disarm even in the air (spec)
_VERIFY_S = 3.0  # ArduPilot and PX4 send HEARTBEAT at 1 Hz: three chances


@dataclass(frozen=True, slots=True)
class Switched:
    """What a command changed, as the HEARTBEATs before and after showed it."""

    before: str
    after: str


def _heartbeat(link: VehicleLink, beats: queue.Queue[Message], timeout_s: float,
               want: str) -> Message:
    vehicle = link.require_vehicle()
    end = link.clock() + timeout_s
    while (left := end - link.clock()) > 0:
        msg = link.next_message(beats, left)
        if msg is not None and is_from(msg, vehicle.peer):
            return msg
    raise OperationError(f"no HEARTBEAT within {timeout_s:g} s to verify {want}",
                         stage="command", result="TIMEOUT")


def _refused(what: str, result: int, texts: queue.Queue[Message]) -> OperationError:
    said = []
    while True:
        try:
            said.append(texts.get_nowait().text)
        except queue.Empty:
            break
    why = f": the vehicle says {said[-1]!r}" if said else ""
    return OperationError(f"the vehicle refused to {what} ({result_name(result, 'MAV_RESULT')})"
                          f"{why}", stage="command", result=result_name(result, "MAV_RESULT"))


def _until(link: VehicleLink, beats: queue.Queue[Message], what: str, done: object,
           check: object) -> Message:
    """HEARTBEATs after the ACK until ``check(hb)`` holds, for ``_VERIFY_S``."""
    end = link.clock() + _VERIFY_S
    last = None
    while link.clock() < end:
        last = _heartbeat(link, beats, max(0.1, end - link.clock()), what)
        if check(last):  # type: ignore[operator]
            return last
    raise OperationError(f"the vehicle accepted the command to {what} but its HEARTBEAT "
                         f"still shows {done}", stage="command", result="NOT_VERIFIED")


def set_mode(link: VehicleLink, name: str) -> Switched:
    """Switch to the mode ``name`` (case-insensitive, from ``mode_table``) with
    DO_SET_MODE and verify it in a later HEARTBEAT.

    Raises InputError (nothing sent) for a name the vehicle does not have, naming those it
    has; OperationError when it refuses (with its STATUSTEXT) or does not switch.
    """
    vehicle = link.require_vehicle()
    table = mode_table(vehicle)
    wanted = name.strip().upper()
    if wanted not in table:
        modes = ", ".join(table) or "none: it has no flight modes"
        raise InputError(f"the vehicle has no mode {name!r}; its modes: {modes}", field="mode")
    custom = table[wanted]
    profile = PROFILES[vehicle.firmware]
    with link.subscribe("HEARTBEAT") as beats, link.subscribe("STATUSTEXT") as texts:
        before = mode_name(vehicle, _heartbeat(link, beats, _VERIFY_S, f"mode {wanted}"))
        result = link.command(mavlink.MAV_CMD_DO_SET_MODE,
                              float(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED),
                              *map(float, profile.mode_params(custom)))
        if result != mavlink.MAV_RESULT_ACCEPTED:
            raise _refused(f"switch to {wanted}", result, texts)
        shown = _until(link, beats, f"switch to {wanted}", before,
                       lambda hb: profile.mode_params(int(hb.custom_mode))
                       == profile.mode_params(custom))
    return Switched(before, mode_name(vehicle, shown))


def _arm_state(hb: Message) -> str:
    return "armed" if hb.base_mode & ARMED else "disarmed"


def arm(link: VehicleLink) -> Switched:
    """ARM (COMPONENT_ARM_DISARM 1), verified by a HEARTBEAT with the armed flag; the
    vehicle's refusal says why (its STATUSTEXT, e.g. "PreArm: ...")."""
    return _arm_disarm(link, arm=True, force=False)


def disarm(link: VehicleLink, *, force: bool = False) -> Switched:
    """DISARM, verified; ``force`` sends the spec's magic number so the vehicle disarms even
    in the air (its motors stop: it falls). The caller refuses an in-air disarm without
    ``force``."""
    return _arm_disarm(link, arm=False, force=force)


def _arm_disarm(link: VehicleLink, *, arm: bool, force: bool) -> Switched:
    what = "arm" if arm else "disarm"
    with link.subscribe("HEARTBEAT") as beats, link.subscribe("STATUSTEXT") as texts:
        before = _arm_state(_heartbeat(link, beats, _VERIFY_S, what))
        result = link.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0 if arm else 0.0,
                              FORCE_DISARM_MAGIC if force else 0.0)
        if result != mavlink.MAV_RESULT_ACCEPTED:
            raise _refused(what, result, texts)
        want = "armed" if arm else "disarmed"
        _until(link, beats, what, before, lambda hb: _arm_state(hb) == want)
    return Switched(before, want)
