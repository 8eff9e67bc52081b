"""Fly an uploaded mission: arm, AUTO, and follow MISSION_ITEM_REACHED and positions."""

from __future__ import annotations

import queue
from dataclasses import dataclass

from gcs_planner.errors import OperationError
from gcs_planner.link.connection import VehicleLink
from gcs_planner.link.mav import is_from, mavlink, result_name
from gcs_planner.mission.model import Firmware
from gcs_planner.progress import ProgressEvent, ProgressFn, report

__all__ = ["Position", "FlightLog", "arm", "set_auto", "fly_mission"]

CMD_ARM, CMD_SET_MODE = 400, 176
# DO_SET_MODE (param1 = custom mode enabled): ArduPilot Copter AUTO = 3; PX4 main mode
# AUTO (4) with sub mode MISSION (4).
_AUTO = {Firmware.ARDUPILOT: (1.0, 3.0, 0.0), Firmware.PX4: (1.0, 4.0, 4.0)}


@dataclass(frozen=True, slots=True)
class Position:
    """A GLOBAL_POSITION_INT: time since boot (s), degrees and metres AMSL."""

    t_s: float
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float


@dataclass(frozen=True, slots=True)
class FlightLog:
    """What a flight reported: reached seqs in order (duplicates removed) and positions."""

    reached: tuple[int, ...]
    positions: tuple[Position, ...]


def _check(result: int, what: str) -> None:
    if result != mavlink.MAV_RESULT_ACCEPTED:
        raise OperationError(f"vehicle refused to {what}", stage="fly",
                             result=result_name(result, "MAV_RESULT"))


def arm(link: VehicleLink) -> None:
    """Arm the vehicle (COMMAND_LONG ARM_DISARM); raises OperationError if refused."""
    _check(link.command(CMD_ARM, 1.0), "arm")


def set_auto(link: VehicleLink) -> None:
    """Switch to AUTO/mission mode with DO_SET_MODE for the vehicle's firmware."""
    vehicle = link.require_vehicle()
    _check(link.command(CMD_SET_MODE, *_AUTO[vehicle.firmware]), "switch to AUTO")


def fly_mission(link: VehicleLink, last_seq: int, *, timeout_s: float,
                progress: ProgressFn | None = None) -> FlightLog:
    """Arm, AUTO, and wait until item ``last_seq`` is reached; returns the flight log.

    Raises OperationError when the vehicle refuses, or ``last_seq`` is not reached within
    ``timeout_s`` (the log so far is in the message).
    """
    vehicle = link.require_vehicle()
    first = 1 if vehicle.firmware is Firmware.ARDUPILOT else 0  # ArduPilot's seq 0 is home
    reached: list[int] = []
    positions: list[Position] = []
    end = link.clock() + timeout_s
    with link.subscribe("MISSION_ITEM_REACHED", "GLOBAL_POSITION_INT") as inbox:
        arm(link)
        set_auto(link)
        while not reached or reached[-1] != last_seq:
            left = end - link.clock()
            if left <= 0:
                raise OperationError(f"item {last_seq} not reached within {timeout_s:g} s "
                                     f"(reached {reached}); the vehicle is still armed in "
                                     "AUTO: take control", stage="fly", result="TIMEOUT")
            try:
                msg = inbox.get(timeout=min(left, 0.2))
            except queue.Empty:
                link.check_alive()
                continue
            if not is_from(msg, vehicle.peer):
                continue
            if msg.get_type() == "GLOBAL_POSITION_INT":
                positions.append(Position(msg.time_boot_ms / 1000, msg.lat / 1e7,
                                          msg.lon / 1e7, msg.alt / 1000))
            elif not reached or msg.seq != reached[-1]:  # PX4 repeats the last one
                reached.append(msg.seq)
                report(progress, ProgressEvent("fly", len(reached), last_seq + 1 - first,
                                               seq=msg.seq))
    return FlightLog(tuple(reached), tuple(positions))
