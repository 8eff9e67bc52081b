"""How the simulated vehicle behaves per autopilot (NOTES 1.9, 1.12, 5.2).

Mission protocol and storage per profile, plus the flight-control facts measured on
ArduCopter SITL or read in the PX4 source: flight modes (``custom_mode`` numbers), which
messages stream without being asked for, and when the vehicle disarms by itself.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from gcs_planner.mission.model import Firmware

__all__ = ["VehicleProfile", "ARDUPILOT", "PX4", "GENERIC", "vehicle_profile",
           "px4_custom_mode", "ARDUCOPTER_MODES", "PX4_MODES"]

# Commands each profile's validation table knows (a subset of what the firmware supports).
_COMMON = frozenset({16, 17, 18, 19, 20, 21, 22, 31, 84, 85, 93, 112, 113, 114, 115, 177,
                     178, 183, 189, 201, 203, 206, 211})


# ArduCopter custom_mode numbers (Copter Mode::Number) the simulator flies.
ARDUCOPTER_MODES = {0: "STABILIZE", 3: "AUTO", 4: "GUIDED", 5: "LOITER", 6: "RTL", 9: "LAND"}


def px4_custom_mode(main: int, sub: int = 0) -> int:
    """PX4's HEARTBEAT custom_mode: main mode in bits 16-23, sub mode in bits 24-31
    (px4_custom_mode.h: reserved uint16, main_mode uint8, sub_mode uint8)."""
    return (main & 0xFF) << 16 | (sub & 0xFF) << 24


# PX4 main modes MANUAL 1, ALTCTL 2, POSCTL 3, AUTO 4 with sub modes TAKEOFF 2, LOITER 3,
# MISSION 4, RTL 5, LAND 6; named as PX4 names them in its messages.
PX4_MODES = {px4_custom_mode(1): "Manual", px4_custom_mode(2): "Altitude",
             px4_custom_mode(3): "Position", px4_custom_mode(4, 2): "Takeoff",
             px4_custom_mode(4, 3): "Hold", px4_custom_mode(4, 4): "Mission",
             px4_custom_mode(4, 5): "Return", px4_custom_mode(4, 6): "Land"}


@dataclass(frozen=True, slots=True)
class VehicleProfile:
    """Protocol and storage behaviour of one autopilot family.

    Attributes
    ----------
    firmware : MAV_AUTOPILOT of the HEARTBEAT.
    home_item : seq 0 holds home, execution starts at 1 (ArduPilot).
    request_int : request items with MISSION_REQUEST_INT (PX4) or MISSION_REQUEST (ArduPilot).
    rerequest_s, abort_s : re-request the expected item / give up after this silence.
    abort_ack : send OPERATION_CANCELLED on abort (ArduPilot) or go idle silently (PX4).
    atomic : keep the old mission until the whole new one is in (PX4).
    nack_out_of_order : INVALID_SEQUENCE for an unexpected item (ArduPilot) or ignore (PX4).
    reack_last : answer a repeat of the last item after completion with ACCEPTED (PX4).
    positional_frames : frames accepted on positional items.
    command_frames : frames accepted on other items (None = any, ArduPilot).
    commands : accepted MAV_CMD ids (others: UNSUPPORTED).
    mission_mode : HEARTBEAT custom_mode of AUTO/mission mode (0: none, generic).
    initial_mode : custom_mode after boot.
    streams_position : GLOBAL_POSITION_INT (and EXTENDED_SYS_STATE) without a request (PX4,
        generic); ArduPilot sends neither on a link that has not asked for it.
    ground_disarm : disarms when armed on the ground and not taking off for
        ``SimConfig.disarm_delay_s`` (ArduPilot DISARM_DELAY, PX4 COM_DISARM_PRFLT).
    land_disarm_s : simulated seconds from touchdown to the automatic disarm (PX4
        COM_DISARM_LAND 2 s; ArduCopter about 0.5 s, measured on SITL).
    reports_land_reached : MISSION_ITEM_REACHED for the LAND/RTL that ends the mission
        (ArduCopter sends none: it lands, disarms and resets the mission to item 1).
    """

    firmware: Firmware
    home_item: bool
    request_int: bool
    rerequest_s: float
    abort_s: float
    abort_ack: bool
    atomic: bool
    nack_out_of_order: bool
    reack_last: bool
    positional_frames: frozenset[int]
    command_frames: frozenset[int] | None
    commands: frozenset[int]
    mission_mode: int
    initial_mode: int = 0
    streams_position: bool = True
    ground_disarm: bool = True
    land_disarm_s: float = 0.0
    reports_land_reached: bool = True
    capacity: int = 724

    @property
    def name(self) -> str:
        return self.firmware.name.lower()

    def with_timing(self, *, rerequest_s: float | None = None,
                    abort_s: float | None = None) -> VehicleProfile:
        """The same profile with faster timers (tests, loopback benchmarks)."""
        return dataclasses.replace(
            self, rerequest_s=self.rerequest_s if rerequest_s is None else rerequest_s,
            abort_s=self.abort_s if abort_s is None else abort_s)


ARDUPILOT = VehicleProfile(
    Firmware.ARDUPILOT, home_item=True, request_int=False, rerequest_s=1.0, abort_s=8.0,
    abort_ack=True, atomic=False, nack_out_of_order=True, reack_last=False,
    positional_frames=frozenset({0, 2, 3, 5, 6, 10, 11}), command_frames=None,
    commands=_COMMON | {82}, mission_mode=3, initial_mode=0, streams_position=False,
    land_disarm_s=0.5, reports_land_reached=False)
PX4 = VehicleProfile(
    Firmware.PX4, home_item=False, request_int=True, rerequest_s=0.25, abort_s=5.0,
    abort_ack=False, atomic=True, nack_out_of_order=False, reack_last=True,
    positional_frames=frozenset({0, 3, 5, 6}), command_frames=frozenset({2}),
    commands=_COMMON, mission_mode=px4_custom_mode(4, 4), initial_mode=px4_custom_mode(3),
    land_disarm_s=2.0)
# The MAVLink spec as written (e.g. a vehicle on MAVSDK's mission server): no home row,
# MISSION_REQUEST_INT, the old mission kept until the new one is complete, MAV_FRAME_MISSION
# for non-positional items; ARM (400) and MISSION_START (300), no flight modes.
GENERIC = VehicleProfile(
    Firmware.GENERIC, home_item=False, request_int=True, rerequest_s=1.5, abort_s=5.0,
    abort_ack=True, atomic=True, nack_out_of_order=False, reack_last=True,
    positional_frames=frozenset({0, 3, 5, 6}), command_frames=frozenset({2}),
    commands=_COMMON, mission_mode=0, ground_disarm=False)

_BY_FIRMWARE = {Firmware.ARDUPILOT: ARDUPILOT, Firmware.PX4: PX4, Firmware.GENERIC: GENERIC}


def vehicle_profile(name: str | Firmware) -> VehicleProfile:
    """``"ardupilot"``/``"px4"``/``"generic"`` (or a Firmware) to its profile; ValueError
    otherwise."""
    firmware = name if isinstance(name, Firmware) else Firmware.parse(name)
    return _BY_FIRMWARE[firmware]
