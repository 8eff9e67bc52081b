"""How the simulated vehicle behaves per autopilot (NOTES 1.9, 1.12, 5.2)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from gcs_planner.mission.model import Firmware

__all__ = ["VehicleProfile", "ARDUPILOT", "PX4", "vehicle_profile"]

# Commands each profile's validation table knows (a subset of what the firmware supports).
_COMMON = frozenset({16, 17, 18, 19, 20, 21, 22, 31, 84, 85, 93, 112, 113, 114, 115, 177,
                     178, 183, 189, 201, 203, 206, 211})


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
    auto_mode : custom_mode of AUTO/mission in DO_SET_MODE param2.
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
    auto_mode: int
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
    commands=_COMMON | {82}, auto_mode=3)
PX4 = VehicleProfile(
    Firmware.PX4, home_item=False, request_int=True, rerequest_s=0.25, abort_s=5.0,
    abort_ack=False, atomic=True, nack_out_of_order=False, reack_last=True,
    positional_frames=frozenset({0, 3, 5, 6}), command_frames=frozenset({2}),
    commands=_COMMON, auto_mode=4)


def vehicle_profile(name: str | Firmware) -> VehicleProfile:
    """``"ardupilot"``/``"px4"`` (or a Firmware) to its profile; ValueError otherwise."""
    firmware = name if isinstance(name, Firmware) else Firmware.parse(name)
    return ARDUPILOT if firmware is Firmware.ARDUPILOT else PX4
