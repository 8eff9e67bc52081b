"""Mission download as a state machine: REQUEST_LIST, then one REQUEST_INT per item, in order."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from gcs_planner.link.mav import GCS, Message, Peer, mavlink, msg_to_item, result_name
from gcs_planner.link.transfer import Machine, RttEstimator, Timeouts
from gcs_planner.mission.items import ItemValueError, MissionItem
from gcs_planner.progress import ProgressEvent, ProgressFn, report

__all__ = ["DownloadState", "DownloadResult", "DownloadMachine"]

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


class DownloadMachine(Machine[DownloadState, DownloadResult]):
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
        super().__init__(vehicle, DownloadState.WAIT_COUNT, timeouts=timeouts, me=me,
                         mission_type=mission_type)
        self.stage, self.progress = stage, progress
        self.count: int | None = None
        self.items: list[MissionItem] = []
        self._errors: list[int] = []  # error ACKs since the last progress
        self.rtt = RttEstimator()
        self.rerequests = 0
        self._asked: tuple[int, float, bool] | None = None  # (seq, first sent, sent again)

    def _request(self) -> Message:
        return mavlink.MAVLink_mission_request_list_message(
            self.vehicle.system, self.vehicle.component, self.mission_type)

    def _no_answer(self) -> str:
        return f"no MISSION_COUNT after {self._tries} MISSION_REQUEST_LIST"

    def _ask_item(self, now: float) -> Message:
        self._sent_at = now
        seq = len(self.items)
        if self._asked is not None and self._asked[0] == seq:
            self._asked = (seq, self._asked[1], True)
            self.rerequests += 1
        else:
            self._asked = (seq, now, False)
        return mavlink.MAVLink_mission_request_int_message(
            self.vehicle.system, self.vehicle.component, seq, self.mission_type)

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        kind = msg.get_type()
        if kind == "MISSION_COUNT" and self.state is DownloadState.WAIT_COUNT:
            return self._on_count(msg.count, now)
        if kind in _ITEMS and self.state is DownloadState.RECEIVING:
            return self._on_item(msg, now)
        if kind == "MISSION_ACK" and msg.type != mavlink.MAV_MISSION_ACCEPTED:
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
            return self._send(now)
        return [self._ask_item(now)]

    def _next_seq(self) -> int | None:
        return len(self.items) if self.state is DownloadState.RECEIVING else None

    def _on_count(self, count: int, now: float) -> list[Message]:
        if self._tries == 1:  # REQUEST_LIST sent once: an unambiguous round trip
            self.rtt.sample(now - self._sent_at)
        self.count, self._heard_at, self._errors = count, now, []
        if count == 0:
            return self._complete(now)
        self.state = DownloadState.RECEIVING
        return [self._ask_item(now)]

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
            return self._complete(now)
        return [self._ask_item(now)]

    def _complete(self, now: float) -> list[Message]:
        self._finish(DownloadResult(tuple(self.items), now - self._t0, self.rtt.srtt_s,
                                    self.rerequests))
        return [mavlink.MAVLink_mission_ack_message(
            self.vehicle.system, self.vehicle.component, mavlink.MAV_MISSION_ACCEPTED,
            self.mission_type)]

    def _on_tick(self, now: float) -> list[Message]:
        if self._overdue(now, self.count or 0, "not complete", seq=self._next_seq()):
            return []
        if self.state is DownloadState.WAIT_COUNT:
            return self._retry(now)
        if now - self._heard_at > self.timeouts.idle_s:
            self._fail(f"no item for {self.timeouts.idle_s:g} s", seq=self._next_seq(),
                       result="TIMEOUT")
            return []
        if now - self._sent_at >= self.timeouts.item_retry(self.rtt):
            return [self._ask_item(now)]
        return []

