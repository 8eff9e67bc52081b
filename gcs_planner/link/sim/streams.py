"""Which telemetry the simulated vehicle sends, and how often: its default streams and what a
ground station asks for (MAV_CMD_SET_MESSAGE_INTERVAL, REQUEST_DATA_STREAM).

ArduPilot streams nothing but HEARTBEAT on a new link (measured on SITL; the simulator also
sends MISSION_CURRENT at 1 Hz, which the ground station code relies on). REQUEST_DATA_STREAM
starts ArduCopter's stream groups (``GCS_Mavlink.cpp`` ``STREAM_*_msgs``, checked on SITL):
EXTENDED_STATUS carries SYS_STATUS, GPS_RAW_INT and MISSION_CURRENT; POSITION carries
GLOBAL_POSITION_INT; EXTRA3 carries TERRAIN_REPORT/REQUEST, EKF_STATUS_REPORT and
BATTERY_STATUS. PX4 streams its normal-mode set (``mavlink_main.cpp``, MAVLINK_MODE_NORMAL):
SYS_STATUS and GPS_RAW_INT at 1 Hz, BATTERY_STATUS, ESTIMATOR_STATUS and HOME_POSITION at
0.5 Hz, GLOBAL_POSITION_INT and EXTENDED_SYS_STATE. Periods are in the caller's (real) time.
"""

from __future__ import annotations

import math

from gcs_planner.link.mav import Message, mavlink
from gcs_planner.link.sim.config import SimConfig
from gcs_planner.mission.model import Firmware

__all__ = ["Streams", "STREAMS", "MESSAGE_NAMES", "TERRAIN_STREAMS", "EKF", "ESTIMATOR"]

TERRAIN_STREAMS = ("TERRAIN_REPORT", "TERRAIN_REQUEST")  # ArduPilot's EXTRA3
EKF = "EKF_STATUS_REPORT"  # ArduPilot's own (EXTRA3); PX4 has ESTIMATOR_STATUS instead
ESTIMATOR = "ESTIMATOR_STATUS"
STREAMS = ("HEARTBEAT", "MISSION_CURRENT", "GLOBAL_POSITION_INT", "EXTENDED_SYS_STATE",
           *TERRAIN_STREAMS, EKF, ESTIMATOR, "SYS_STATUS", "GPS_RAW_INT", "BATTERY_STATUS",
           "HOME_POSITION")
"""Every message a ground station can ask for, by SET_MESSAGE_INTERVAL or REQUEST_MESSAGE."""
MESSAGE_NAMES = {getattr(mavlink, "MAVLINK_MSG_ID_" + name): name for name in STREAMS}

_GROUPS = {  # REQUEST_DATA_STREAM id -> the messages of that ArduCopter group we send
    mavlink.MAV_DATA_STREAM_EXTENDED_STATUS: ("SYS_STATUS", "GPS_RAW_INT", "MISSION_CURRENT"),
    mavlink.MAV_DATA_STREAM_POSITION: ("GLOBAL_POSITION_INT",),
    mavlink.MAV_DATA_STREAM_EXTRA3: (*TERRAIN_STREAMS, EKF, "BATTERY_STATUS"),
}
_PX4_STATUS = {"SYS_STATUS": 1.0, "GPS_RAW_INT": 1.0, "BATTERY_STATUS": 2.0, ESTIMATOR: 2.0,
               "HOME_POSITION": 2.0}
_EXT_SYS_STATE_S = 1.0  # PX4 streams EXTENDED_SYS_STATE at 1 Hz


class Streams:
    """Requested and default periods of each message, and when each is next due."""

    def __init__(self, config: SimConfig) -> None:
        self.config = config
        self.intervals: dict[str, float | None] = {}  # requested period (s), None = off
        self.last: dict[str, float] = {}

    @property
    def firmware(self) -> Firmware:
        return self.config.profile.firmware

    def offers(self, name: str) -> bool:
        """The firmware has this message (ArduPilot no ESTIMATOR_STATUS, PX4 no
        EKF_STATUS_REPORT or terrain; the generic vehicle answers either estimator)."""
        if name == ESTIMATOR:
            return self.firmware is not Firmware.ARDUPILOT
        if name == EKF:
            return self.firmware is not Firmware.PX4
        return True

    def set_interval(self, msg_id: int, interval_us: float) -> str:
        """MAV_CMD_SET_MESSAGE_INTERVAL: the MAV_RESULT name (0 = default rate, -1 = off)."""
        name = MESSAGE_NAMES.get(msg_id)
        if name is None or not math.isfinite(interval_us) or not self.offers(name):
            return "DENIED"  # ArduPilot: "No ap_message for mavlink id"
        if interval_us == 0:
            self.intervals.pop(name, None)
        else:
            self.intervals[name] = interval_us / 1e6 if interval_us > 0 else None
            self.last.pop(name, None)
        return "ACCEPTED"

    def request_data_stream(self, msg: Message) -> None:
        """REQUEST_DATA_STREAM (ArduPilot only; a message, no ACK): start or stop a group."""
        if self.firmware is not Firmware.ARDUPILOT:  # PX4 and the spec: SET_MESSAGE_INTERVAL
            return
        on = msg.start_stop and msg.req_message_rate > 0
        period = 1.0 / msg.req_message_rate if on else None
        if msg.req_stream_id == mavlink.MAV_DATA_STREAM_ALL:
            names = tuple(n for group in _GROUPS.values() for n in group)
        else:
            names = _GROUPS.get(msg.req_stream_id, ())
        for name in names:
            if period is None and name == "MISSION_CURRENT":
                self.intervals.pop(name, None)  # back to the simulator's 1 Hz, never silent
                continue
            self.intervals[name] = period
            self.last.pop(name, None)

    def period(self, name: str) -> float | None:
        """Seconds between two ``name`` messages; None when it is not streamed."""
        if name in self.intervals:
            return self.intervals[name]
        c = self.config
        if name == "HEARTBEAT":
            return c.heartbeat_s
        if name == "MISSION_CURRENT":
            return c.status_s
        streams = c.profile.streams_position if c.stream_position is None else c.stream_position
        if not streams:
            return None
        if name == "GLOBAL_POSITION_INT":
            return c.position_s
        if name == "EXTENDED_SYS_STATE":
            return _EXT_SYS_STATE_S
        return _PX4_STATUS.get(name) if self.firmware is Firmware.PX4 else None

    def due(self, name: str, now: float) -> bool:
        """True (and restart its period) when ``name`` should go out at ``now``."""
        return self.due_every(name, self.period(name), now)

    def due_every(self, name: str, period_s: float | None, now: float) -> bool:
        if period_s is None:
            return False
        if now - self.last.get(name, -math.inf) >= period_s:
            self.last[name] = now
            return True
        return False
