"""The skeleton of the flight's machines: state, one outcome or one error, the vehicle filter.

Like the transfers (``link.transfer.Machine``) they are fed ``on_message(msg, now)`` and
``on_tick(now)``, return what to send, and hold no socket and no clock; unlike them they
are not mission transfers, so they take any message from the vehicle (HEARTBEAT, STATUSTEXT,
EKF_STATUS_REPORT) and their errors are plain ``OperationError`` lines of stage ``fly``.
"""

from __future__ import annotations

from enum import Enum
from typing import Generic, TypeVar

from gcs_planner.errors import OperationError
from gcs_planner.link.mav import GCS, Message, Peer, is_from

__all__ = ["StepState", "Step"]

R = TypeVar("R")


class StepState(Enum):
    """Where a step of the flight stands."""

    IDLE = "idle"
    RUNNING = "running"
    DONE = "done"
    FAILED = "failed"


class Step(Generic[R]):
    """One machine of the flight; subclasses give ``_begin``, ``_on_message`` (fed only
    the vehicle's messages) and ``_on_tick``, and end with ``_finish`` or ``_fail``."""

    def __init__(self, vehicle: Peer, *, me: Peer = GCS) -> None:
        self.vehicle, self.me = vehicle, me
        self.state = StepState.IDLE
        self.error: OperationError | None = None
        self._result: R

    @property
    def done(self) -> bool:
        return self.state in (StepState.DONE, StepState.FAILED)

    def result(self) -> R:
        """The outcome; raises the OperationError that ended the step."""
        if self.error is not None:
            raise self.error
        if self.state is not StepState.DONE:
            raise RuntimeError(f"{type(self).__name__} still running")
        return self._result

    def start(self, now: float) -> list[Message]:
        self.state = StepState.RUNNING
        return self._begin(now)

    def on_message(self, msg: Message, now: float) -> list[Message]:
        if self.state is not StepState.RUNNING or not is_from(msg, self.vehicle):
            return []
        return self._on_message(msg, now)

    def on_tick(self, now: float) -> list[Message]:
        return self._on_tick(now) if self.state is StepState.RUNNING else []

    def _begin(self, now: float) -> list[Message]:
        return []

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        return []

    def _on_tick(self, now: float) -> list[Message]:
        return []

    def _finish(self, result: R) -> None:
        self._result = result
        self.state = StepState.DONE

    def _fail(self, error: OperationError) -> None:
        self.error, self.state = error, StepState.FAILED

