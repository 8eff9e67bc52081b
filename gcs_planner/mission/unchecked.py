"""Items a mission's clearance verdict cannot judge, and the legs it can judge without home.

An imported mission may leave home to the vehicle (a zero home row) while its items are
relative to home, fly spline curves, change altitude between waypoints or point a camera:
``unchecked_items`` names each such item with why, so ``check`` lists them instead of
claiming them; ``checked_legs`` judges what does not depend on the unknown home.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from gcs_planner.mission.commands import (
    DO_JUMP,
    FRAME_RELATIVE,
    NAV_RETURN_TO_LAUNCH,
    command_name,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.legs import LegKind, LegReport
from gcs_planner.mission.model import Mission
from gcs_planner.mission.track import is_flown as _flown
from gcs_planner.mission.track import mission_legs
from gcs_planner.terrain.dem import Terrain
from gcs_planner.vehicles.lookup import profile_for

__all__ = ["UncheckedItem", "unchecked_items", "checked_legs", "needs_home"]


@dataclass(frozen=True, slots=True)
class UncheckedItem:
    """An item whose effect on the flight the clearance verdict does not judge: ``flown``
    True when the vehicle's path depends on it (the verdict does not cover that path),
    False for a position that is not flown to (a camera target)."""

    wire_seq: int
    command: int
    reason: str
    flown: bool

    def to_json(self) -> dict[str, object]:
        return {"seq": self.wire_seq, "command": command_name(self.command),
                "command_id": self.command, "flown": self.flown, "reason": self.reason}


_ROI = frozenset({80, 195, 201})  # NAV_ROI, DO_SET_ROI_LOCATION, DO_SET_ROI
_SPLINE, _SET_HOME = 82, 179
_ALT_CHANGERS = frozenset({30, 113})  # NAV_CONTINUE_AND_CHANGE_ALT, CONDITION_CHANGE_ALT
_NO_HOME = ("altitude relative to home, and the file leaves home to the vehicle (zero home "
            "row): not checked; give the vehicle's home (check --home LAT,LON[,ALT])")
_HERE_NO_HOME = ("position 'here' (0/0) with home left to the vehicle: where it flies is "
                 "unknown, not checked")


def needs_home(mission: Mission) -> bool:
    """True when home is unknown and some flown item needs it (relative altitude, or 'here')."""
    return _partial(mission)


def _partial(mission: Mission) -> bool:
    """True when home is unknown and some flown item needs it (relative altitude, or 'here')."""
    return mission.home is None and any(_needs_home(item) for item in mission.items)


def _needs_home(item: MissionItem) -> bool:
    return _flown(item) and (item.frame == FRAME_RELATIVE or (item.x == 0 and item.y == 0))


def unchecked_items(mission: Mission) -> tuple[UncheckedItem, ...]:
    """The items ``mission_legs`` cannot judge, in order, each with why.

    Spline waypoints are flown as a curve (``AC_WPNav::set_spline_destination``) of which
    only the chord is checked; altitude changes between waypoints and DO_SET_HOME move the
    flown heights; ROI positions are looked at, not flown to. With home unknown, items that
    need it and every DO_JUMP (its leg back is not followed then) are unchecked too. A
    DO_JUMP with home known is proven: its leg back is judged (``flight_legs``) and its
    repeats fly the same lines again.
    """
    offset = profile_for(mission.firmware, mission.vehicle_type).seq_offset
    partial = _partial(mission)
    out: list[UncheckedItem] = []
    for item in mission.items:
        reason, flown = None, True
        if partial and _needs_home(item):
            reason = _NO_HOME if item.frame == FRAME_RELATIVE else _HERE_NO_HOME
        elif item.command == _SPLINE:
            reason = ("flown as a spline curve through its neighbours (AC_WPNav spline); only "
                      "the straight leg to it is checked, not the curve")
        elif item.command in _ALT_CHANGERS:
            reason = "changes altitude between waypoints: the checked track does not follow it"
        elif item.command == _SET_HOME:
            reason = ("moves home during the mission: later relative altitudes are checked "
                      "against the planned home, and RTL flies to the new one")
        elif partial and item.command in (DO_JUMP, NAV_RETURN_TO_LAUNCH):
            reason = ("with home unknown, its leg (back to the jump target, or home) is not "
                      "checked")
        elif item.command in _ROI and item.positional:
            reason, flown = "a camera target, not flown to: its position is not judged", False
        if reason is not None:
            out.append(UncheckedItem(item.seq + offset, item.command, reason, flown))
    return tuple(out)


def checked_legs(mission: Mission, terrain: Terrain) -> tuple[LegReport, ...]:
    """``mission_legs``, and with home unknown and needed (``unchecked_items``) the legs
    that do not depend on it: each run of flown items with known altitudes and positions,
    judged alone, numbered by the mission's wire seqs. A run's vertical end leg is judged as
    a takeoff or landing only at the mission's own ends, else as a transit leg."""
    if not _partial(mission):
        return mission_legs(mission, terrain)
    offset = profile_for(mission.firmware, mission.vehicle_type).seq_offset
    runs: list[list[MissionItem]] = [[]]
    for item in mission.items:
        if _needs_home(item) or item.command in (NAV_RETURN_TO_LAUNCH, DO_JUMP):
            runs.append([])
        elif _flown(item) or not item.positional:
            runs[-1].append(item)
    flown = [item.seq for item in mission.items if _flown(item)]
    out: list[LegReport] = []
    for run in runs:
        if sum(_flown(item) for item in run) < 2:
            continue
        sub = dataclasses.replace(mission, fence=(), rally=(), items=tuple(
            dataclasses.replace(item, seq=k) for k, item in enumerate(run)))
        wire = {k + offset: item.seq + offset for k, item in enumerate(run)}
        seqs = {item.seq for item in run}
        for leg in mission_legs(sub, terrain):
            kind = leg.kind
            if (kind is LegKind.TAKEOFF and flown[0] not in seqs) or (
                    kind is LegKind.LANDING and flown[-1] not in seqs):
                kind = LegKind.TRANSIT
            out.append(dataclasses.replace(
                leg, index=len(out), kind=kind, to_seq=wire.get(leg.to_seq, leg.to_seq),
                from_seq=None if leg.from_seq is None else wire.get(leg.from_seq,
                                                                     leg.from_seq)))
    return tuple(out)
