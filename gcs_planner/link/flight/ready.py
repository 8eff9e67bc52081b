"""Readiness: wait, without arming, until the vehicle has the position estimate arming needs."""

from __future__ import annotations

import math

from gcs_planner.errors import OperationError
from gcs_planner.link.control import CommandMachine
from gcs_planner.link.flight.machine import Step
from gcs_planner.link.mav import GCS, Message, Peer, mavlink
from gcs_planner.link.transfer import Timeouts
from gcs_planner.progress import ProgressEvent, ProgressFn, report

__all__ = ["ReadyMachine"]

_EKF_REPORT = mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT
_HAS_POSITION = mavlink.EKF_POS_HORIZ_ABS | mavlink.EKF_PRED_POS_HORIZ_ABS
_NOTE_S = 0.5  # the reason goes to progress at least this often


class ReadyMachine(Step[None]):
    """Ends once the vehicle has an absolute horizontal position estimate.

    ArduPilot refuses to arm ("Need Position Estimate") until its EKF has an absolute
    horizontal position outside constant-position mode; its EKF_STATUS_REPORT says when
    (asked for first at 1 Hz, since a fresh link gets none). A vehicle that sends no such
    report within ``ekf_wait_s`` (PX4, the simulator) is ready once it reports a position
    other than 0, 0. Not ready within ``timeout_s`` (counted from that request's end): it
    fails (NOT_READY) naming what the EKF said and the vehicle's last STATUSTEXT. The
    reason goes to ``progress`` (stage ``ready``) meanwhile.
    """

    def __init__(self, vehicle: Peer, *, timeout_s: float = 120.0, ekf_wait_s: float = 3.0,
                 progress: ProgressFn | None = None, me: Peer = GCS) -> None:
        super().__init__(vehicle, me=me)
        self.timeout_s, self.ekf_wait_s, self.progress = timeout_s, ekf_wait_s, progress
        self.request = CommandMachine(vehicle, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                                      (float(_EKF_REPORT), 1e6),
                                      timeouts=Timeouts(ack_s=1.5, retries=1), me=me)
        self.note = "waiting for a position estimate"
        self.said: str | None = None
        self.ekf_seen = False
        self._t0 = math.inf  # when the request ended: the waits count from there
        self._noted_at = -math.inf

    def _begin(self, now: float) -> list[Message]:
        self._report(now)
        return self.request.start(now)

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        out = self._request(self.request.on_message(msg, now), now)
        kind = msg.get_type()
        if kind == "STATUSTEXT":
            self.said = msg.text
        elif kind == "EKF_STATUS_REPORT":
            self.ekf_seen = True
            if msg.flags & _HAS_POSITION and not msg.flags & mavlink.EKF_CONST_POS_MODE:
                self._finish(None)
                return out
            self.note = f"EKF flags 0x{msg.flags:x}: no absolute position yet"
            self._report(now)
        elif kind == "GLOBAL_POSITION_INT":
            if not self.ekf_seen and now - self._t0 >= self.ekf_wait_s and (msg.lat or msg.lon):
                self._finish(None)
                return out
            self._report(now)
        return out

    def _on_tick(self, now: float) -> list[Message]:
        out = self._request(self.request.on_tick(now), now)
        if now - self._t0 >= self.timeout_s:
            said = f"; the vehicle says {self.said!r}" if self.said else ""
            self._fail(OperationError(f"the vehicle had no position estimate within "
                                      f"{self.timeout_s:g} s ({self.note}){said}", stage="fly",
                                      result="NOT_READY"))
        elif now - self._noted_at >= _NOTE_S:
            self._report(now)
        return out

    def _request(self, out: list[Message], now: float) -> list[Message]:
        """The EKF report's request: its end (ACK or none, the fallback decides) starts the
        clock of the waits."""
        if self.request.done and math.isinf(self._t0):
            self._t0 = now
        return out

    def _report(self, now: float) -> None:
        self._noted_at = now
        report(self.progress, ProgressEvent("ready", 0, 1, info=self.note))
