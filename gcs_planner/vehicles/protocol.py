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

__all__ = ["MissionProtocol", "FenceParams", "COMMON_COMMANDS", "SPLINE_WAYPOINT",
           "NO_TERRAIN_FRAMES", "TERRAIN_FRAMES"]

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
    atomic : keep the old list until the whole new one is in, for every list (PX4 since
        v1.14: dataman holds two copies of the mission, the fence and the safe (rally)
        points, and ``mavlink_mission.cpp`` switches ``mission_dataman_id`` /
        ``fence_dataman_id`` / ``safepoint_dataman_id`` only once a transfer completed).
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
    buffered_lists : MAV_MISSION_TYPEs kept whole until the last item arrived even where
        ``atomic`` is False: ArduPilot's fence (``MissionItemProtocol_Fence`` buffers it and
        ``AC_PolyFence_loader::write_fence`` writes it once validated), while its mission and
        rally points (``MissionItemProtocol_Rally``) are written as they arrive.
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
    buffered_lists: frozenset[int] = frozenset()

    @property
    def name(self) -> str:
        return self.firmware.name.lower()

    def atomic_list(self, mission_type: int = 0) -> bool:
        """True when a failed upload of that list (0 mission, 1 fence, 2 rally) leaves the
        old one whole: ``atomic`` storage, or a list in ``buffered_lists``."""
        return self.atomic or mission_type in self.buffered_lists

    def with_timing(self, *, rerequest_s: float | None = None,
                    abort_s: float | None = None) -> MissionProtocol:
        """The same protocol with faster timers (tests, loopback benchmarks)."""
        return dataclasses.replace(
            self, rerequest_s=self.rerequest_s if rerequest_s is None else rerequest_s,
            abort_s=self.abort_s if abort_s is None else abort_s)



@dataclass(frozen=True, slots=True)
class FenceParams:
    """The parameters that make a firmware enforce an uploaded fence, and the other fences
    the same switch turns on (ArduPilot ``AC_Fence``).

    Attributes
    ----------
    enable : set to 1 to enforce every fence type configured (``FENCE_ENABLE``).
    types : the bitmask of configured fence types (``FENCE_TYPE``).
    zones_bit : its bit for the uploaded inclusion/exclusion circles and polygons (4).
    circle_bit, radius : the circle centred on home and its radius in metres.
    alt_max_bit, alt_max : the ceiling above home, metres.
    margin : the distance the vehicle keeps from a fence, metres.
    bit_names : each bit's name, as the parameter's documentation words it.
    """

    enable: str
    types: str
    zones_bit: int
    circle_bit: int
    radius: str
    alt_max_bit: int
    alt_max: str
    margin: str
    bit_names: tuple[tuple[int, str], ...]
