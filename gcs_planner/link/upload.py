"""Mission upload as a state machine: COUNT until the first request, then serve the vehicle."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from gcs_planner.link.mav import GCS, Message, Peer, item_to_msg, mavlink, result_name
from gcs_planner.link.transfer import (
    RESULT_FIELDS,
    Timeouts,
    TransferError,
    VehicleMission,
    mission_msg_for_us,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.progress import ProgressEvent, ProgressFn, report

__all__ = ["UploadState", "UploadResult", "UploadMachine"]

logger = logging.getLogger(__name__)

ACCEPTED, INVALID_SEQUENCE, CANCELLED = 0, 13, 15
_REQUESTS = ("MISSION_REQUEST", "MISSION_REQUEST_INT")


class UploadState(Enum):
    """Where an upload stands (NOTES 5.1)."""

    IDLE = "idle"
    SEND_COUNT = "send_count"
    SERVING = "serving"
    CONFIRM = "confirm"  # every item served, final ACK missing: re-sending the last item
    DONE = "done"
    FAILED = "failed"


@dataclass(frozen=True, slots=True)
class UploadResult:
    """Outcome of an upload: ``acked`` is False when the final ACCEPTED never came (or the
    vehicle answered the re-sent last item with ERROR), so only a read-back can confirm it.
    """

    count: int
    acked: bool
    last_seq: int | None
    elapsed_s: float


class UploadMachine:
    """Upload ``items`` (the wire list, seq 0..n-1) to ``vehicle``.

    The vehicle drives: we re-send MISSION_COUNT only until item 0 is requested, then answer
    MISSION_REQUEST and MISSION_REQUEST_INT alike with MISSION_ITEM_INT (a repeated request
    with ``Timeouts.repeat_copies`` copies) and never push items on our own timer, except the
    last one when the final ACK went missing (NOTES 5.4).
    ``mixed_on_failure`` says whether the vehicle overwrites its mission as items arrive
    (ArduPilot), so a failure after COUNT may leave old and new items mixed.
    """

    def __init__(self, items: Sequence[MissionItem], vehicle: Peer, *,
                 timeouts: Timeouts | None = None, me: Peer = GCS,
                 mixed_on_failure: bool = True, progress: ProgressFn | None = None,
                 mission_type: int = 0) -> None:
        self.items = tuple(items)
        self.vehicle, self.me, self.mission_type = vehicle, me, mission_type
        self.timeouts = timeouts if timeouts is not None else Timeouts()
        self.mixed_on_failure = mixed_on_failure
        self.progress = progress
        self.state = UploadState.IDLE
        self.served: set[int] = set()
        self.last_seq: int | None = None
        self.error: TransferError | None = None
        self._result: UploadResult | None = None
        self._t0 = self._sent_at = self._heard_at = 0.0
        self._tries = 0
        self._pending: tuple[float, str, int | None, int] | None = None

    @property
    def done(self) -> bool:
        return self.state in (UploadState.DONE, UploadState.FAILED)

    def result(self) -> UploadResult:
        """The outcome; raises the TransferError if the upload failed."""
        if self.error is not None:
            raise self.error
        if self._result is None:
            raise RuntimeError("upload still running")
        return self._result

    def start(self, now: float) -> list[Message]:
        self._t0 = now
        self.state = UploadState.SEND_COUNT
        return [self._count(now)]

    def _count(self, now: float) -> Message:
        self._sent_at = now
        self._tries += 1
        return mavlink.MAVLink_mission_count_message(
            self.vehicle.system, self.vehicle.component, len(self.items), self.mission_type)

    def on_message(self, msg: Message, now: float) -> list[Message]:
        if self.done or not mission_msg_for_us(msg, self.vehicle, self.me, self.mission_type):
            return []
        kind = msg.get_type()
        if kind in _REQUESTS:
            return self._on_request(msg.seq, now)
        if kind == "MISSION_ACK":
            self._on_ack(msg.type, now)
        return []

    def _on_request(self, seq: int, now: float) -> list[Message]:
        if seq >= len(self.items):
            self._fail(f"vehicle requested item {seq} of a {len(self.items)}-item mission",
                       now, seq=seq)
            return []
        self._heard_at = now
        self._pending = None  # the vehicle goes on: an error ACK before this was stale
        again = seq in self.served
        if self.state is UploadState.SEND_COUNT or not again:
            self.state = UploadState.SERVING
        self.served.add(seq)
        self.last_seq = seq
        report(self.progress, ProgressEvent("upload", len(self.served), len(self.items), seq=seq))
        # A repeated request means this item or the vehicle's next request was lost. ArduPilot
        # gives up 8 s after its last received item, re-requesting only every 1 s (NOTES 1.8),
        # so at 30 % loss one answer per request loses most 300-item uploads; a second copy
        # gets ArduPilot's non-terminal INVALID_SEQUENCE or is ignored (PX4) if not needed.
        copies = self.timeouts.repeat_copies if again and seq < len(self.items) - 1 else 1
        return [item_to_msg(self.items[seq], self.vehicle)] * copies

    def _on_ack(self, code: int, now: float) -> None:
        if code == ACCEPTED:
            if len(self.served) == len(self.items):
                self._finish(now, acked=True)
            else:  # a stale ACCEPTED, e.g. a PX4 re-ACK of an earlier upload
                logger.debug("ignoring ACCEPTED with %d of %d items served",
                             len(self.served), len(self.items))
            return
        if code == INVALID_SEQUENCE:  # ArduPilot: non-terminal, it re-requests (NOTES 1.7)
            return
        if self.state is UploadState.CONFIRM:  # ArduPilot: ERROR to a repeat of the last item
            self._finish(now, acked=False)
            return
        # A stale error (e.g. ArduPilot's ERROR to a duplicate of an earlier upload's last
        # item) must not end this upload: fail only if the vehicle then stops requesting.
        seq = self.last_seq if self.state is not UploadState.SEND_COUNT else None
        if self._pending is None:
            self._pending = (now, result_name(code), seq, code)

    def _fail_pending(self, now: float) -> None:
        assert self._pending is not None
        _, name, seq, code = self._pending
        what = "rejected the mission" if seq is None else "rejected the item"
        if code == CANCELLED:  # ArduPilot's own upload timeout, or a PX4 cancel
            what = "cancelled the upload"
        self._fail(f"vehicle {what}", now, seq=seq, result=name,
                   field=RESULT_FIELDS.get(code) if seq is not None else None)

    def on_tick(self, now: float) -> list[Message]:
        if self.done:
            return []
        if now - self._t0 > self.timeouts.deadline_s(len(self.items)):
            self._fail(f"no result within {self.timeouts.deadline_s(len(self.items)):g} s",
                       now, seq=self.last_seq, result="TIMEOUT")
            return []
        if self._pending is not None and now - self._pending[0] >= self.timeouts.error_grace_s:
            self._fail_pending(now)
            return []
        if self.state is UploadState.SEND_COUNT:
            return self._tick_count(now)
        all_served = len(self.served) == len(self.items)
        # after the last item the vehicle owes only its ACK, so wait ack_s, not idle_s
        wait = self.timeouts.ack_s if all_served else self.timeouts.idle_s
        if now - self._heard_at < wait or self._pending is not None:
            return []
        if not all_served:
            self._fail(f"vehicle stopped requesting items ({len(self.served)} of "
                       f"{len(self.items)} served)", now, seq=self.last_seq, result="TIMEOUT")
            return []
        return self._resend_last(now)

    def _tick_count(self, now: float) -> list[Message]:
        if now - self._sent_at < self.timeouts.ack_s:
            return []
        if self._tries > self.timeouts.retries:
            self._fail(f"vehicle did not request item 0 after {self._tries} MISSION_COUNT",
                       now, result="TIMEOUT")
            return []
        return [self._count(now)]

    def _resend_last(self, now: float) -> list[Message]:
        if self.state is UploadState.CONFIRM and self._tries > self.timeouts.final_resends:
            self._finish(now, acked=False)
            return []
        if self.state is not UploadState.CONFIRM:
            self.state, self._tries = UploadState.CONFIRM, 0
        self._tries += 1
        self._heard_at = now
        logger.info("final ACK missing; re-sending item %d", len(self.items) - 1)
        return [item_to_msg(self.items[-1], self.vehicle)]

    def _finish(self, now: float, *, acked: bool) -> None:
        self.state = UploadState.DONE
        self._result = UploadResult(len(self.items), acked, self.last_seq, now - self._t0)

    def _fail(self, message: str, now: float, *, seq: int | None = None,
              result: str | None = None, field: str | None = None) -> None:
        rejected_count = (self.state is UploadState.SEND_COUNT and result != "TIMEOUT"
                          and not self.served)
        self.state = UploadState.FAILED
        self.error = TransferError(message, stage="upload", seq=seq, result=result,
                                   field=field, vehicle_mission=self._left_behind(rejected_count))

    def _left_behind(self, rejected_count: bool) -> VehicleMission:
        if not self.mixed_on_failure or rejected_count:
            return "unchanged"  # atomic store, or COUNT refused (e.g. NO_SPACE) before writing
        # ArduPilot truncates its mission at COUNT and overwrites slots as items arrive.
        return "mixed" if self.served else "unknown"
