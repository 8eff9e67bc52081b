"""Which telemetry the simulated vehicle sends, and how often: its default streams and what a
ground station asks for (MAV_CMD_SET_MESSAGE_INTERVAL, REQUEST_DATA_STREAM).

What each firmware streams unasked, and its REQUEST_DATA_STREAM groups, are facts of
``gcs_planner.vehicles`` (``Telemetry``). ArduPilot streams nothing but HEARTBEAT on a new
link (measured on SITL; the simulator also sends MISSION_CURRENT at 1 Hz, which the ground
station code relies on); PX4 streams its normal-mode set. Periods are in the caller's (real)
time.
"""

from __future__ import annotations

import math

from gcs_planner.link.mav import Message, mavlink
from gcs_planner.link.sim.config import SimConfig
from gcs_planner.vehicles.telemetry import EKF, ESTIMATOR, Telemetry

__all__ = ["Streams", "STREAMS", "MESSAGE_NAMES", "TERRAIN_STREAMS", "EKF", "ESTIMATOR"]

TERRAIN_STREAMS = ("TERRAIN_REPORT", "TERRAIN_REQUEST")  # ArduPilot's EXTRA3
STREAMS = ("HEARTBEAT", "MISSION_CURRENT", "GLOBAL_POSITION_INT", "EXTENDED_SYS_STATE",
           *TERRAIN_STREAMS, EKF, ESTIMATOR, "SYS_STATUS", "GPS_RAW_INT", "BATTERY_STATUS",
           "HOME_POSITION")
"""Every message a ground station can ask for, by SET_MESSAGE_INTERVAL or REQUEST_MESSAGE."""
MESSAGE_NAMES = {getattr(mavlink, "MAVLINK_MSG_ID_" + name): name for name in STREAMS}


class Streams:
    """Requested and default periods of each message, and when each is next due."""

    def __init__(self, config: SimConfig) -> None:
        self.config = config
        self.telemetry: Telemetry = config.facts.telemetry
        self.intervals: dict[str, float | None] = {}  # requested period (s), None = off
        self.last: dict[str, float] = {}

    def offers(self, name: str) -> bool:
        """The firmware has this message (ArduPilot no ESTIMATOR_STATUS, PX4 no
        EKF_STATUS_REPORT; the generic vehicle answers either estimator)."""
        return self.telemetry.offers(name)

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
        """REQUEST_DATA_STREAM (a message, no ACK): start or stop a group; ignored by a
        firmware without groups (PX4 and the spec: SET_MESSAGE_INTERVAL only)."""
        on = msg.start_stop and msg.req_message_rate > 0
        period = 1.0 / msg.req_message_rate if on else None
        for name in self.telemetry.group(msg.req_stream_id):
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
        t = self.telemetry
        streams = t.streams_position if c.stream_position is None else c.stream_position
        if not streams:
            return None
        if name == "GLOBAL_POSITION_INT":
            return c.position_s
        if name == "EXTENDED_SYS_STATE":
            return t.ext_sys_state_s
        return t.status_periods.get(name)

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
