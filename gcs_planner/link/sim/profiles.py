"""How the simulated vehicle behaves per autopilot (NOTES 1.9, 1.12, 5.2).

Mission protocol and storage per profile, plus the flight-control facts measured on
ArduCopter SITL or read in the PX4 source: flight modes (``custom_mode`` numbers), which
messages stream without being asked for, and when the vehicle disarms by itself.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from gcs_planner.link.mav import mavlink
from gcs_planner.mission.commands import (
    FRAME_GLOBAL,
    FRAME_GLOBAL_INT,
    FRAME_MISSION,
    FRAME_RELATIVE,
    FRAME_RELATIVE_INT,
    FRAME_TERRAIN,
    FRAME_TERRAIN_INT,
)
from gcs_planner.mission.model import Firmware
from gcs_planner.mission.profiles import PROFILES, CopterMode, Px4Auto, Px4Main, px4_custom_mode

__all__ = ["VehicleProfile", "ARDUPILOT", "PX4", "GENERIC", "vehicle_profile",
           "px4_custom_mode", "ARDUCOPTER_MODES", "PX4_MODES"]

# What follows models the vehicles on purpose (what each validates, accepts and says); the
# firmware facts a ground station relies on too (home row, mission mode, mode numbers) come
# from ``gcs_planner.mission.profiles``.

# Commands each profile's validation table knows (a subset of what the firmware supports).
_COMMON = frozenset(getattr(mavlink, "MAV_CMD_" + name) for name in (
    "NAV_WAYPOINT", "NAV_LOITER_UNLIM", "NAV_LOITER_TURNS", "NAV_LOITER_TIME",
    "NAV_RETURN_TO_LAUNCH", "NAV_LAND", "NAV_TAKEOFF", "NAV_LOITER_TO_ALT", "NAV_VTOL_TAKEOFF",
    "NAV_VTOL_LAND", "NAV_DELAY", "CONDITION_DELAY", "CONDITION_CHANGE_ALT",
    "CONDITION_DISTANCE", "CONDITION_YAW", "DO_JUMP", "DO_CHANGE_SPEED", "DO_SET_SERVO",
    "DO_LAND_START", "DO_SET_ROI", "DO_DIGICAM_CONTROL", "DO_SET_CAM_TRIGG_DIST", "DO_GRIPPER"))

# The ArduCopter modes the simulator flies; others it refuses ("No such mode").
ARDUCOPTER_MODES = frozenset({CopterMode.STABILIZE, CopterMode.AUTO, CopterMode.GUIDED,
                              CopterMode.LOITER, CopterMode.RTL, CopterMode.LAND})

# The PX4 modes the simulator flies, named as PX4 names them in its messages.
PX4_MODES = {px4_custom_mode(Px4Main.MANUAL): "Manual",
             px4_custom_mode(Px4Main.ALTCTL): "Altitude",
             px4_custom_mode(Px4Main.POSCTL): "Position",
             px4_custom_mode(Px4Main.AUTO, Px4Auto.TAKEOFF): "Takeoff",
             px4_custom_mode(Px4Main.AUTO, Px4Auto.LOITER): "Hold",
             px4_custom_mode(Px4Main.AUTO, Px4Auto.MISSION): "Mission",
             px4_custom_mode(Px4Main.AUTO, Px4Auto.RTL): "Return",
             px4_custom_mode(Px4Main.AUTO, Px4Auto.LAND): "Land"}
_NO_TERRAIN_FRAMES = frozenset({FRAME_GLOBAL, FRAME_RELATIVE, FRAME_GLOBAL_INT, FRAME_RELATIVE_INT})


@dataclass(frozen=True, slots=True)
class VehicleProfile:
    """Protocol and storage behaviour of one autopilot family.

    Attributes
    ----------
    firmware : MAV_AUTOPILOT of the HEARTBEAT; its ``FirmwareProfile`` says whether seq 0
        holds home (``home_item``) and which mode is the mission mode (``mission_mode``).
    request_int : request items with MISSION_REQUEST_INT (PX4) or MISSION_REQUEST (ArduPilot).
    rerequest_s, abort_s : re-request the expected item / give up after this silence.
    abort_ack : send OPERATION_CANCELLED on abort (ArduPilot) or go idle silently (PX4).
    atomic : keep the old mission until the whole new one is in (PX4).
    nack_out_of_order : INVALID_SEQUENCE for an unexpected item (ArduPilot) or ignore (PX4).
    reack_last : answer a repeat of the last item after completion with ACCEPTED (PX4).
    positional_frames : frames accepted on positional items.
    command_frames : frames accepted on other items (None = any, ArduPilot).
    commands : accepted MAV_CMD ids (others: UNSUPPORTED).
    initial_mode : custom_mode after boot.
    streams_position : GLOBAL_POSITION_INT (and EXTENDED_SYS_STATE) without a request (PX4,
        generic); ArduPilot sends neither on a link that has not asked for it.
    ground_disarm : disarms when armed on the ground and not taking off for
        ``SimConfig.disarm_delay_s`` (ArduPilot DISARM_DELAY, PX4 COM_DISARM_PRFLT).
    land_disarm_s : simulated seconds from touchdown to the automatic disarm (PX4
        COM_DISARM_LAND 2 s; ArduCopter about 0.5 s, measured on SITL).
    reports_land_reached : MISSION_ITEM_REACHED for the LAND/RTL that ends the mission
        (ArduCopter sends none: it lands, disarms and resets the mission to item 1).
    terrain_database : the vehicle keeps a terrain database filled by the ground station
        (ArduPilot's AP_Terrain, TERRAIN_ENABLE 1 by default on Copter); PX4 has none.
    """

    firmware: Firmware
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
    initial_mode: int = 0
    streams_position: bool = True
    ground_disarm: bool = True
    land_disarm_s: float = 0.0
    reports_land_reached: bool = True
    capacity: int = 724
    terrain_database: bool = False

    @property
    def name(self) -> str:
        return self.firmware.name.lower()

    @property
    def home_item(self) -> bool:
        """Seq 0 holds home and execution starts at 1 (ArduPilot)."""
        return PROFILES[self.firmware].home_item

    @property
    def mission_mode(self) -> int:
        """HEARTBEAT custom_mode of the AUTO/mission mode (0: none, generic)."""
        return PROFILES[self.firmware].start.auto_mode or 0

    def with_timing(self, *, rerequest_s: float | None = None,
                    abort_s: float | None = None) -> VehicleProfile:
        """The same profile with faster timers (tests, loopback benchmarks)."""
        return dataclasses.replace(
            self, rerequest_s=self.rerequest_s if rerequest_s is None else rerequest_s,
            abort_s=self.abort_s if abort_s is None else abort_s)


ARDUPILOT = VehicleProfile(
    Firmware.ARDUPILOT, request_int=False, rerequest_s=1.0, abort_s=8.0,
    abort_ack=True, atomic=False, nack_out_of_order=True, reack_last=False,
    positional_frames=_NO_TERRAIN_FRAMES | {FRAME_MISSION, FRAME_TERRAIN, FRAME_TERRAIN_INT},
    command_frames=None, commands=_COMMON | {mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT},
    initial_mode=CopterMode.STABILIZE, streams_position=False, land_disarm_s=0.5,
    reports_land_reached=False, terrain_database=True)
PX4 = VehicleProfile(
    Firmware.PX4, request_int=True, rerequest_s=0.25, abort_s=5.0,
    abort_ack=False, atomic=True, nack_out_of_order=False, reack_last=True,
    positional_frames=_NO_TERRAIN_FRAMES, command_frames=frozenset({FRAME_MISSION}),
    commands=_COMMON, initial_mode=px4_custom_mode(Px4Main.POSCTL), land_disarm_s=2.0)
# The MAVLink spec as written (e.g. a vehicle on MAVSDK's mission server): no home row,
# MISSION_REQUEST_INT, the old mission kept until the new one is complete, MAV_FRAME_MISSION
# for non-positional items; ARM and MISSION_START, no flight modes.
GENERIC = VehicleProfile(
    Firmware.GENERIC, request_int=True, rerequest_s=1.5, abort_s=5.0,
    abort_ack=True, atomic=True, nack_out_of_order=False, reack_last=True,
    positional_frames=_NO_TERRAIN_FRAMES, command_frames=frozenset({FRAME_MISSION}),
    commands=_COMMON, ground_disarm=False)

_BY_FIRMWARE = {Firmware.ARDUPILOT: ARDUPILOT, Firmware.PX4: PX4, Firmware.GENERIC: GENERIC}


def vehicle_profile(name: str | Firmware) -> VehicleProfile:
    """``"ardupilot"``/``"px4"``/``"generic"`` (or a Firmware) to its profile; ValueError
    otherwise."""
    firmware = name if isinstance(name, Firmware) else Firmware.parse(name)
    return _BY_FIRMWARE[firmware]
