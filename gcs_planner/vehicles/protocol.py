"""The vehicle side of the mission protocol per firmware: timers, what it accepts, how it
stores a mission (NOTES 1.9, 1.12, 5.2)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from gcs_planner.mavlink_ids import (
    FRAME_GLOBAL,
    FRAME_GLOBAL_INT,
    FRAME_RELATIVE,
    FRAME_RELATIVE_INT,
    FRAME_TERRAIN,
    FRAME_TERRAIN_INT,
    Firmware,
)

__all__ = ["MissionProtocol", "COMMON_COMMANDS", "SPLINE_WAYPOINT", "NO_TERRAIN_FRAMES",
           "TERRAIN_FRAMES"]

SPLINE_WAYPOINT = 82  # MAV_CMD_NAV_SPLINE_WAYPOINT (ArduPilot only)
# Commands every profile's validation table knows (a subset of what the firmwares support):
# NAV_WAYPOINT, LOITER_UNLIM, LOITER_TURNS, LOITER_TIME, RETURN_TO_LAUNCH, LAND, TAKEOFF,
# LOITER_TO_ALT, VTOL_TAKEOFF, VTOL_LAND, DELAY; CONDITION_DELAY, CHANGE_ALT, DISTANCE, YAW;
# DO_JUMP, CHANGE_SPEED, SET_SERVO, LAND_START, SET_ROI, DIGICAM_CONTROL, SET_CAM_TRIGG_DIST,
# GRIPPER (MAV_CMD numbers; a test checks them against pymavlink's names).
COMMON_COMMANDS = frozenset({16, 17, 18, 19, 20, 21, 22, 31, 84, 85, 93, 112, 113, 114, 115,
                             177, 178, 183, 189, 201, 203, 206, 211})
NO_TERRAIN_FRAMES = frozenset({FRAME_GLOBAL, FRAME_RELATIVE, FRAME_GLOBAL_INT,
                               FRAME_RELATIVE_INT})
TERRAIN_FRAMES = frozenset({FRAME_TERRAIN, FRAME_TERRAIN_INT})


@dataclass(frozen=True, slots=True)
class MissionProtocol:
    """Protocol and storage behaviour of one autopilot family's mission server.

    Attributes
    ----------
    firmware : MAV_AUTOPILOT of the HEARTBEAT.
    request_int : request items with MISSION_REQUEST_INT (PX4) or MISSION_REQUEST (ArduPilot).
    rerequest_s, abort_s : re-request the expected item / give up after this silence.
    abort_ack : send OPERATION_CANCELLED on abort (ArduPilot) or go idle silently (PX4).
    atomic : keep the old mission until the whole new one is in (PX4).
    nack_out_of_order : INVALID_SEQUENCE for an unexpected item (ArduPilot) or ignore (PX4).
    reack_last : answer a repeat of the last item after completion with ACCEPTED (PX4).
    busy_answers_partner : a MISSION_COUNT during an upload is refused to the transfer
        partner, not to the sender (PX4 mavlink_mission.cpp); also re-requests item 0 for
        anyone while none has arrived.
    positional_frames : frames accepted on positional items.
    command_frames : frames accepted on other items (None = any, ArduPilot).
    commands : accepted MAV_CMD ids (others: UNSUPPORTED).
    home_item : seq 0 holds home and the mission proper starts at 1 (ArduPilot), which a
        DO_JUMP may not target.
    capacity : items it can store.
    centimetre_altitudes : altitudes kept as int32 centimetres, truncated (ArduPilot).
    nan_params_as_zero : a NaN param is stored as 0 (ArduPilot).
    keeps_autocontinue : ``autocontinue`` is stored as sent (ArduPilot always reads 1).
    command_frame_readback : the frame non-positional items read back in (ArduPilot 0;
        None: as sent).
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
    home_item: bool = False
    busy_answers_partner: bool = False
    capacity: int = 724
    centimetre_altitudes: bool = False
    nan_params_as_zero: bool = False
    keeps_autocontinue: bool = True
    command_frame_readback: int | None = None

    @property
    def name(self) -> str:
        return self.firmware.name.lower()

    def with_timing(self, *, rerequest_s: float | None = None,
                    abort_s: float | None = None) -> MissionProtocol:
        """The same protocol with faster timers (tests, loopback benchmarks)."""
        return dataclasses.replace(
            self, rerequest_s=self.rerequest_s if rerequest_s is None else rerequest_s,
            abort_s=self.abort_s if abort_s is None else abort_s)

