"""What every transfer state machine shares: deadlines, the error type and message filtering."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Literal, Protocol

from gcs_planner.errors import OperationError
from gcs_planner.link.mav import Message, Peer, addressed_to, is_from

__all__ = ["Timeouts", "TransferError", "Transfer", "VehicleMission", "mission_msg_for_us",
           "RESULT_FIELDS", "RttEstimator", "state_text"]

VehicleMission = Literal["unchanged", "restored", "mixed", "unknown", "cleared"]
"""What the vehicle holds after a failed or interrupted change: its previous mission
(``unchanged``: never touched, or atomic storage), its previous mission put back and verified
by read-back (``restored``), nothing (``cleared``, verified), possibly old and new items
(``mixed``, ArduPilot), or ``unknown``."""

# MAV_MISSION_RESULT -> the item field it blames (NOTES 1.10).
RESULT_FIELDS = {2: "frame", 3: "command", 6: "param1", 7: "param2", 8: "param3", 9: "param4",
                 10: "x (latitude)", 11: "y (longitude)", 12: "z (altitude)"}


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


_STATE_TEXT = {
    "unchanged": "; the vehicle keeps its previous mission",
    "restored": "; the vehicle's previous mission was restored and verified by read-back",
    "mixed": "; the vehicle's mission may now MIX old and new items (ArduPilot stores items "
             "as they arrive): re-upload or clear it before flying",
    "unknown": "; the vehicle's mission may have changed: download it to check, or clear it",
    "cleared": "; the vehicle's mission was cleared (verified by read-back)",
}


def state_text(vehicle_mission: VehicleMission) -> str:
    """What the vehicle holds, as the tail of a message: ``"; the vehicle keeps ..."``."""
    return _STATE_TEXT[vehicle_mission]


class TransferError(OperationError):
    """A transfer failed; says what the vehicle now holds (``vehicle_mission``).

    ``field`` names the item field a MAV_MISSION_RESULT blames, where it does; ``reason`` is
    the message without the field and the vehicle's state.
    """

    def __init__(self, message: str, *, stage: str, seq: int | None = None,
                 result: str | None = None, field: str | None = None,
                 vehicle_mission: VehicleMission = "unchanged") -> None:
        self.field = field
        self.reason = message
        self.detail = message if field is None else f"field {field}: {message}"
        self.vehicle_mission: VehicleMission = vehicle_mission
        if field is not None:
            message = f"field {field}: {message}"
        if stage in ("upload", "verify", "backup", "restore") or vehicle_mission != "unchanged":
            message += _STATE_TEXT[vehicle_mission]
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
    """Sender, target and mission_type filter for mission messages (NOTES 4.3, 5.9)."""
    if not is_from(msg, vehicle) or not addressed_to(msg, me):
        return False
    return getattr(msg, "mission_type", mission_type) == mission_type
