"""Mission upload as a state machine: COUNT until the first request, then serve the vehicle."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from gcs_planner.link.mav import GCS, Message, Peer, item_to_msg, mavlink, result_name
from gcs_planner.link.transfer import RESULT_FIELDS, Machine, Timeouts, VehicleMission
from gcs_planner.mission.items import MissionItem
from gcs_planner.progress import ProgressEvent, ProgressFn, report

__all__ = ["UploadState", "UploadResult", "UploadMachine"]

logger = logging.getLogger(__name__)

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


class UploadMachine(Machine[UploadState, UploadResult]):
    """Upload ``items`` (the wire list, seq 0..n-1) to ``vehicle``.

    The vehicle drives: we re-send MISSION_COUNT only until item 0 is requested, then answer
    MISSION_REQUEST and MISSION_REQUEST_INT alike with MISSION_ITEM_INT (a repeated request
    with ``Timeouts.repeat_copies`` copies) and never push items on our own timer, except the
    last one when the final ACK went missing (NOTES 5.4).
    ``mixed_on_failure`` says whether the vehicle overwrites its list as items arrive
    (ArduPilot's mission and rally points, ``MissionProtocol.atomic_list``), so a failure
    after COUNT may leave old and new items mixed; ``mission_type`` picks the list.
    """

    stage = "upload"

    def __init__(self, items: Sequence[MissionItem], vehicle: Peer, *,
                 timeouts: Timeouts | None = None, me: Peer = GCS,
                 mixed_on_failure: bool = True, progress: ProgressFn | None = None,
                 mission_type: int = 0) -> None:
        super().__init__(vehicle, UploadState.SEND_COUNT, timeouts=timeouts, me=me,
                         mission_type=mission_type)
        self.items = tuple(items)
        self.mixed_on_failure = mixed_on_failure
        self.progress = progress
        self.served: set[int] = set()
        self.last_seq: int | None = None
        self._pending: tuple[float, str, int | None, int] | None = None

    def _request(self) -> Message:
        return mavlink.MAVLink_mission_count_message(
            self.vehicle.system, self.vehicle.component, len(self.items), self.mission_type)

    def _no_answer(self) -> str:
        return f"vehicle did not request item 0 after {self._tries} MISSION_COUNT"

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        kind = msg.get_type()
        if kind in _REQUESTS:
            return self._on_request(msg.seq, now)
        if kind == "MISSION_ACK":
            self._on_ack(msg.type, now)
        return []

    def _on_request(self, seq: int, now: float) -> list[Message]:
        if seq >= len(self.items):
            self._fail(f"vehicle requested item {seq} of a {len(self.items)}-item {self.noun}",
                       seq=seq)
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
        if code == mavlink.MAV_MISSION_ACCEPTED:
            if len(self.served) == len(self.items):
                self._complete(now, acked=True)
            else:  # a stale ACCEPTED, e.g. a PX4 re-ACK of an earlier upload
                logger.debug("ignoring ACCEPTED with %d of %d items served",
                             len(self.served), len(self.items))
            return
        if code == mavlink.MAV_MISSION_INVALID_SEQUENCE:  # ArduPilot: non-terminal (NOTES 1.7)
            return
        if self.state is UploadState.CONFIRM:  # ArduPilot: ERROR to a repeat of the last item
            self._complete(now, acked=False)
            return
        # A stale error (e.g. ArduPilot's ERROR to a duplicate of an earlier upload's last
        # item) must not end this upload: fail only if the vehicle then stops requesting.
        seq = self.last_seq if self.state is not UploadState.SEND_COUNT else None
        if self._pending is None:
            self._pending = (now, result_name(code), seq, code)

    def _fail_pending(self) -> None:
        assert self._pending is not None
        _, name, seq, code = self._pending
        what = f"rejected the {self.noun}" if seq is None else "rejected the item"
        if code == mavlink.MAV_MISSION_OPERATION_CANCELLED:  # ArduPilot's timeout, PX4 cancel
            what = "cancelled the upload"
        self._fail(f"vehicle {what}", seq=seq, result=name,
                   field=RESULT_FIELDS.get(code) if seq is not None else None)

    def _on_tick(self, now: float) -> list[Message]:
        if self._overdue(now, len(self.items), "no result", seq=self.last_seq):
            return []
        if self._pending is not None and now - self._pending[0] >= self.timeouts.error_grace_s:
            self._fail_pending()
            return []
        if self.state is UploadState.SEND_COUNT:
            return self._retry(now)
        all_served = len(self.served) == len(self.items)
        # after the last item the vehicle owes only its ACK, so wait ack_s, not idle_s
        wait = self.timeouts.ack_s if all_served else self.timeouts.idle_s
        if now - self._heard_at < wait or self._pending is not None:
            return []
        if not all_served:
            self._fail(f"vehicle stopped requesting items ({len(self.served)} of "
                       f"{len(self.items)} served)", seq=self.last_seq, result="TIMEOUT")
            return []
        return self._resend_last(now)

    def _resend_last(self, now: float) -> list[Message]:
        if self.state is UploadState.CONFIRM and self._tries > self.timeouts.final_resends:
            self._complete(now, acked=False)
            return []
        if self.state is not UploadState.CONFIRM:
            self.state, self._tries = UploadState.CONFIRM, 0
        self._tries += 1
        self._heard_at = now
        logger.info("final ACK missing; re-sending item %d", len(self.items) - 1)
        return [item_to_msg(self.items[-1], self.vehicle)]

    def _complete(self, now: float, *, acked: bool) -> None:
        self._finish(UploadResult(len(self.items), acked, self.last_seq, now - self._t0))

    def _left_behind(self, result: str | None) -> VehicleMission:
        if not self.mixed_on_failure:
            return "unchanged"  # atomic store
        if self.state is UploadState.SEND_COUNT and result != "TIMEOUT" and not self.served:
            return "unchanged"  # COUNT refused (e.g. NO_SPACE) before anything was written
        # ArduPilot truncates its mission at COUNT and overwrites slots as items arrive.
        return "mixed" if self.served else "unknown"
