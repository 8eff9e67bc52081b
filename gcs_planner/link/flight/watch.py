"""The flight watch: a sans-IO machine that follows a flying mission and raises the alarm.

Fed ``on_message(msg, now)`` and ``on_tick(now)``, it holds no socket and no clock and
returns the messages to send. It records what the vehicle says (HEARTBEAT, positions,
items reached, MISSION_CURRENT, EXTENDED_SYS_STATE, STATUSTEXT) and ends the flight with
its FlightLog (``result()``) or with one OperationError line naming what happened, where
(lat, lon, AMSL, AGL over our DEM) and when (seconds since the mission start, the item).

Alarms, each its own ``result``: GROUND_CONTACT (AGL below ``ground_contact_m`` en route,
a crash STATUSTEXT, or EXTENDED_SYS_STATE on the ground before the final landing),
STALLED (no progress for ``stall_s``), LOW_CLEARANCE (below the required clearance less
the margin between the first waypoint reached and the last). On an alarm the watch
commands the firmware's own RTL or LOITER mode and waits for the HEARTBEAT that shows it.
"En route" starts once the takeoff is complete and ends at a landing item: a copter on
the ground before its takeoff, or touching down on its LAND, is no alarm. A disarm in the
air (DISARMED), a mode change by someone else (MODE), a silent link (LINK_LOST) and the
overall deadline (TIMEOUT) end it as before, without a command (nothing to command then).
"""

from __future__ import annotations

import math

from gcs_planner.errors import OperationError
from gcs_planner.link.connection import Vehicle
from gcs_planner.link.control import SetCurrentMachine
from gcs_planner.link.flight.alarm import PROGRESS_M, switch_text, vehicle_text
from gcs_planner.link.flight.modes import in_mission_mode
from gcs_planner.link.flight.phases import STALE_S, FlightPhases, WatchState, spot
from gcs_planner.link.flight.state import LANDS, FlightLog, Position, WatchOptions, hold_s
from gcs_planner.link.flight.switch import SwitchMachine, mode_switch
from gcs_planner.link.mav import GCS, Message, Peer, is_from
from gcs_planner.link.transfer import Timeouts, TransferError
from gcs_planner.mission.commands import NAV_LOITER_UNLIM
from gcs_planner.mission.items import MissionItem
from gcs_planner.progress import ProgressFn, report
from gcs_planner.terrain.dem import Terrain

__all__ = ["FlightWatch", "CONTACT_TEXTS", "CRASH_TEXTS"]

CONTACT_TEXTS = ("SIM Hit ground",)
"""STATUSTEXT starts that mean a touch of the ground, judged en route only: ArduPilot SITL
says "SIM Hit ground at %f m/s" (SIM_Aircraft) at every touchdown, landings too."""
CRASH_TEXTS = ("Crash: ", "Crash detected")
"""STATUSTEXT starts that mean a crash whenever they come: ArduCopter's crash check
"Crash: Disarming: AngErr=%.0f>%.0f, Accel=%.1f<%.1f" (crash_check.cpp), ArduPlane's
"Crash detected" (is_flying.cpp); both read in the May 2025 SITL binaries."""
_MISSION_MSGS = frozenset({"MISSION_CURRENT", "COMMAND_ACK"})
_REPORTED = frozenset({"GLOBAL_POSITION_INT", "MISSION_ITEM_REACHED"})
_TEXT_WAIT_S = 1.0  # a crash text waits this long for the position that shows where


class FlightWatch(FlightPhases):
    """Follows ``items`` (the wire list, as uploaded) flown by ``vehicle``.

    ``start(now)`` once the start commands were accepted; messages heard before that go to
    ``note``. ``start_item``: an ArduPilot vehicle on the ground takes off only on its
    NAV_TAKEOFF (ModeAuto: in AUTO a landed copter with a waypoint current holds on the
    ground), so the watch makes ``start_item`` current (SetCurrentMachine, verified by
    MISSION_CURRENT) once the takeoff is complete; ``airborne`` says the vehicle was in the
    air at the start (its takeoff is behind it; the caller set the item itself). Each
    position and item reached goes to ``progress`` (``flight_event``).
    """

    def __init__(self, vehicle: Vehicle, items: tuple[MissionItem, ...], options: WatchOptions,
                 *, terrain: Terrain | None = None, start_item: int | None = None,
                 airborne: bool = False, me: Peer = GCS, legacy_set_current: bool = False,
                 progress: ProgressFn | None = None) -> None:
        super().__init__(vehicle, items, options, terrain=terrain, start_item=start_item,
                         airborne=airborne)
        self.me, self.progress = me, progress
        self.error: OperationError | None = None
        self._jump: int | None = None  # set in start: whether it waits for the takeoff
        self._jumper: SetCurrentMachine | None = None
        self._legacy = legacy_set_current
        self._command: SwitchMachine | None = None
        self._line: tuple[str, str, int | None, str] | None = None  # line, result, seq, mode
        self._contact: tuple[str, float] | None = None  # a crash text, when

    # --- the machine ---------------------------------------------------------------------
    @property
    def done(self) -> bool:
        return self.state in (WatchState.DONE, WatchState.FAILED)

    def start(self, now: float) -> list[Message]:
        """The start commands were accepted at ``now``: judge the flight from here."""
        self.state = WatchState.FLYING
        self.begun_at = self.heard_at = now
        self._progress.restart(now)
        self._jump = self.start_item if self.waits_for_takeoff else None
        return []

    def result(self) -> FlightLog:
        """The flight's log; raises the OperationError that ended it."""
        if self.error is not None:
            raise self.error
        if self.state is not WatchState.DONE:
            raise RuntimeError("the flight is still being watched")
        return self.log()

    def on_message(self, msg: Message, now: float) -> list[Message]:
        if self.done or not is_from(msg, self.vehicle.peer):
            return []
        fresh = self.note(msg, now)
        if self.state is WatchState.IDLE:
            return []
        try:
            if self.state is WatchState.COMMANDING:
                return self._verify(msg, now)
            out = self._forward(msg, now)
            out += self._judge(msg, now, fresh)
            out += self._finish_or_jump(now)
        except OperationError as err:
            self._fail(err)
            out = []
        if msg.get_type() in _REPORTED:
            report(self.progress, self.flight_event())
        return out

    def on_tick(self, now: float) -> list[Message]:
        if self.state is WatchState.IDLE or self.done:
            return []
        try:
            if self.state is WatchState.COMMANDING:
                return self._verify(None, now)
            out = self._jumper.on_tick(now) if self._jumper is not None else []
            self._check_deadlines(now)
            if self._contact is not None and now - self._contact[1] > _TEXT_WAIT_S:
                return out + self._raise("GROUND_CONTACT", self._contact[0], now)
            out += self._judge_stall(now)
            return out + self._finish_or_jump(now)
        except OperationError as err:
            self._fail(err)
            return []

    def _fail(self, err: OperationError) -> None:
        self.error, self.state = err, WatchState.FAILED

    def _forward(self, msg: Message, now: float) -> list[Message]:
        if self._jumper is None or msg.get_type() not in _MISSION_MSGS:
            return []
        return self._jumper.on_message(msg, now)

    # --- judging -------------------------------------------------------------------------
    def _judge(self, msg: Message, now: float, fresh: bool) -> list[Message]:
        kind = msg.get_type()
        last = self.items[-1]
        if kind == "HEARTBEAT":
            self.heard_at = now
            self._judge_heartbeat(msg, now, last)
        elif kind == "GLOBAL_POSITION_INT":
            if self._home is None and self.started and not self.airborne:
                self._home = spot(self.positions[-1])
            if last.command == NAV_LOITER_UNLIM and self.on_last and self._over(last):
                self.finished_at = self.finished_at or now  # it loiters there for good
            return self._judge_position(self.positions[-1], now)
        elif kind == "STATUSTEXT":
            return self._judge_text(msg.text, now)
        elif kind == "EXTENDED_SYS_STATE":
            if self.ground and self.disarmed_at is not None:
                self._landed(now)
            elif self.ground and self._en_route():
                return self._raise("GROUND_CONTACT", "ground contact: EXTENDED_SYS_STATE says "
                                   "on the ground before the final landing", now)
        elif kind == "MISSION_CURRENT":
            self.on_last = self.on_last or (self.started and msg.seq == last.seq)
        elif kind == "MISSION_ITEM_REACHED" and fresh:
            self._progress.restart(now)
            if msg.seq == self.current:
                self.current = None  # moving on: the next MISSION_CURRENT says where
            if len(self.items) > 1 and msg.seq == self.items[-2].seq:
                self.on_last = True  # on to the last item (MISSION_CURRENT may not be streamed)
            if msg.seq == last.seq:
                self.on_last = True
                self.finished_at = self.finished_at or now
        return []

    def _judge_heartbeat(self, msg: Message, now: float, last: MissionItem) -> None:
        if not self.started:
            self.started = self.armed and in_mission_mode(self.vehicle, msg)
            if self.started:
                self._progress.restart(now)
            elif not self.armed and now - self.begun_at > STALE_S:
                raise self._error("the vehicle disarmed as the mission started", "DISARMED")
            return
        if self.armed:
            if self.finished_at is None and not in_mission_mode(self.vehicle, msg):
                raise self._error(f"the vehicle left its mission mode; {self.state_text()}: "
                                  "take control", "MODE", state=False)
            return
        if last.command in LANDS and self.on_last:
            if self.ground is not False:
                self._landed(now)
            else:  # its last EXTENDED_SYS_STATE said in the air: wait for the next one
                self.disarmed_at = self.disarmed_at or now
            return
        raise self._error("the vehicle disarmed in the air before the end", "DISARMED",
                          now=now)

    def _judge_position(self, pos: Position, now: float) -> list[Message]:
        o = self.options
        if self._contact is not None:
            return self._raise("GROUND_CONTACT", self._contact[0], now)
        if self._en_route() and pos.agl_m < o.ground_contact_m:
            return self._raise("GROUND_CONTACT", f"ground contact: {pos.agl_m:.1f} m above "
                               f"our DEM en route (below {o.ground_contact_m:g} m)", now)
        floor = (math.nan if o.required_clearance_m is None
                 else o.required_clearance_m - o.alarm_margin_m)
        if self._cruising() and pos.agl_m < floor:
            return self._raise("LOW_CLEARANCE", f"below the required clearance: "
                               f"{pos.agl_m:.1f} m above our DEM, less than "
                               f"{o.required_clearance_m:g} m clearance - "
                               f"{o.alarm_margin_m:g} m margin", now)
        self._track(pos, now)
        return []

    def _judge_text(self, text: str, now: float) -> list[Message]:
        """A crash text: the alarm comes with the next position (the vehicle says it as it
        touches, before the position that shows where), or ``_TEXT_WAIT_S`` later."""
        crash = text.startswith(CRASH_TEXTS)
        if crash or (self._en_route() and text.startswith(CONTACT_TEXTS)):
            self._contact = self._contact or (f"ground contact: the vehicle says {text!r}", now)
        return []

    def _judge_stall(self, now: float) -> list[Message]:
        if not self.started or self.finished_at is not None:
            return []
        item = self._target()
        allowed = self.options.stall_s + hold_s(item)
        since = now - self._progress.at
        if since <= allowed:
            return []
        best = self._progress.best_m
        away = ""
        if item is not None and self._positional(item) and math.isfinite(best):
            away = f", {best:.0f} m from item {item.seq} and no closer"
        return self._raise("STALLED", f"no progress for {since:.0f} s (allowed "
                           f"{allowed:g} s): no item reached{away}, altitude steady within "
                           f"{PROGRESS_M:g} m", now)

    def _finish_or_jump(self, now: float) -> list[Message]:
        if self.finished_at is not None and (self.landed or self.items[-1].command not in LANDS):
            self.state = WatchState.DONE
            return []
        if self._jumper is not None and self._jumper.done:
            try:
                self._jumper.result()
            except TransferError as err:
                raise OperationError(f"could not make item {self._jumper.seq} current after "
                                     f"the takeoff: {err.detail}; {self.state_text()}",
                                     stage="fly", seq=self._jumper.seq,
                                     result=err.result) from None
            self._jumper = None
        if self._jump is not None and self.started and self._takeoff_done():
            self._jumper = SetCurrentMachine(self.vehicle.peer, self._jump, me=self.me,
                                             legacy=self._legacy)
            self._jump = None
            return self._jumper.start(now)
        return []

    # --- alarms --------------------------------------------------------------------------
    def _raise(self, result: str, what: str, now: float) -> list[Message]:
        """An alarm: one line (what, where, when); the commanded mode follows unless
        ``on_alarm`` is "none", the firmware has no such mode, or the vehicle is disarmed."""
        line = f"{what} {self._where()}, {self._when(now)}"
        mode = self.profile.alarm_mode(self.options.on_alarm)
        if self.options.on_alarm == "none":
            raise self._end(result, f"{line}; nothing commanded (on_alarm none): "
                            f"{self._now_text()}")
        if mode is None:
            raise self._end(result, f"{line}; nothing commanded: the "
                            f"{self.vehicle.firmware.name.lower()} profile knows no "
                            f"{self.options.on_alarm.upper()} mode; {self._now_text()}")
        if not self.armed:
            raise self._end(result, f"{line}; nothing commanded: {self._now_text()}")
        o, item = self.options, self._target()
        self._line = (line, result, None if item is None else item.seq,
                      self.profile.mode_name(mode) or str(mode))
        self._command = mode_switch(
            self.vehicle, mode, before=self.heartbeat, verify_s=o.verify_s, me=self.me,
            timeouts=Timeouts(ack_s=o.command_retry_s,  # re-sent until ``verify_s`` is over
                              retries=max(0, math.ceil(o.verify_s / o.command_retry_s) - 1)))
        self.state = WatchState.COMMANDING
        return self._command.start(now)

    def _verify(self, msg: Message | None, now: float) -> list[Message]:
        """After an alarm: the mode switch runs to its end, whose outcome ends the flight
        with the alarm's line, what came of the command and what the vehicle is now."""
        assert self._command is not None and self._line is not None
        command = self._command
        out = command.on_tick(now) if msg is None else command.on_message(msg, now)
        if not command.done:
            return out
        switch = command.result()
        line, result, seq, name = self._line
        raise OperationError(f"{line}; commanded {name}: "
                             f"{switch_text(switch, name, self.options.verify_s)} "
                             f"({vehicle_text(self.vehicle, switch.last)})", stage="fly",
                             seq=seq, result=result)
