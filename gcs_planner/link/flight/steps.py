"""The start's small machines: a checked command, one retried until accepted, the telemetry
request, and whether the vehicle is already in the air."""

from __future__ import annotations

import math
from collections.abc import Sequence

from gcs_planner.errors import OperationError
from gcs_planner.link.control import CommandMachine
from gcs_planner.link.flight.machine import Step
from gcs_planner.link.flight.modes import armed
from gcs_planner.link.mav import GCS, Message, Peer, mavlink, result_name
from gcs_planner.link.transfer import Timeouts
from gcs_planner.progress import ProgressEvent, ProgressFn, report

__all__ = ["COMMAND_TIMEOUTS", "Checked", "UntilAccepted", "TelemetryRequest",
           "AirborneCheck", "TELEMETRY"]

COMMAND_TIMEOUTS = Timeouts(ack_s=1.5, retries=3)
"""A start command's re-sends until its COMMAND_ACK (the spec's 1.5 s)."""
_ONCE = Timeouts(ack_s=1.5, retries=1)  # a request with a fallback: one re-send
TELEMETRY = (mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, mavlink.MAVLINK_MSG_ID_MISSION_CURRENT,
             mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE)
"""What the watch needs streamed: positions, the current item, the landed state."""
_IN_AIR = frozenset({mavlink.MAV_LANDED_STATE_IN_AIR, mavlink.MAV_LANDED_STATE_TAKEOFF,
                     mavlink.MAV_LANDED_STATE_LANDING})
_FLYING_STATUS = frozenset({mavlink.MAV_STATE_ACTIVE, mavlink.MAV_STATE_CRITICAL,
                            mavlink.MAV_STATE_EMERGENCY})


class Checked(Step[None]):
    """COMMAND_LONG ``command`` until its COMMAND_ACK, which must be ACCEPTED: else
    "vehicle refused to ``what``" with the MAV_RESULT; no ACK: the command's TIMEOUT."""

    def __init__(self, vehicle: Peer, command: int, params: Sequence[float], what: str, *,
                 timeouts: Timeouts = COMMAND_TIMEOUTS, me: Peer = GCS) -> None:
        super().__init__(vehicle, me=me)
        self.what = what
        self.command = CommandMachine(vehicle, command, params, timeouts=timeouts, me=me)

    def _begin(self, now: float) -> list[Message]:
        return self.command.start(now)

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        out = self.command.on_message(msg, now)
        self._judge()
        return out

    def _on_tick(self, now: float) -> list[Message]:
        out = self.command.on_tick(now)
        self._judge()
        return out

    def _judge(self) -> None:
        c = self.command
        if c.error is not None:
            self._fail(c.error)
        elif c.done and c.result() != mavlink.MAV_RESULT_ACCEPTED:
            self._fail(OperationError(f"vehicle refused to {self.what}", stage="fly",
                                      result=result_name(c.result(), "MAV_RESULT")))
        elif c.done:
            self._finish(None)


class UntilAccepted(Step[None]):
    """COMMAND_LONG ``command`` re-sent every ``retry_s`` until ACCEPTED, for up to
    ``timeout_s`` (a vehicle refuses to arm, or PX4 to enter mission mode, until its checks
    pass). Meanwhile the vehicle's reason (its latest STATUSTEXT, e.g. "Arm: Need Position
    Estimate") goes to ``progress``, and ends the refusal's line."""

    def __init__(self, vehicle: Peer, command: int, params: Sequence[float], what: str, *,
                 timeout_s: float, retry_s: float = 1.0, progress: ProgressFn | None = None,
                 reason: str = "", timeouts: Timeouts = COMMAND_TIMEOUTS, me: Peer = GCS
                 ) -> None:
        super().__init__(vehicle, me=me)
        self.what, self.timeout_s, self.retry_s = what, timeout_s, retry_s
        self.progress, self.reason = progress, reason
        self._args = (command, tuple(params), timeouts)
        self.tries = 0
        self._command: CommandMachine | None = None
        self._end = self._wait_until = math.inf
        self._refusal = mavlink.MAV_RESULT_ACCEPTED

    def _begin(self, now: float) -> list[Message]:
        self._end = now + self.timeout_s
        return self._send(now)

    def _send(self, now: float) -> list[Message]:
        command, params, timeouts = self._args
        self.tries += 1
        self._command = CommandMachine(self.vehicle, command, params, timeouts=timeouts,
                                       me=self.me)
        return self._command.start(now)

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        if msg.get_type() == "STATUSTEXT":
            self.reason = msg.text
        if self._command is None:
            return []
        out = self._command.on_message(msg, now)
        self._judge(now)
        return out

    def _on_tick(self, now: float) -> list[Message]:
        if self._command is not None:
            out = self._command.on_tick(now)
            self._judge(now)
            return out
        if now < self._wait_until:
            return []
        report(self.progress, ProgressEvent("arm", 0, 1,
                                            info=self.reason or f"waiting to {self.what}"))
        if now >= self._end:
            said = f": the vehicle says {self.reason!r}" if self.reason else ""
            self._fail(OperationError(
                f"vehicle refused to {self.what} for {self.timeout_s:g} s ({self.tries} "
                f"tries){said}", stage="fly", result=result_name(self._refusal, "MAV_RESULT")))
            return []
        return self._send(now)

    def _judge(self, now: float) -> None:
        c = self._command
        if c is None or not c.done:
            return
        if c.error is not None:
            self._fail(c.error)
        elif c.result() == mavlink.MAV_RESULT_ACCEPTED:
            report(self.progress, ProgressEvent("arm", 1, 1, info=f"{self.what}: accepted"))
            self._finish(None)
        else:
            self._refusal, self._command = c.result(), None
            self._wait_until = min(self._end, now + self.retry_s)


class TelemetryRequest(Step[bool]):
    """Ask for ``TELEMETRY`` at ``position_hz``: SET_MESSAGE_INTERVAL for each, else (one
    not accepted, or not answered) the older REQUEST_DATA_STREAM, as MAVProxy does;
    ArduPilot sends no position on a link that has not asked. True when the intervals were
    accepted."""

    def __init__(self, vehicle: Peer, *, position_hz: float = 5.0, me: Peer = GCS) -> None:
        super().__init__(vehicle, me=me)
        self.position_hz = position_hz
        self._todo = list(TELEMETRY)
        self._accepted = True
        self._command: CommandMachine | None = None

    def _begin(self, now: float) -> list[Message]:
        return self._next(now)

    def _next(self, now: float) -> list[Message]:
        if not self._todo and self._accepted:
            self._finish(True)
            return []
        if not self._todo:
            return self._fallback()
        message = self._todo.pop(0)
        self._command = CommandMachine(self.vehicle, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                                       (float(message), 1e6 / self.position_hz),
                                       timeouts=_ONCE, me=self.me)
        return self._command.start(now)

    def _fallback(self) -> list[Message]:
        rate = round(self.position_hz)
        out = [mavlink.MAVLink_request_data_stream_message(
            self.vehicle.system, self.vehicle.component, stream, rate, 1)
            for stream in (mavlink.MAV_DATA_STREAM_POSITION,
                           mavlink.MAV_DATA_STREAM_EXTENDED_STATUS)]
        self._finish(False)
        return out

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        return self._step(now, [] if self._command is None
                          else self._command.on_message(msg, now))

    def _on_tick(self, now: float) -> list[Message]:
        return self._step(now, [] if self._command is None else self._command.on_tick(now))

    def _step(self, now: float, out: list[Message]) -> list[Message]:
        c = self._command
        if c is None or not c.done:
            return out
        if c.error is not None:  # no COMMAND_ACK: the fallback decides
            return out + self._fallback()
        self._accepted = self._accepted and c.result() == mavlink.MAV_RESULT_ACCEPTED
        return out + self._next(now)


class AirborneCheck(Step[bool]):
    """Whether the vehicle is flying now: armed (``heartbeat``, its latest, then those
    heard), and EXTENDED_SYS_STATE says in the air (waited for up to ``wait_s``; telemetry
    asked for already), else its HEARTBEAT says ACTIVE (ArduCopter reports STANDBY while
    landed, armed or not)."""

    def __init__(self, vehicle: Peer, heartbeat: Message | None, *, wait_s: float = 1.5,
                 me: Peer = GCS) -> None:
        super().__init__(vehicle, me=me)
        self.heartbeat, self.wait_s = heartbeat, wait_s
        self.landed_state: int | None = None
        self._until = math.inf

    def _begin(self, now: float) -> list[Message]:
        self._until = now + self.wait_s
        self._judge(now)
        return []

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            self.heartbeat = msg
        elif kind == "EXTENDED_SYS_STATE":
            self.landed_state = msg.landed_state
        self._judge(now)
        return []

    def _on_tick(self, now: float) -> list[Message]:
        self._judge(now)
        return []

    def _judge(self, now: float) -> None:
        if armed(self.heartbeat) and self.landed_state is None and now < self._until:
            return
        if self.heartbeat is None or not armed(self.heartbeat):
            self._finish(False)
        elif self.landed_state not in (None, mavlink.MAV_LANDED_STATE_UNDEFINED):
            self._finish(self.landed_state in _IN_AIR)
        else:
            self._finish(self.heartbeat.system_status in _FLYING_STATUS)
