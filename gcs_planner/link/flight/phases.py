"""Where a watched flight stands: its phases (takeoff, en route, landing) and the words of
its lines (where, when, the vehicle's state); the flight watch judges on top of them."""

from __future__ import annotations

import math
from enum import Enum

from gcs_planner.errors import OperationError
from gcs_planner.link.connection import Vehicle
from gcs_planner.link.flight.alarm import ProgressTracker, vehicle_text, where_text
from gcs_planner.link.flight.record import FlightRecord
from gcs_planner.link.flight.state import (
    LANDS,
    NAV_LAST,
    TAKEOFFS,
    Position,
    WatchOptions,
    horizontal_m,
    positional,
)
from gcs_planner.mission.commands import NAV_RETURN_TO_LAUNCH, command_name
from gcs_planner.mission.items import MissionItem
from gcs_planner.terrain.dem import Terrain
from gcs_planner.vehicles.profile import FirmwareProfile

__all__ = ["WatchState", "FlightPhases", "jumps_after_takeoff", "spot", "STALE_S"]

_LOITER_RADIUS_M = 10.0  # "loitering at the last item": this close, horizontally
_CIRCLE_SWAY_M = 30.0  # a plane's circle: ArduPlane SITL swung 24 m wide of a 90 deg turn
_HOME_RADIUS_M = 30.0  # an RTL this close to where the vehicle took off: its descent
STALE_S = 2.0  # a HEARTBEAT from before the start can still arrive this late


class WatchState(Enum):
    """Where the watch stands: before the start, following, commanding after an alarm."""

    IDLE = "idle"
    FLYING = "flying"
    COMMANDING = "commanding"
    DONE = "done"
    FAILED = "failed"


def jumps_after_takeoff(items: tuple[MissionItem, ...], profile: FirmwareProfile,
                        start_item: int | None, *, airborne: bool) -> bool:
    """Whether ``start_item`` is made current only once the takeoff is complete: ArduPilot
    (ModeAuto: in AUTO a landed copter with a waypoint current holds on the ground), on the
    ground, with a NAV_TAKEOFF before it and another navigation item between (else it is
    set before the start, or flown next anyway)."""
    if start_item is None or airborne or not profile.home_item:
        return False
    body = [i for i in items if i.seq >= profile.seq_offset] or list(items)
    takeoff = next((i.seq for i in body if i.command in TAKEOFFS), None)
    if takeoff is None:
        return False
    after = next((i.seq for i in body if i.seq > takeoff and i.command <= NAV_LAST), None)
    return after is not None and start_item > after


class FlightPhases(FlightRecord):
    """The phases of ``items`` flown by ``vehicle`` from ``start_item`` (None: the first),
    ``airborne`` at the start or not, as far as the record shows them."""

    def __init__(self, vehicle: Vehicle, items: tuple[MissionItem, ...], options: WatchOptions,
                 *, terrain: Terrain | None = None, start_item: int | None = None,
                 airborne: bool = False) -> None:
        super().__init__(vehicle, items, terrain=terrain)
        self.options, self.airborne = options, airborne
        self.state = WatchState.IDLE
        self.begun_at = self.heard_at = math.inf
        self.finished_at: float | None = None
        self.on_last = False  # MISSION_CURRENT (or the items reached) got to the last item
        self.disarmed_at: float | None = None  # disarmed on the last item, not yet on ground
        body = self._body
        self._by_seq = {i.seq: i for i in items}
        self._takeoff = next((i.seq for i in body if i.command in TAKEOFFS), None)
        self.started_from = start_item if start_item is not None else body[0].seq
        self.start_item = start_item
        self._progress = ProgressTracker()
        self._home: MissionItem | None = None  # where it took off, for an RTL

    @property
    def waits_for_takeoff(self) -> bool:
        """Whether the watch makes ``start_item`` current once the takeoff is complete
        (``jumps_after_takeoff``)."""
        return jumps_after_takeoff(self.items, self.profile, self.start_item,
                                   airborne=self.airborne)

    def _takeoff_done(self) -> bool:
        if self.airborne:
            return True
        if self._takeoff is None:  # PX4 takes off by itself, then flies to the first item
            return bool(self.reached)
        return (any(s >= self._takeoff for s in self.reached)
                or (self.current is not None and self.current > self._takeoff))

    def _target(self) -> MissionItem | None:
        """The item being flown: MISSION_CURRENT, else the one after the last reached."""
        if self.current is not None and self.current in self._by_seq:
            return self._by_seq[self.current]
        after = self.reached[-1] if self.reached else -1
        return next((i for i in self._body if i.seq > after), None)

    def _landing(self) -> bool:
        """On a landing item; for good once on a final one (ArduPilot resets MISSION_CURRENT
        to its first item as it disarms, before the HEARTBEAT that says so)."""
        final = self.on_last and self.items[-1].command in LANDS
        item = self.items[-1] if final else self._target()
        if item is None or item.command not in LANDS:
            return False
        if item.command != NAV_RETURN_TO_LAUNCH or self._home is None or not self.positions:
            return True
        # an RTL flies home first, at its own altitude: only its descent there is a landing
        return horizontal_m(self.positions[-1], self._home) <= _HOME_RADIUS_M

    def _en_route(self) -> bool:
        """Flying the mission between the end of the takeoff and a landing."""
        return (self.state is WatchState.FLYING and self.started and self.finished_at is None
                and self._takeoff_done() and not self._landing())

    def _cruising(self) -> bool:
        """Between the first waypoint reached and the last one (the clearance's legs)."""
        if not self._en_route() or len(self._wps) < 2 or self._wps[-1] in self.reached:
            return False
        return any(s in self._wps for s in self.reached)

    # --- progress ------------------------------------------------------------------------
    def _track(self, pos: Position, now: float) -> None:
        item = self._target()
        away = horizontal_m(pos, item) if item is not None and self._positional(item) else (
            math.nan)
        self._progress.update(pos, None if item is None else item.seq, away, now)

    @staticmethod
    def _positional(item: MissionItem) -> bool:
        return positional(item)

    def _over(self, item: MissionItem) -> bool:
        """Loitering at ``item``: within its acceptance radius, or on a plane's circle of
        radius param3 (give or take how wide it swings)."""
        circle = abs(item.param3) + _CIRCLE_SWAY_M if item.param3 else 0.0
        return horizontal_m(self.positions[-1], item) <= max(_LOITER_RADIUS_M, item.param2,
                                                             circle)

    def _landed(self, now: float) -> None:
        """The LAND (or RTL) ended in a disarm on the ground: EXTENDED_SYS_STATE says so, or
        the vehicle never sends it (then the disarm during the last item must do)."""
        self.finished_at = self.finished_at or now
        self.landed = True
        self.disarmed_at = None

    def _check_deadlines(self, now: float) -> None:
        o, last = self.options, self.items[-1].seq
        if self.disarmed_at is not None and now - self.disarmed_at > STALE_S:
            raise self._error("the vehicle disarmed in the air (EXTENDED_SYS_STATE) before "
                              "the end", "DISARMED", now=now)
        if self.finished_at is not None and now - self.finished_at > o.land_timeout_s:
            raise self._error(f"item {last} reached but the vehicle has not landed and "
                              f"disarmed within {o.land_timeout_s:g} s", "TIMEOUT")
        if self.finished_at is None and now > self.begun_at + o.timeout_s:
            raise self._error(f"item {last} not reached within {o.timeout_s:g} s", "TIMEOUT")
        if now - self.heard_at > o.link_loss_s:
            raise self._error(f"lost the link: no HEARTBEAT for {o.link_loss_s:g} s",
                              "LINK_LOST")

    # --- words ---------------------------------------------------------------------------
    def _end(self, result: str, message: str) -> OperationError:
        item = self._target()
        return OperationError(message, stage="fly", seq=None if item is None else item.seq,
                              result=result)

    def _error(self, what: str, result: str, *, now: float | None = None,
               state: bool = True) -> OperationError:
        """The failures that command nothing: what, then the last observed state."""
        where = f" {self._where()}, {self._when(now)}" if now is not None else ""
        tail = f"; {self.state_text()}" if state else ""
        return OperationError(f"{what}{where}{tail}", stage="fly", result=result)

    def _where(self) -> str:
        return where_text(self.positions[-1] if self.positions else None)

    def _when(self, now: float | None) -> str:
        t = "" if now is None or not math.isfinite(self.begun_at) else (
            f"{now - self.begun_at:.1f} s after the mission start, ")
        item = self._target()
        on = "no item" if item is None else f"item {item.seq} {command_name(item.command)}"
        reached = f", last reached {self.reached[-1]}" if self.reached else ", none reached"
        return f"{t}on {on}{reached}"

    def _now_text(self) -> str:
        return vehicle_text(self.vehicle, self.heartbeat)


def spot(p: Position) -> MissionItem:
    """A position as a waypoint, to measure distances to it."""
    return MissionItem(seq=0, frame=0, command=16, x=round(p.lat_deg * 1e7),
                       y=round(p.lon_deg * 1e7), z=p.alt_amsl_m)
