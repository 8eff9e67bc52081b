"""What the flight watch commands on an alarm, as a machine, and the words its lines use."""

from __future__ import annotations

import math

from gcs_planner.errors import OperationError
from gcs_planner.link.connection import Vehicle
from gcs_planner.link.control import CommandMachine
from gcs_planner.link.flight_state import ARMED, Position, mode_name, set_mode_command
from gcs_planner.link.mav import GCS, Message, Peer, is_from, mavlink, result_name
from gcs_planner.link.transfer import Timeouts
from gcs_planner.mission.profiles import PROFILES

__all__ = ["ModeCommand", "where_text", "vehicle_text", "ProgressTracker"]

PROGRESS_M = 2.0
"""Closer to the item flown, or beyond the altitudes seen on it, by this much (metres): progress.
Above the GPS noise of a vehicle at rest, below what a flying one covers in a second."""


def where_text(position: Position | None) -> str:
    """``at lat, lon, alt m AMSL, agl m above our DEM`` for an alarm line."""
    if position is None:
        return "at an unknown position (no GLOBAL_POSITION_INT heard)"
    p = position
    agl = ("AGL unknown (not over our DEM)" if math.isnan(p.agl_m)
           else f"{p.agl_m:.1f} m above our DEM")
    return f"at {p.lat_deg:.6f}, {p.lon_deg:.6f}, {p.alt_amsl_m:.1f} m AMSL, {agl}"


def vehicle_text(vehicle: Vehicle, heartbeat: Message | None) -> str:
    """``the vehicle is armed in LOITER`` from its last HEARTBEAT."""
    if heartbeat is None:
        return "nothing heard from the vehicle"
    armed = "armed" if heartbeat.base_mode & ARMED else "disarmed"
    return f"the vehicle is {armed} in {mode_name(vehicle, heartbeat)}"


class ModeCommand:
    """After an alarm: DO_SET_MODE to ``mode`` (a CommandMachine, re-sent every
    ``retry_s`` until its COMMAND_ACK), then the HEARTBEAT that shows the mode, for up to
    ``verify_s``. It always ends in ``error``: the alarm's ``line`` and what came of the
    command (took it, refused it, not shown in time). No socket, no clock."""

    def __init__(self, vehicle: Vehicle, mode: int, line: str, *, result: str,
                 seq: int | None, heartbeat: Message | None, verify_s: float = 3.0,
                 retry_s: float = 1.0, me: Peer = GCS) -> None:
        self.vehicle, self.mode, self.line = vehicle, mode, line
        self.result, self.seq, self.heartbeat = result, seq, heartbeat
        self.verify_s = verify_s
        self.profile = PROFILES[vehicle.firmware]
        self.name = self.profile.mode_name(mode) or str(mode)
        command = set_mode_command(self.profile, mode)
        self._machine = CommandMachine(
            vehicle.peer, int(command[0]), command[1:], me=me,
            timeouts=Timeouts(ack_s=retry_s, retries=max(1, math.ceil(verify_s / retry_s))))
        self._until = math.inf
        self.error: OperationError | None = None

    @property
    def done(self) -> bool:
        return self.error is not None

    def start(self, now: float) -> list[Message]:
        self._until = now + self.verify_s
        return self._machine.start(now)

    def on_message(self, msg: Message, now: float) -> list[Message]:
        if self.done or not is_from(msg, self.vehicle.peer):
            return []
        kind = msg.get_type()
        out: list[Message] = []
        if kind == "COMMAND_ACK":
            out = self._machine.on_message(msg, now)
        elif kind == "HEARTBEAT":
            self.heartbeat = msg
            if self._in_mode(msg):
                self._end("the vehicle took it")
                return []
        self._judge(now)
        return out

    def on_tick(self, now: float) -> list[Message]:
        if self.done:
            return []
        out = self._machine.on_tick(now)
        self._judge(now)
        return out

    def _judge(self, now: float) -> None:
        m = self._machine
        if m.done and m.error is None and m.result() != mavlink.MAV_RESULT_ACCEPTED:
            self._end(f"the vehicle refused it ({result_name(m.result(), 'MAV_RESULT')})")
        elif now >= self._until:
            said = "" if m.done and m.error is None else ", no COMMAND_ACK"
            self._end(f"no HEARTBEAT in {self.name} within {self.verify_s:g} s{said}")

    def _in_mode(self, heartbeat: Message) -> bool:
        p = self.profile
        return p.mode_params(int(heartbeat.custom_mode)) == p.mode_params(self.mode)

    def _end(self, outcome: str) -> None:
        now = vehicle_text(self.vehicle, self.heartbeat)
        self.error = OperationError(f"{self.line}; commanded {self.name}: {outcome} ({now})",
                                    stage="fly", seq=self.seq, result=self.result)


class ProgressTracker:
    """When the vehicle last made progress on the item it flies: a new item, closer to it
    by ``PROGRESS_M``, or beyond the altitudes seen on it by as much (a takeoff climb, a
    landing descent, an RTL's climb). A wreck makes none; GPS noise at rest stays within."""

    def __init__(self) -> None:
        self.seq: int | None = None
        self.best_m = math.inf
        self.alt_lo = self.alt_hi = math.nan
        self.at = math.inf

    def restart(self, now: float) -> None:
        """Progress now (the start, an item reached)."""
        self.at = now

    def update(self, pos: Position, seq: int | None, away_m: float, now: float) -> None:
        """``pos`` heard while flying item ``seq``, ``away_m`` from it (NaN: not positional)."""
        if seq != self.seq:
            self.seq, self.best_m, self.at = seq, math.inf, now
            self.alt_lo = self.alt_hi = pos.alt_amsl_m
            return
        moved = False
        if math.isfinite(away_m) and (away_m < self.best_m - PROGRESS_M
                                      or not math.isfinite(self.best_m)):
            self.best_m, moved = away_m, True
        if pos.alt_amsl_m > self.alt_hi + PROGRESS_M:
            self.alt_hi, moved = pos.alt_amsl_m, True
        if pos.alt_amsl_m < self.alt_lo - PROGRESS_M:
            self.alt_lo, moved = pos.alt_amsl_m, True
        if moved:
            self.at = now
