"""The one mode (or arming) switch: a command, then the HEARTBEAT that shows it took.

An accepted COMMAND_ACK only says the vehicle took the command; the proof is a HEARTBEAT
showing the new mode or arming state (a mode can be left again at once, e.g. a failsafe).
The operator's ``mode``/``arm``/``disarm`` and the flight watch's alarm both run this
machine and put its outcome in their own words.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import Enum

from gcs_planner.link.connection import Vehicle
from gcs_planner.link.control import CommandMachine
from gcs_planner.link.flight.machine import Step
from gcs_planner.link.flight.modes import armed, set_mode_command
from gcs_planner.link.mav import GCS, Message, Peer, mavlink
from gcs_planner.link.transfer import Timeouts

__all__ = ["Verdict", "Switch", "SwitchMachine", "mode_switch", "arm_switch",
           "FORCE_DISARM_MAGIC"]

FORCE_DISARM_MAGIC = 21196.0  # COMPONENT_ARM_DISARM param2: disarm even in the air (spec)


class Verdict(Enum):
    """How a switch ended."""

    SHOWN = "shown"  # a HEARTBEAT after the command showed the new state
    REFUSED = "refused"  # a COMMAND_ACK other than ACCEPTED
    NOT_SHOWN = "not shown"  # no HEARTBEAT showed it in time (``ack`` None: no ACK either)
    SILENT = "silent"  # no HEARTBEAT before the command, which was therefore not sent


@dataclass(frozen=True, slots=True)
class Switch:
    """A switch's outcome: the HEARTBEATs before the command and last heard, the ACK's
    MAV_RESULT (None: none came), the vehicle's last STATUSTEXT (its reason for a refusal),
    and whether any HEARTBEAT came after the command."""

    verdict: Verdict
    before: Message | None
    last: Message | None
    ack: int | None
    said: str | None
    heard_after: bool


class SwitchMachine(Step[Switch]):
    """COMMAND_LONG ``command`` (a ``CommandMachine``, re-sent per ``timeouts`` until its
    COMMAND_ACK), then HEARTBEATs until one ``shows`` the switch, for up to ``verify_s``
    after an accepted ACK (one showing it before the ACK counts too). Without ``before``
    (the HEARTBEAT it starts from) it first waits up to ``verify_s`` for one. A refusal
    waits up to ``reason_s`` for the vehicle's reason (a STATUSTEXT, often after the ACK).
    It always finishes, never fails: the caller words the ``Switch``."""

    def __init__(self, vehicle: Peer, command: int, params: Sequence[float],
                 shows: Callable[[Message], bool], *, before: Message | None = None,
                 verify_s: float = 3.0, reason_s: float = 0.0,
                 timeouts: Timeouts | None = None, me: Peer = GCS) -> None:
        super().__init__(vehicle, me=me)
        self.command = CommandMachine(vehicle, command, params, timeouts=timeouts, me=me)
        self.shows, self.verify_s, self.reason_s = shows, verify_s, reason_s
        self.before = self.last = before
        self._said: str | None = None
        self._sent = False
        self._heard_after = False
        self._until = math.inf  # the wait for the first HEARTBEAT, then for the one after the ACK
        self._refused_at = math.inf

    def _begin(self, now: float) -> list[Message]:
        self._until = now + self.verify_s
        return [] if self.before is None else self._send(now)

    def _send(self, now: float) -> list[Message]:
        self._sent, self._until = True, math.inf
        return self.command.start(now)

    def _on_message(self, msg: Message, now: float) -> list[Message]:
        kind = msg.get_type()
        if kind == "STATUSTEXT":
            self._said = msg.text
            if math.isfinite(self._refused_at):
                self._end(Verdict.REFUSED)
                return []
        elif kind == "HEARTBEAT":
            self.last = msg
            if not self._sent:
                self.before = msg
                return self._send(now)
            self._heard_after = True
            if self.shows(msg) and not math.isfinite(self._refused_at):
                self._end(Verdict.SHOWN)
                return []
        if not self._sent or self.command.done:
            return []
        out = self.command.on_message(msg, now)
        if self.command.done and self.command.error is None:
            if self.command.result() != mavlink.MAV_RESULT_ACCEPTED:
                self._refused_at = now
                return out + self._on_tick(now)
            else:  # a HEARTBEAT may take another second or more to show it
                self._until = now + self.verify_s
        return out

    def _on_tick(self, now: float) -> list[Message]:
        if now >= self._refused_at + self.reason_s:
            self._end(Verdict.REFUSED)
        elif now >= self._until or self.command.error is not None:
            self._end(Verdict.NOT_SHOWN if self._sent else Verdict.SILENT)
        elif self._sent:
            return self.command.on_tick(now)
        return []

    def _end(self, verdict: Verdict) -> None:
        c = self.command
        ack = c.result() if c.done and c.error is None else None
        self._finish(Switch(verdict, self.before, self.last, ack, self._said, self._heard_after))


def mode_switch(vehicle: Vehicle, mode: int, *, before: Message | None = None,
                verify_s: float = 3.0, reason_s: float = 0.0,
                timeouts: Timeouts | None = None, me: Peer = GCS) -> SwitchMachine:
    """DO_SET_MODE to ``mode`` (a HEARTBEAT custom_mode), shown by a HEARTBEAT in it."""
    profile = vehicle.profile
    command = set_mode_command(profile, mode)
    wanted = profile.mode_params(mode)
    return SwitchMachine(vehicle.peer, int(command[0]), tuple(map(float, command[1:])),
                         lambda hb: profile.mode_params(int(hb.custom_mode)) == wanted,
                         before=before, verify_s=verify_s, reason_s=reason_s,
                         timeouts=timeouts, me=me)


def arm_switch(vehicle: Vehicle, *, arm: bool, force: bool = False, verify_s: float = 3.0,
               reason_s: float = 0.0, timeouts: Timeouts | None = None, me: Peer = GCS
               ) -> SwitchMachine:
    """COMPONENT_ARM_DISARM, shown by a HEARTBEAT armed (``arm``) or disarmed; ``force``
    sends the spec's magic number (a disarm even in the air)."""
    params = (1.0 if arm else 0.0, FORCE_DISARM_MAGIC if force else 0.0)
    return SwitchMachine(vehicle.peer, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, params,
                         lambda hb: armed(hb) == arm, verify_s=verify_s, reason_s=reason_s,
                         timeouts=timeouts, me=me)
