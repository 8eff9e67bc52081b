"""Commands, clear, set-current and cancel as state machines: one request, re-sent until
answered."""

from __future__ import annotations

from collections.abc import Sequence
from enum import Enum
from typing import TypeVar

from gcs_planner.link.mav import GCS, Message, Peer, command_long, mavlink, result_name
from gcs_planner.link.transfer import Machine, Timeouts

__all__ = ["ControlState", "CommandMachine", "ClearMachine", "SetCurrentMachine",
           "CancelMachine", "cancel_message"]

R = TypeVar("R")
_CANCEL_RESENDS = 2  # 3 cancels reach the vehicle 97 % of the time at 30 % loss
_REQUESTS = ("MISSION_REQUEST", "MISSION_REQUEST_INT")


class ControlState(Enum):
    """Where a command, clear, set-current or cancel stands."""

    IDLE = "idle"
    WAITING = "waiting"
    DONE = "done"
    FAILED = "failed"


class _Control(Machine[ControlState, R]):
    """A machine that waits for one answer to one request (re-sent): the opening is all."""

    def __init__(self, vehicle: Peer, *, timeouts: Timeouts | None = None, me: Peer = GCS,
                 mission_type: int = 0) -> None:
        super().__init__(vehicle, ControlState.WAITING, timeouts=timeouts, me=me,
                         mission_type=mission_type)


class CommandMachine(_Control[int]):
    """COMMAND_LONG ``command`` with ``params``, re-sent every ``ack_s`` (``confirmation``
    counting the re-sends, as the command protocol asks) until the vehicle's COMMAND_ACK for
    it; the outcome is that ACK's MAV_RESULT, whatever it is, for the caller to judge."""

    stage = "command"

    def __init__(self, vehicle: Peer, command: int, params: Sequence[float] = (), *,
                 timeouts: Timeouts | None = None, me: Peer = GCS) -> None:
        super().__init__(vehicle, timeouts=timeouts, me=me)
        self.command, self.params = command, tuple(params)

    def _request(self) -> Message:
        return command_long(self.vehicle, self.command, self.params,
                            confirmation=self._tries - 1)

    def _no_answer(self) -> str:
        return f"no COMMAND_ACK for command {self.command}"

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        if msg.get_type() == "COMMAND_ACK" and msg.command == self.command:
            self._finish(int(msg.result))
        return []


class ClearMachine(_Control[None]):
    """MISSION_CLEAR_ALL until MISSION_ACK; PX4 ignores it silently while busy, hence the
    re-sends (NOTES 1.5)."""

    stage = "clear"

    def _request(self) -> Message:
        return mavlink.MAVLink_mission_clear_all_message(
            self.vehicle.system, self.vehicle.component, self.mission_type)

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        if msg.get_type() != "MISSION_ACK":
            return []
        if msg.type == mavlink.MAV_MISSION_ACCEPTED:
            self._finish(None)
        else:
            self._fail("vehicle refused to clear its mission", result=result_name(msg.type))
        return []


class SetCurrentMachine(CommandMachine):
    """Make ``seq`` the current item: MAV_CMD_DO_SET_MISSION_CURRENT, falling back to the
    legacy MISSION_SET_CURRENT when the command is UNSUPPORTED (as MAVProxy does). Success is
    the vehicle's MISSION_CURRENT broadcast with the new seq (NOTES 1.6); the outcome says
    whether the fallback was used.
    """

    stage = "set current"

    def __init__(self, vehicle: Peer, seq: int, *, timeouts: Timeouts | None = None,
                 me: Peer = GCS, legacy: bool = False) -> None:
        super().__init__(vehicle, mavlink.MAV_CMD_DO_SET_MISSION_CURRENT, (seq,),
                         timeouts=timeouts, me=me)
        self.seq, self.legacy = seq, legacy

    def _request(self) -> Message:
        if self.legacy:
            return mavlink.MAVLink_mission_set_current_message(
                self.vehicle.system, self.vehicle.component, self.seq)
        return super()._request()

    def _no_answer(self) -> str:
        return f"no answer after {self._tries} tries"

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        kind = msg.get_type()
        if kind == "MISSION_CURRENT" and msg.seq == self.seq:
            self._finish(self.legacy)
        elif kind == "COMMAND_ACK" and msg.command == self.command and not self.legacy:
            if msg.result == mavlink.MAV_RESULT_UNSUPPORTED:
                self.legacy, self._tries = True, 0
                return self._send(now)
            if msg.result != mavlink.MAV_RESULT_ACCEPTED:
                self._fail("vehicle refused the new current item", seq=self.seq,
                           result=result_name(msg.result, "MAV_RESULT"))
        return []


def cancel_message(vehicle: Peer, mission_type: int = 0) -> Message:
    """MISSION_ACK OPERATION_CANCELLED to ``vehicle``: the spec's way for either side to end
    a transfer (NOTES 1.7); PX4 and our simulator go idle on it, ArduPilot ignores it."""
    return mavlink.MAVLink_mission_ack_message(
        vehicle.system, vehicle.component, mavlink.MAV_MISSION_OPERATION_CANCELLED, mission_type)


class CancelMachine(_Control[bool]):
    """End an upload the vehicle may still be receiving: MISSION_ACK OPERATION_CANCELLED, sent
    again in answer to each item request still arriving (a lost cancel shows as one, NOTES
    1.7), until the vehicle has been quiet for ``ack_s`` or two re-sent cancels went unheeded.
    The outcome is True when the vehicle went quiet (or cancelled itself).

    Best effort, never fails: PX4 and our simulator go idle on the cancel, ArduPilot ignores it
    and keeps receiving until its own 8 s timeout, but lets the same GCS restart with a new
    MISSION_COUNT at once, which is how a restore or a retry proceeds there.
    """

    stage = "cancel"

    def _request(self) -> Message:
        return cancel_message(self.vehicle, self.mission_type)

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        if msg.get_type() == "MISSION_ACK":  # the vehicle ended the transfer itself
            self._finish(True)
        elif msg.get_type() in _REQUESTS:
            if self._tries > _CANCEL_RESENDS:
                self._finish(False)
                return []
            return self._send(now)
        return []

    def _on_tick(self, now: float) -> list[Message]:
        if now - self._sent_at >= self.timeouts.ack_s:
            self._finish(True)
        return []
