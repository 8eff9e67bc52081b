"""The record of what a flight's messages said, in order, without judging them."""

from __future__ import annotations

import math

from gcs_planner.link.connection import Vehicle
from gcs_planner.link.flight.modes import armed, mode_name
from gcs_planner.link.flight.state import (
    FlightLog,
    Position,
    horizontal_m,
    position_of,
    positional,
)
from gcs_planner.link.mav import Message, mavlink
from gcs_planner.mission.commands import NAV_WAYPOINT
from gcs_planner.mission.items import MissionItem
from gcs_planner.progress import ProgressEvent
from gcs_planner.terrain.dem import Terrain

__all__ = ["FlightRecord"]


class FlightRecord:
    """What a flight's messages said, in order, without judging them: HEARTBEAT, positions
    (with their AGL over ``terrain``), items reached, STATUSTEXT, EXTENDED_SYS_STATE and,
    once ``started``, MISSION_CURRENT. The flight watch judges on top of it."""

    def __init__(self, vehicle: Vehicle, items: tuple[MissionItem, ...], *,
                 terrain: Terrain | None = None) -> None:
        self.vehicle, self.items, self.terrain = vehicle, items, terrain
        self.profile = vehicle.profile
        self.reached: list[int] = []
        self.positions: list[Position] = []
        self.texts: list[str] = []
        self._timeline: list[int | Position] = []  # seqs reached, positions, in order
        self.heartbeat: Message | None = None
        self.current: int | None = None  # MISSION_CURRENT since the start
        self.ground: bool | None = None  # EXTENDED_SYS_STATE on the ground (None: never sent)
        self.landed = False
        self.started = False  # a HEARTBEAT has shown the vehicle armed in its mission mode
        self._body = [i for i in items if i.seq >= self.profile.seq_offset] or list(items)
        self._wps = [i.seq for i in self._body if i.command == NAV_WAYPOINT]
        self.started_from: int | None = self._body[0].seq if self._body else None

    @property
    def armed(self) -> bool:
        return armed(self.heartbeat)

    def note(self, msg: Message, now: float) -> bool:
        """Record a message's facts without judging the flight; False for what is not new
        (PX4's repeats of the same item reached)."""
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            self.heartbeat = msg
        elif kind == "GLOBAL_POSITION_INT":
            pos = position_of(msg, self.terrain, now)
            self.positions.append(pos)
            self._timeline.append(pos)
        elif kind == "STATUSTEXT":
            self.texts.append(msg.text)
        elif kind == "MISSION_ITEM_REACHED":
            if self.reached and msg.seq == self.reached[-1]:
                return False
            self.reached.append(msg.seq)
            self._timeline.append(msg.seq)
        elif kind == "EXTENDED_SYS_STATE":
            self.ground = msg.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
        elif kind == "MISSION_CURRENT" and self.started:
            self.current = int(msg.seq)
        return True

    def log(self) -> FlightLog:
        """What was heard so far, as a FlightLog."""
        return FlightLog(tuple(self.reached), tuple(self.positions), self.landed,
                         self.lowest_agl(), tuple(self.texts), self.started_from)

    def lowest_agl(self) -> float:
        """Lowest AGL heard after reaching a waypoint other than the last and before
        reaching the last waypoint; NaN if none."""
        if not self._wps:
            return math.nan
        low, flying, last = math.inf, False, self._wps[-1]
        for event in self._timeline:
            if isinstance(event, int):
                if event == last:
                    break
                flying = flying or event in self._wps
            elif flying and not math.isnan(event.agl_m):
                low = min(low, event.agl_m)
        return low if math.isfinite(low) else math.nan

    def state_text(self) -> str:
        """The last observed state, for messages: armed, mode, last item, position, AGL."""
        hb = self.heartbeat
        parts = []
        if hb is not None:
            state = "armed" if self.armed else "disarmed"
            parts.append(f"last heard {state} in {mode_name(self.vehicle, hb)}")
        parts.append(f"last item reached {self.reached[-1]}" if self.reached
                     else "no item reached")
        if self.positions:
            p = self.positions[-1]
            agl = "" if math.isnan(p.agl_m) else f", {p.agl_m:.0f} m above our DEM"
            parts.append(f"at {p.lat_deg:.6f}, {p.lon_deg:.6f}, {p.alt_amsl_m:.0f} m AMSL{agl}")
        if self.texts:
            parts.append(f"it last said {self.texts[-1]!r}")
        return "; ".join(parts)

    def flight_event(self) -> ProgressEvent:
        """Items reached, and from the last position the distance to the next item and AGL."""
        notes = []
        if self.positions:
            p = self.positions[-1]
            after = self.reached[-1] if self.reached else -1
            ahead = [i for i in self.items if i.seq > after and positional(i)]
            if ahead:
                notes.append(f"{horizontal_m(p, ahead[0]):.0f} m to item {ahead[0].seq}")
            if not math.isnan(p.agl_m):
                notes.append(f"{p.agl_m:.0f} m AGL")
        return ProgressEvent("fly", len(self.reached), self.items[-1].seq + 1 - self.items[0].seq,
                             seq=self.reached[-1] if self.reached else None,
                             info=", ".join(notes) or None)

