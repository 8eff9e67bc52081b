"""MAVLink numbers every layer shares: MAV_AUTOPILOT as ``Firmware`` and the MAV_FRAME
numbers, below both ``vehicles`` (the facts) and ``mission`` (which applies them)."""

from __future__ import annotations

from enum import IntEnum

__all__ = [
    "Firmware", "FRAME_GLOBAL", "FRAME_MISSION", "FRAME_RELATIVE", "FRAME_TERRAIN",
    "FRAME_GLOBAL_INT", "FRAME_RELATIVE_INT", "FRAME_TERRAIN_INT", "GLOBAL_FRAMES",
]

# MAV_FRAME numbers (common.xml; a test checks them against pymavlink)
FRAME_GLOBAL, FRAME_MISSION, FRAME_RELATIVE, FRAME_TERRAIN = 0, 2, 3, 10
FRAME_GLOBAL_INT, FRAME_RELATIVE_INT, FRAME_TERRAIN_INT = 5, 6, 11
GLOBAL_FRAMES = frozenset({FRAME_GLOBAL, FRAME_RELATIVE, FRAME_TERRAIN})


class Firmware(IntEnum):
    """Target autopilot; the values are MAV_AUTOPILOT numbers (HEARTBEAT, .plan firmwareType).

    ``GENERIC`` (MAV_AUTOPILOT_GENERIC, 0) is any other MAVLink vehicle, e.g. one built on
    MAVSDK's mission server: the mission protocol as the MAVLink spec defines it.
    """

    GENERIC = 0
    ARDUPILOT = 3
    PX4 = 12

    @classmethod
    def parse(cls, text: str) -> Firmware:
        """``"ardupilot"``, ``"px4"`` or ``"generic"`` (any case) to a Firmware; ValueError
        names the choices."""
        try:
            return cls[text.strip().upper()]
        except KeyError:
            raise ValueError(f"unknown firmware {text!r}; expected ardupilot, px4 or "
                             "generic") from None

    @classmethod
    def of_autopilot(cls, autopilot: int) -> Firmware:
        """The profile for a HEARTBEAT's MAV_AUTOPILOT: ArduPilot, PX4, else generic."""
        return cls(autopilot) if autopilot in (cls.ARDUPILOT, cls.PX4) else cls.GENERIC
