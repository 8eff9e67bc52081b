"""Clear, set-current and cancel as state machines: one request, re-sent until answered."""

from __future__ import annotations

from enum import Enum

from gcs_planner.link.mav import GCS, Message, Peer, is_from, mavlink, result_name
from gcs_planner.link.transfer import Timeouts, TransferError, mission_msg_for_us

__all__ = ["ControlState", "ClearMachine", "SetCurrentMachine", "CancelMachine"]

ACCEPTED, CANCELLED = 0, 15
_CANCEL_RESENDS = 2  # 3 cancels reach the vehicle 97 % of the time at 30 % loss
_REQUESTS = ("MISSION_REQUEST", "MISSION_REQUEST_INT")
CMD_DO_SET_MISSION_CURRENT = 224
MAV_RESULT_UNSUPPORTED = 3


class ControlState(Enum):
    """Where a clear or set-current stands."""

    IDLE = "idle"
    WAITING = "waiting"
    DONE = "done"
    FAILED = "failed"


class _Retrying:
    """Re-send ``_request()`` every ``ack_s`` up to ``retries`` times, then fail."""

    stage = "request"

    def __init__(self, vehicle: Peer, timeouts: Timeouts | None, me: Peer) -> None:
        self.vehicle, self.me = vehicle, me
        self.timeouts = timeouts if timeouts is not None else Timeouts()
        self.state = ControlState.IDLE
        self.error: TransferError | None = None
        self._sent_at = 0.0
        self._tries = 0

    @property
    def done(self) -> bool:
        return self.state in (ControlState.DONE, ControlState.FAILED)

    def _request(self) -> Message:
        raise NotImplementedError

    def _send(self, now: float) -> list[Message]:
        self._sent_at = now
        self._tries += 1
        return [self._request()]

    def start(self, now: float) -> list[Message]:
        self.state = ControlState.WAITING
        return self._send(now)

    def on_tick(self, now: float) -> list[Message]:
        if self.done or now - self._sent_at < self.timeouts.ack_s:
            return []
        if self._tries > self.timeouts.retries:
            self._fail(f"no answer after {self._tries} tries", result="TIMEOUT")
            return []
        return self._send(now)

    def _fail(self, message: str, *, result: str | None = None, seq: int | None = None,
              ) -> None:
        self.state = ControlState.FAILED
        self.error = TransferError(message, stage=self.stage, seq=seq, result=result,
                                   vehicle_mission="unchanged")

    def result(self) -> None:
        """Raises the TransferError if the operation failed."""
        if self.error is not None:
            raise self.error
        if self.state is not ControlState.DONE:
            raise RuntimeError(f"{self.stage} still running")


class ClearMachine(_Retrying):
    """MISSION_CLEAR_ALL until MISSION_ACK; PX4 ignores it silently while busy, hence the
    re-sends (NOTES 1.5)."""

    stage = "clear"

    def __init__(self, vehicle: Peer, *, timeouts: Timeouts | None = None, me: Peer = GCS,
                 mission_type: int = 0) -> None:
        super().__init__(vehicle, timeouts, me)
        self.mission_type = mission_type

    def _request(self) -> Message:
        return mavlink.MAVLink_mission_clear_all_message(
            self.vehicle.system, self.vehicle.component, self.mission_type)

    def on_message(self, msg: Message, now: float) -> list[Message]:
        if (self.done or msg.get_type() != "MISSION_ACK"
                or not mission_msg_for_us(msg, self.vehicle, self.me, self.mission_type)):
            return []
        if msg.type == ACCEPTED:
            self.state = ControlState.DONE
        else:
            self._fail("vehicle refused to clear its mission", result=result_name(msg.type))
        return []


class SetCurrentMachine(_Retrying):
    """Make ``seq`` the current item: MAV_CMD_DO_SET_MISSION_CURRENT, falling back to the
    legacy MISSION_SET_CURRENT when the command is UNSUPPORTED (as MAVProxy does). Success is
    the vehicle's MISSION_CURRENT broadcast with the new seq (NOTES 1.6).
    """

    stage = "set current"

    def __init__(self, vehicle: Peer, seq: int, *, timeouts: Timeouts | None = None,
                 me: Peer = GCS, legacy: bool = False) -> None:
        super().__init__(vehicle, timeouts, me)
        self.seq = seq
        self.legacy = legacy

    def _request(self) -> Message:
        if self.legacy:
            return mavlink.MAVLink_mission_set_current_message(
                self.vehicle.system, self.vehicle.component, self.seq)
        return mavlink.MAVLink_command_long_message(
            self.vehicle.system, self.vehicle.component, CMD_DO_SET_MISSION_CURRENT, 0,
            float(self.seq), 0, 0, 0, 0, 0, 0)

    def on_message(self, msg: Message, now: float) -> list[Message]:
        if self.done or not is_from(msg, self.vehicle):
            return []
        kind = msg.get_type()
        if kind == "MISSION_CURRENT" and msg.seq == self.seq:
            self.state = ControlState.DONE
        elif (kind == "COMMAND_ACK" and msg.command == CMD_DO_SET_MISSION_CURRENT
              and not self.legacy and mission_msg_for_us(msg, self.vehicle, self.me, 0)):
            if msg.result == MAV_RESULT_UNSUPPORTED:
                self.legacy, self._tries = True, 0
                return self._send(now)
            if msg.result != ACCEPTED:
                self._fail("vehicle refused the new current item", seq=self.seq,
                           result=result_name(msg.result, "MAV_RESULT"))
        return []


class CancelMachine:
    """End an upload the vehicle may still be receiving: MISSION_ACK OPERATION_CANCELLED, sent
    again in answer to each item request still arriving (a lost cancel shows as one, NOTES
    1.7), until the vehicle has been quiet for ``ack_s`` or two re-sent cancels went unheeded.

    Best effort, never fails: PX4 and our simulator go idle on the cancel, ArduPilot ignores it
    and keeps receiving until its own 8 s timeout, but lets the same GCS restart with a new
    MISSION_COUNT at once, which is how a restore or a retry proceeds there.
    """

    def __init__(self, vehicle: Peer, *, timeouts: Timeouts | None = None, me: Peer = GCS,
                 mission_type: int = 0) -> None:
        self.vehicle, self.me, self.mission_type = vehicle, me, mission_type
        self.timeouts = timeouts if timeouts is not None else Timeouts()
        self.state = ControlState.IDLE
        self.sent = 0
        self.quiet = False  # True when the vehicle stopped asking (or cancelled itself)
        self._heard_at = 0.0

    @property
    def done(self) -> bool:
        return self.state is ControlState.DONE

    def _cancel(self, now: float) -> list[Message]:
        self.sent += 1
        self._heard_at = now
        return [mavlink.MAVLink_mission_ack_message(
            self.vehicle.system, self.vehicle.component, CANCELLED, self.mission_type)]

    def start(self, now: float) -> list[Message]:
        self.state = ControlState.WAITING
        return self._cancel(now)

    def on_message(self, msg: Message, now: float) -> list[Message]:
        if self.done or not mission_msg_for_us(msg, self.vehicle, self.me, self.mission_type):
            return []
        if msg.get_type() == "MISSION_ACK":  # the vehicle ended the transfer itself
            self.state, self.quiet = ControlState.DONE, True
        elif msg.get_type() in _REQUESTS:
            if self.sent > _CANCEL_RESENDS:
                self.state = ControlState.DONE
                return []
            return self._cancel(now)
        return []

    def on_tick(self, now: float) -> list[Message]:
        if not self.done and now - self._heard_at >= self.timeouts.ack_s:
            self.state, self.quiet = ControlState.DONE, True
        return []
