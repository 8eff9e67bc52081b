"""Mission download as a state machine: REQUEST_LIST, then one REQUEST_INT per item, in order."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from gcs_planner.link.mav import GCS, Message, Peer, mavlink, msg_to_item, result_name
from gcs_planner.link.transfer import RttEstimator, Timeouts, TransferError, mission_msg_for_us
from gcs_planner.mission.items import ItemValueError, MissionItem
from gcs_planner.progress import ProgressEvent, ProgressFn, report

__all__ = ["DownloadState", "DownloadResult", "DownloadMachine", "cancel_message"]

ACCEPTED, CANCELLED = 0, 15
_ERRORS_FATAL = 3
_ITEMS = ("MISSION_ITEM_INT", "MISSION_ITEM")


class DownloadState(Enum):
    """Where a download stands (NOTES 1.4)."""

    IDLE = "idle"
    WAIT_COUNT = "wait_count"
    RECEIVING = "receiving"
    DONE = "done"
    FAILED = "failed"


@dataclass(frozen=True, slots=True)
class DownloadResult:
    """The vehicle's items, wire numbering (ArduPilot: home at seq 0); ``rtt_s`` is the
    smoothed round trip measured (None without a clean sample), ``rerequests`` how many item
    requests were sent again."""

    items: tuple[MissionItem, ...]
    elapsed_s: float
    rtt_s: float | None = None
    rerequests: int = 0


class DownloadMachine:
    """Read the vehicle's list of ``mission_type``.

    Requests strictly in order (PX4 aborts on anything but the next or previous seq),
    re-requests the missing item after ``Timeouts.item_retry`` (the spec's 250 ms until the
    round trip is measured, then the measured one, bounded) and fails after ``idle_s``
    without a new item; duplicates and out-of-order items are dropped. Ends with MISSION_ACK
    ACCEPTED, which MAVProxy forgets and PX4 then waits 5 s for (NOTES 1.4).
    """

    def __init__(self, vehicle: Peer, *, timeouts: Timeouts | None = None, me: Peer = GCS,
                 progress: ProgressFn | None = None, mission_type: int = 0,
                 stage: str = "download") -> None:
        self.vehicle, self.me, self.mission_type, self.stage = vehicle, me, mission_type, stage
        self.timeouts = timeouts if timeouts is not None else Timeouts()
        self.progress = progress
        self.state = DownloadState.IDLE
        self.count: int | None = None
        self.items: list[MissionItem] = []
        self.error: TransferError | None = None
        self._result: DownloadResult | None = None
        self._t0 = self._sent_at = self._heard_at = 0.0
        self._tries = 0
        self._errors: list[int] = []  # error ACKs since the last progress
        self.rtt = RttEstimator()
        self.rerequests = 0
        self._asked: tuple[int, float, bool] | None = None  # (seq, first sent, sent again)

    @property
    def done(self) -> bool:
        return self.state in (DownloadState.DONE, DownloadState.FAILED)

    def result(self) -> DownloadResult:
        """The items; raises the TransferError if the download failed."""
        if self.error is not None:
            raise self.error
        if self._result is None:
            raise RuntimeError("download still running")
        return self._result

    def start(self, now: float) -> list[Message]:
        self._t0 = self._heard_at = now
        self.state = DownloadState.WAIT_COUNT
        return [self._request_list(now)]

    def _request_list(self, now: float) -> Message:
        self._sent_at = now
        self._tries += 1
        return mavlink.MAVLink_mission_request_list_message(
            self.vehicle.system, self.vehicle.component, self.mission_type)

    def _request(self, now: float) -> Message:
        self._sent_at = now
        seq = len(self.items)
        if self._asked is not None and self._asked[0] == seq:
            self._asked = (seq, self._asked[1], True)
            self.rerequests += 1
        else:
            self._asked = (seq, now, False)
        return mavlink.MAVLink_mission_request_int_message(
            self.vehicle.system, self.vehicle.component, len(self.items), self.mission_type)

    def on_message(self, msg: Message, now: float) -> list[Message]:
        if self.done or not mission_msg_for_us(msg, self.vehicle, self.me, self.mission_type):
            return []
        kind = msg.get_type()
        if kind == "MISSION_COUNT" and self.state is DownloadState.WAIT_COUNT:
            return self._on_count(msg.count, now)
        if kind in _ITEMS and self.state is DownloadState.RECEIVING:
            return self._on_item(msg, now)
        if kind == "MISSION_ACK" and msg.type != ACCEPTED:
            return self._on_error(msg.type, now)
        return []

    def _on_error(self, code: int, now: float) -> list[Message]:
        # An error ACK may be stale (ArduPilot's answer to a duplicate of an earlier
        # upload's last item), so ask again at once; only a repeated refusal is fatal.
        self._errors.append(code)
        if len(self._errors) >= _ERRORS_FATAL:
            self._fail("vehicle refused the download", seq=self._next_seq(),
                       result=result_name(code))
            return []
        if self.state is DownloadState.WAIT_COUNT:
            return [self._request_list(now)]
        return [self._request(now)]

    def _next_seq(self) -> int | None:
        return len(self.items) if self.state is DownloadState.RECEIVING else None

    def _on_count(self, count: int, now: float) -> list[Message]:
        if self._tries == 1:  # REQUEST_LIST sent once: an unambiguous round trip
            self.rtt.sample(now - self._sent_at)
        self.count, self._heard_at, self._errors = count, now, []
        if count == 0:
            return self._finish(now)
        self.state = DownloadState.RECEIVING
        return [self._request(now)]

    def _on_item(self, msg: Message, now: float) -> list[Message]:
        if msg.seq != len(self.items):
            return []  # duplicate or out of order: the pending request stands
        try:
            item = msg_to_item(msg)
        except ItemValueError as err:
            self._fail(f"vehicle sent an invalid item: {err}", seq=msg.seq, result="INVALID")
            return []
        self.items.append(item)
        self._heard_at, self._errors = now, []
        if self._asked is not None and self._asked[0] == msg.seq and not self._asked[2]:
            self.rtt.sample(now - self._asked[1])  # Karn: only requests sent once
        assert self.count is not None
        report(self.progress, ProgressEvent(self.stage, len(self.items), self.count,
                                            seq=item.seq))
        if len(self.items) == self.count:
            return self._finish(now)
        return [self._request(now)]

    def _finish(self, now: float) -> list[Message]:
        self.state = DownloadState.DONE
        self._result = DownloadResult(tuple(self.items), now - self._t0, self.rtt.srtt_s,
                                      self.rerequests)
        return [mavlink.MAVLink_mission_ack_message(
            self.vehicle.system, self.vehicle.component, ACCEPTED, self.mission_type)]

    def on_tick(self, now: float) -> list[Message]:
        if self.done:
            return []
        limit = self.timeouts.deadline_s(self.count or 0)
        if now - self._t0 > limit:
            self._fail(f"not complete within {limit:g} s", seq=self._next_seq(),
                       result="TIMEOUT")
            return []
        if self.state is DownloadState.WAIT_COUNT:
            if now - self._sent_at < self.timeouts.ack_s:
                return []
            if self._tries > self.timeouts.retries:
                self._fail(f"no MISSION_COUNT after {self._tries} MISSION_REQUEST_LIST",
                           result="TIMEOUT")
                return []
            return [self._request_list(now)]
        if now - self._heard_at > self.timeouts.idle_s:
            self._fail(f"no item for {self.timeouts.idle_s:g} s", seq=self._next_seq(),
                       result="TIMEOUT")
            return []
        if now - self._sent_at >= self.timeouts.item_retry(self.rtt):
            return [self._request(now)]
        return []

    def _fail(self, message: str, *, seq: int | None = None, result: str | None = None) -> None:
        self.state = DownloadState.FAILED
        self.error = TransferError(message, stage=self.stage, seq=seq, result=result)


def cancel_message(vehicle: Peer, mission_type: int = 0) -> Message:
    """MISSION_ACK OPERATION_CANCELLED to ``vehicle``: the spec's way for either side to end
    a transfer (NOTES 1.7); PX4 and our simulator go idle on it, ArduPilot ignores it."""
    return mavlink.MAVLink_mission_ack_message(vehicle.system, vehicle.component, CANCELLED,
                                               mission_type)
