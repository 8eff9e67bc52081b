"""Which telemetry a firmware streams without being asked, how often, and what it offers."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

__all__ = ["Telemetry", "EKF", "ESTIMATOR", "ARDUCOPTER_GROUPS", "PX4_NORMAL_PERIODS",
           "DATA_STREAM_ALL", "DATA_STREAM_EXTENDED_STATUS", "DATA_STREAM_POSITION",
           "DATA_STREAM_EXTRA3"]

EKF = "EKF_STATUS_REPORT"  # ArduPilot's own (EXTRA3); PX4 has ESTIMATOR_STATUS instead
ESTIMATOR = "ESTIMATOR_STATUS"
# MAV_DATA_STREAM ids of REQUEST_DATA_STREAM (common.xml; a test checks them)
DATA_STREAM_ALL, DATA_STREAM_EXTENDED_STATUS, DATA_STREAM_POSITION = 0, 2, 6
DATA_STREAM_EXTRA3 = 12

# REQUEST_DATA_STREAM id -> the messages of that ArduCopter group the simulator sends
# (GCS_Mavlink.cpp STREAM_*_msgs, checked on SITL)
ARDUCOPTER_GROUPS: Mapping[int, tuple[str, ...]] = {
    DATA_STREAM_EXTENDED_STATUS: ("SYS_STATUS", "GPS_RAW_INT", "MISSION_CURRENT"),
    DATA_STREAM_POSITION: ("GLOBAL_POSITION_INT",),
    DATA_STREAM_EXTRA3: ("TERRAIN_REPORT", "TERRAIN_REQUEST", EKF, "BATTERY_STATUS"),
}
# PX4's MAVLINK_MODE_NORMAL set (mavlink_main.cpp), seconds between messages
PX4_NORMAL_PERIODS: Mapping[str, float] = {
    "SYS_STATUS": 1.0, "GPS_RAW_INT": 1.0, "BATTERY_STATUS": 2.0, ESTIMATOR: 2.0,
    "HOME_POSITION": 2.0}


@dataclass(frozen=True, slots=True)
class Telemetry:
    """A firmware's telemetry on a new link.

    ``streams_position``: GLOBAL_POSITION_INT and EXTENDED_SYS_STATE go out unasked (PX4,
    generic; ArduPilot sends neither until a ground station asks), and with them the
    ``status_periods`` (PX4's SYS_STATUS, GPS_RAW_INT, ...); ``ext_sys_state_s`` is the
    EXTENDED_SYS_STATE period. ``groups``: the REQUEST_DATA_STREAM groups (ArduPilot; None:
    the firmware only takes SET_MESSAGE_INTERVAL). ``estimator`` is the estimator message a
    ground station asks for, ``estimators`` those the vehicle answers.
    """

    streams_position: bool
    estimator: str
    estimators: frozenset[str]
    status_periods: Mapping[str, float] = field(default_factory=dict)
    groups: Mapping[int, tuple[str, ...]] | None = None
    ext_sys_state_s: float = 1.0

    def offers(self, name: str) -> bool:
        """The firmware has this message (ArduPilot no ESTIMATOR_STATUS, PX4 no
        EKF_STATUS_REPORT; the generic vehicle answers either estimator)."""
        return name in self.estimators or name not in (EKF, ESTIMATOR)

    def group(self, stream_id: int) -> tuple[str, ...]:
        """The messages REQUEST_DATA_STREAM ``stream_id`` starts (ALL: every group)."""
        if self.groups is None:
            return ()
        if stream_id == DATA_STREAM_ALL:
            return tuple(n for names in self.groups.values() for n in names)
        return self.groups.get(stream_id, ())
