"""What every transfer state machine shares: deadlines, the error type and message filtering."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from enum import Enum
from typing import Generic, Literal, Protocol, TypeVar

from gcs_planner.errors import OperationError
from gcs_planner.link.mav import FIELD_RESULTS, GCS, Message, Peer, addressed_to, is_from

__all__ = ["Timeouts", "TransferError", "Transfer", "Machine", "VehicleMission",
           "mission_msg_for_us", "RESULT_FIELDS", "RttEstimator", "state_text", "LIST_NOUNS",
           "list_noun"]

VehicleMission = Literal["unchanged", "restored", "mixed", "unknown", "cleared"]
"""What the vehicle holds after a failed or interrupted change: its previous mission
(``unchanged``: never touched, or atomic storage), its previous mission put back and verified
by read-back (``restored``), nothing (``cleared``, verified), possibly old and new items
(``mixed``, ArduPilot), or ``unknown``."""

_FIELD_LABELS = {"x": "x (latitude)", "y": "y (longitude)", "z": "z (altitude)"}
RESULT_FIELDS = {code: _FIELD_LABELS.get(name, name) for name, code in FIELD_RESULTS.items()}
"""MAV_MISSION_RESULT -> the item field it blames, as an error names it (NOTES 1.10)."""


@dataclass(frozen=True, slots=True)
class Timeouts:
    """Every deadline and retry count of the mission transfers, in seconds.

    The vehicle owns re-requests during an upload (ArduPilot every >= 1 s), so ``idle_s``,
    the wait for its next request, is tolerant by default (NOTES 1.8, 5.1). Our own
    re-requests while downloading start at the spec's 250 ms (``item_retry_s``) and then
    follow the measured round-trip time (``RttEstimator``), within ``item_retry_min_s`` and
    ``ack_s`` (the spec's 1500 ms default timeout).

    Attributes
    ----------
    ack_s : wait before re-sending MISSION_COUNT, REQUEST_LIST, CLEAR_ALL or a command.
    retries : re-sends of those before giving up.
    idle_s : longest silence from the vehicle inside a transfer; longer than ArduPilot's 8 s
        upload abort, so we never give up on a transfer the vehicle is still retrying.
    item_retry_s : download: re-request the missing item after this long until a round
        trip has been measured (spec 250 ms).
    item_retry_min_s : download: the shortest re-request interval the measured round trip
        may bring it down to.
    repeat_copies : upload: copies of an item sent in answer to a repeated request (one for
        an item already served, i.e. the item or the vehicle's next request was lost); never
        for the last item, whose duplicate ArduPilot answers with ERROR.
    final_resends : upload: re-sends of the last item when the final ACK is missing.
    base_s, per_item_s : overall deadline = base_s + per_item_s * count.
    error_grace_s : an error ACK ends a transfer only if the vehicle then stays silent this
        long; stale ACKs (answers to duplicates of an earlier transfer) are common on lossy
        links. Longer than ArduPilot's 1 s re-request.
    """

    ack_s: float = 1.5
    retries: int = 5
    idle_s: float = 8.5
    item_retry_s: float = 0.25
    item_retry_min_s: float = 0.02
    repeat_copies: int = 2
    final_resends: int = 2
    base_s: float = 10.0
    per_item_s: float = 1.0
    error_grace_s: float = 1.2

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type == "int":
                if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                    raise ValueError(f"{f.name} must be an integer >= 0, got {value!r}")
            elif not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"{f.name} must be a number of seconds > 0, got {value!r}")
        if self.repeat_copies < 1:
            raise ValueError(f"repeat_copies must be >= 1, got {self.repeat_copies}")

    def deadline_s(self, count: int) -> float:
        """Overall time allowed for a transfer of ``count`` items."""
        return self.base_s + self.per_item_s * count

    def item_retry(self, rtt: RttEstimator) -> float:
        """Download re-request interval: ``item_retry_s`` until a round trip is measured,
        then the estimator's timeout bounded to [``item_retry_min_s``, ``ack_s``]."""
        if rtt.srtt_s is None:
            return self.item_retry_s
        return min(max(rtt.timeout_s(), self.item_retry_min_s), self.ack_s)


class RttEstimator:
    """Smoothed round-trip time and its variation, as TCP keeps them (RFC 6298, Karn: feed
    only samples of requests that were sent once). No exponential backoff: losses here are
    random, not congestion, and a longer wait only means fewer tries within ``idle_s``."""

    def __init__(self) -> None:
        self.srtt_s: float | None = None
        self.rttvar_s = 0.0
        self.samples = 0


    def sample(self, rtt_s: float) -> None:
        """Add one measured round trip (seconds)."""
        rtt_s = max(rtt_s, 0.0)
        if self.srtt_s is None:
            self.srtt_s, self.rttvar_s = rtt_s, rtt_s / 2
        else:
            self.rttvar_s = 0.75 * self.rttvar_s + 0.25 * abs(self.srtt_s - rtt_s)
            self.srtt_s = 0.875 * self.srtt_s + 0.125 * rtt_s
        self.samples += 1

    def timeout_s(self) -> float:
        """When to give up waiting for an answer: srtt + 4 rttvar (0 before any sample)."""
        return 0.0 if self.srtt_s is None else self.srtt_s + 4.0 * self.rttvar_s


LIST_NOUNS = {0: "mission", 1: "fence", 2: "rally list"}
"""MAV_MISSION_TYPE -> what messages call that list."""


def list_noun(mission_type: int) -> str:
    """What messages call the list of ``mission_type`` (``LIST_NOUNS``, else "list")."""
    return LIST_NOUNS.get(mission_type, "list")


_STATE_TEXT = {
    "unchanged": "; the vehicle keeps its previous {noun}",
    "restored": "; the vehicle's previous {noun} was restored and verified by read-back",
    "mixed": "; the vehicle's {noun} may now MIX old and new items (ArduPilot stores items "
             "as they arrive): re-upload or clear it before flying",
    "unknown": "; the vehicle's {noun} may have changed: download it to check, or clear it",
    "cleared": "; the vehicle's {noun} was cleared (verified by read-back)",
}


def state_text(vehicle_mission: VehicleMission, noun: str = "mission") -> str:
    """What the vehicle holds, as the tail of a message: ``"; the vehicle keeps ..."``;
    ``noun`` names the list ("mission", "fence", "rally list": ``LIST_NOUNS``)."""
    return _STATE_TEXT[vehicle_mission].format(noun=noun)


class TransferError(OperationError):
    """A transfer failed; says what the vehicle now holds (``vehicle_mission``).

    ``field`` names the item field a MAV_MISSION_RESULT blames, where it does; ``reason`` is
    the message without the field and the vehicle's state; ``noun`` what the list is called
    in that state ("mission", "fence", "rally list").
    """

    def __init__(self, message: str, *, stage: str, seq: int | None = None,
                 result: str | None = None, field: str | None = None,
                 vehicle_mission: VehicleMission = "unchanged", noun: str = "mission") -> None:
        self.field = field
        self.reason = message
        self.detail = message if field is None else f"field {field}: {message}"
        self.vehicle_mission: VehicleMission = vehicle_mission
        self.noun = noun
        if field is not None:
            message = f"field {field}: {message}"
        if stage in ("upload", "verify", "backup", "restore") or vehicle_mission != "unchanged":
            message += state_text(vehicle_mission, noun)
        super().__init__(message, stage=stage, seq=seq, result=result)


class Transfer(Protocol):
    """A transfer driven by messages and time; it never touches a socket or a clock."""

    @property
    def done(self) -> bool:
        """True once the outcome is known (success or failure)."""
        ...

    def start(self, now: float) -> list[Message]:
        """Begin at time ``now``; returns the messages to send."""
        ...

    def on_message(self, msg: Message, now: float) -> list[Message]:
        """Feed one received message; returns the messages to send."""
        ...

    def on_tick(self, now: float) -> list[Message]:
        """Let time pass (deadlines, re-sends); returns the messages to send."""
        ...


def mission_msg_for_us(msg: Message, vehicle: Peer, me: Peer, mission_type: int) -> bool:
    """Sender, target and mission_type filter for mission messages (NOTES 4.3, 5.9); a
    message without target or mission_type fields (MISSION_CURRENT) passes on its sender."""
    if not is_from(msg, vehicle) or not addressed_to(msg, me):
        return False
    return getattr(msg, "mission_type", mission_type) == mission_type


S = TypeVar("S", bound=Enum)
R = TypeVar("R")


class Machine(Generic[S, R]):
    """The skeleton of every transfer: state, outcome, the opening request and its re-sends.

    Subclasses give ``_request`` (the message re-sent until the vehicle answers: COUNT,
    REQUEST_LIST, CLEAR_ALL, COMMAND_LONG...), ``_on_message`` (fed only messages from the
    vehicle to us, while running) and, unless re-sending ``_request`` every ``ack_s`` is all
    their timer does, ``_on_tick``. They end with ``_finish(result)`` or ``_fail(...)``.
    Their state enums share the values ``idle``, ``done`` and ``failed``; ``waiting`` is
    the state ``start`` enters.
    """

    stage = "transfer"
    _result: R

    def __init__(self, vehicle: Peer, waiting: S, *, timeouts: Timeouts | None = None,
                 me: Peer = GCS, mission_type: int = 0) -> None:
        self.vehicle, self.me, self.mission_type = vehicle, me, mission_type
        self.timeouts = timeouts if timeouts is not None else Timeouts()
        self.state: S = type(waiting)("idle")
        self.error: TransferError | None = None
        self._waiting = waiting
        self._t0 = self._sent_at = self._heard_at = 0.0
        self._tries = 0  # sends of ``_request`` (since the last reset)

    @property
    def done(self) -> bool:
        return self.state.value in ("done", "failed")

    @property
    def noun(self) -> str:
        """What messages call the list this machine moves (``list_noun``)."""
        return list_noun(self.mission_type)

    def result(self) -> R:
        """The outcome; raises the TransferError if the transfer failed."""
        if self.error is not None:
            raise self.error
        if self.state.value != "done":
            raise RuntimeError(f"{self.stage} still running")
        return self._result

    def start(self, now: float) -> list[Message]:
        self._t0 = self._heard_at = now
        self.state = self._waiting
        return self._send(now)

    def on_message(self, msg: Message, now: float) -> list[Message]:
        if self.done or not mission_msg_for_us(msg, self.vehicle, self.me, self.mission_type):
            return []
        return self._on_message(msg, now)

    def on_tick(self, now: float) -> list[Message]:
        return [] if self.done else self._on_tick(now)

    def _request(self) -> Message:
        raise NotImplementedError

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        raise NotImplementedError

    def _on_tick(self, now: float) -> list[Message]:
        return self._retry(now)

    def _send(self, now: float) -> list[Message]:
        self._sent_at = now
        self._tries += 1
        return [self._request()]

    def _retry(self, now: float) -> list[Message]:
        """Re-send ``_request`` every ``ack_s``; after ``retries`` re-sends, fail (TIMEOUT)."""
        if now - self._sent_at < self.timeouts.ack_s:
            return []
        if self._tries > self.timeouts.retries:
            self._fail(self._no_answer(), result="TIMEOUT")
            return []
        return self._send(now)

    def _no_answer(self) -> str:
        """The failure once every send of ``_request`` went unanswered."""
        return f"no answer after {self._tries} tries"

    def _overdue(self, now: float, count: int, what: str, *, seq: int | None) -> bool:
        """Fail (TIMEOUT) once the whole transfer of ``count`` items took too long."""
        limit = self.timeouts.deadline_s(count)
        if now - self._t0 <= limit:
            return False
        self._fail(f"{what} within {limit:g} s", seq=seq, result="TIMEOUT")
        return True

    def _finish(self, result: R) -> None:
        self._result = result
        self.state = type(self.state)("done")

    def _fail(self, message: str, *, seq: int | None = None, result: str | None = None,
              field: str | None = None) -> None:
        self.error = TransferError(message, stage=self.stage, seq=seq, result=result,
                                   field=field, vehicle_mission=self._left_behind(result),
                                   noun=self.noun)
        self.state = type(self.state)("failed")

    def _left_behind(self, result: str | None) -> VehicleMission:
        """What the vehicle holds after a failure with ``result`` (called before the state
        changes); most operations never touch its mission."""
        return "unchanged"
