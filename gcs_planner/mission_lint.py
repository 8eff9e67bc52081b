"""What ``show`` and ``check`` say about a mission beyond its clearance: DO_JUMP loops the
vehicle never leaves, and the parts of a mission a DEM does not cover.

The jump walk follows ArduPilot's ``AP_Mission::get_next_cmd``: a DO_JUMP whose repeat count
(param2) is -1 jumps forever, one with count n jumps n times and then falls through (the
counters are zeroed only when the mission completes), an invalid target ends the mission,
after 64 jumps in a row without another item it gives up and ends the mission there, and
a landing (LAND, RTL) ends it (MIS_OPTIONS bit 2 aside).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from gcs_planner.errors import InputError
from gcs_planner.mission.commands import DO_JUMP
from gcs_planner.mission.legs import LegReport
from gcs_planner.mission.model import Mission
from gcs_planner.mission.track import flight_track
from gcs_planner.terrain.dem import HeightSource
from gcs_planner.vehicles.lookup import profile_for

__all__ = ["jump_warnings", "coverage_error", "MAX_JUMP_LOOPS", "MAX_WALK_STEPS"]

MAX_JUMP_LOOPS = 64  # AP_Mission::get_next_cmd's max_loops
MAX_WALK_STEPS = 200_000  # nested finite loops multiply; beyond this we say nothing
_FLIGHT_ENDS = frozenset({20, 21, 85})  # RTL, LAND, VTOL_LAND: the mission stops on landing


def jump_warnings(mission: Mission) -> tuple[str, ...]:
    """A warning for a DO_JUMP loop the vehicle never leaves (naming the jumps, by the
    vehicle's seq) and for a chain of jumps with nothing between them, which the firmware
    cuts short by ending the mission; none when the walk ends (or is too long to follow)."""
    items = mission.items
    offset = profile_for(mission.firmware, mission.vehicle_type).seq_offset
    counts: dict[int, int] = {}
    seen: dict[tuple[int, tuple[tuple[int, int], ...]], int] = {}
    taken: list[int] = []  # the jumps taken, in order
    index, chain = 0, 0
    for _ in range(MAX_WALK_STEPS):
        if not 0 <= index < len(items):
            return ()
        item = items[index]
        if item.command in _FLIGHT_ENDS:
            return ()
        if item.command != DO_JUMP:
            chain = 0
            key = (index, tuple(sorted(counts.items())))
            if key in seen:
                return (_endless(mission, sorted(set(taken[seen[key]:])), offset),)
            seen[key] = len(taken)
            index += 1
            continue
        chain += 1
        if chain > MAX_JUMP_LOOPS:
            return (_jump_only(mission, sorted(set(taken[-MAX_JUMP_LOOPS:])), offset),)
        target, repeat = item.param1, item.param2
        if math.isnan(target) or math.isnan(repeat):
            return ()
        if repeat < 0 or counts.get(index, 0) < repeat:
            if repeat >= 0:
                counts[index] = counts.get(index, 0) + 1
            taken.append(index)
            index = int(target)
        else:
            index += 1
    return ()


def _jump_text(mission: Mission, index: int, offset: int) -> str:
    item = mission.items[index]
    repeat = "-1, forever" if item.param2 < 0 else f"{item.param2:g}"
    return f"item {index + offset} (DO_JUMP to {int(item.param1) + offset}, repeat {repeat})"


def _endless(mission: Mission, jumps: Sequence[int], offset: int) -> str:
    named = ", ".join(_jump_text(mission, i, offset) for i in jumps)
    return (f"endless DO_JUMP loop: {named} sends the vehicle round the same items for "
            "ever; the mission never ends (and any item after the loop is never flown) "
            "unless the operator or a failsafe takes over")


def _jump_only(mission: Mission, jumps: Sequence[int], offset: int) -> str:
    named = ", ".join(_jump_text(mission, i, offset) for i in jumps)
    return (f"DO_JUMP loop with no item between the jumps: {named}; the firmware gives up "
            f"after {MAX_JUMP_LOOPS} jumps and ends the mission there")


def coverage_error(mission: Mission, legs: Sequence[LegReport], dem: Path,
                   terrain: HeightSource, *, listed: int = 8) -> InputError | None:
    """The one error for a mission the DEM (``terrain``, read from ``dem``) does not cover,
    or covers only with voids: the items (by the vehicle's seq) and legs (``legs``, the
    mission's, ``track.mission_legs``) without ground data; None when every leg has it."""
    bad_legs = [leg for leg in legs if leg.unknown]
    if not bad_legs:
        return None
    ends = {seq for leg in bad_legs for seq in (leg.from_seq, leg.to_seq)}
    items = sorted({p.wire_seq for p in flight_track(mission, terrain) if p.wire_seq in ends
                    and math.isnan(terrain.height_at(p.lat_deg, p.lon_deg))})
    parts = []
    if items:
        parts.append(f"items {_listed([str(s) for s in items], listed)}")
    parts.append("legs " + _listed([f"{leg.index} (seq {leg.from_seq}->{leg.to_seq}"
                                    f"{', DO_JUMP' if leg.jump else ''})" for leg in bad_legs],
                                   listed))
    return InputError(f"the DEM does not cover the mission: no ground data under "
                      f"{' and '.join(parts)} (outside the DEM or on its voids); give a DEM "
                      "that covers every leg", path=str(dem), field="--dem")


def _listed(names: list[str], limit: int) -> str:
    if len(names) <= limit:
        return ", ".join(names)
    return f"{', '.join(names[:limit])} and {len(names) - limit} more"
