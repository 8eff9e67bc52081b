"""The wire list a firmware expects for a mission (the home-row rule), its inverse, the
read-back comparison (the stored-altitude rule) and what a pilot should know before flying."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from gcs_planner.errors import InputError
from gcs_planner.mission.commands import (
    DO_JUMP,
    FRAME_GLOBAL,
    FRAME_MISSION,
    FRAME_TERRAIN,
    NAV_TAKEOFF,
    NAV_VTOL_TAKEOFF,
    NAV_WAYPOINT,
    command_name,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Firmware, Home, Mission
from gcs_planner.vehicles.lookup import PROFILES, profile_for
from gcs_planner.vehicles.profile import FirmwareProfile

__all__ = ["to_vehicle_items", "from_vehicle_items", "diff_items", "mission_warnings"]


def _shift_jump(item: MissionItem, seq: int, offset: int) -> MissionItem:
    changes: dict[str, Any] = {"seq": seq}
    if item.command == DO_JUMP:
        changes["param1"] = item.param1 + offset
    return dataclasses.replace(item, **changes)


def to_vehicle_items(mission: Mission) -> tuple[MissionItem, ...]:
    """The list to upload, seq 0..count-1, as the mission's firmware expects it.

    ArduPilot: a home item at seq 0 (zeros if home is unknown), real items from 1, DO_JUMP
    targets +1. PX4: no home item, non-positional items in MAV_FRAME_MISSION. Both: current=1
    on the first item only. Raises InputError for a frame the firmware rejects.
    """
    profile = profile_for(mission.firmware, mission.vehicle_type)
    offset = profile.seq_offset
    for item in mission.items:
        if item.positional and item.frame not in profile.positional_frames:
            raise InputError(f"{mission.firmware.name} does not accept frame {item.frame} for "
                             f"{command_name(item.command)} (item {item.seq + offset})",
                             field="frame")
    out = [_home_item(mission.home)] if profile.home_item else []
    for item in mission.items:
        moved = _shift_jump(item, item.seq + offset, offset)
        if not item.positional and profile.command_frame is not None:
            moved = dataclasses.replace(moved, frame=profile.command_frame)
        out.append(dataclasses.replace(moved, current=0))
    if out:
        out[0] = dataclasses.replace(out[0], current=1)
    return tuple(out)


def _home_item(home: Home | None) -> MissionItem:
    if home is None:
        return MissionItem(seq=0, frame=FRAME_GLOBAL, command=NAV_WAYPOINT)
    return MissionItem(seq=0, frame=FRAME_GLOBAL, command=NAV_WAYPOINT, x=home.lat_e7,
                       y=home.lon_e7, z=home.alt_amsl_m)


def from_vehicle_items(items: Sequence[MissionItem], *, firmware: Firmware,
                       home: Home | None = None, **mission_options: object) -> Mission:
    """A neutral Mission from a downloaded list (the inverse of ``to_vehicle_items``).

    ArduPilot's seq 0 becomes ``home`` unless one is given; DO_JUMP targets shift back.
    ``current`` is cleared (the vehicle's current item is MISSION_CURRENT's business).
    """
    profile = PROFILES[Firmware(firmware)]
    body = list(items)
    if profile.home_item and body:
        first = body.pop(0)
        if home is None:
            home = Home(first.x, first.y, first.z)
    offset = -profile.seq_offset
    neutral = tuple(dataclasses.replace(_shift_jump(item, index, offset), current=0)
                    for index, item in enumerate(body))
    return Mission(neutral, home, Firmware(firmware), **mission_options)  # type: ignore[arg-type]


def _close(a: float, b: float, tol: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= tol * max(1.0, abs(a))


def _diff_one(sent: MissionItem, got: MissionItem, profile: FirmwareProfile) -> list[str]:
    where = f"item {sent.seq}"
    diffs = [f"{where}: {name} {getattr(sent, name)} != {getattr(got, name)}"
             for name in ("seq", "command", "x", "y", "mission_type")
             if getattr(sent, name) != getattr(got, name)]
    if (sent.positional or profile.compare_command_frame) and sent.frame != got.frame:
        diffs.append(f"{where}: frame {sent.frame} != {got.frame}")
    if profile.compare_autocontinue and sent.autocontinue != got.autocontinue:
        diffs.append(f"{where}: autocontinue {sent.autocontinue} != {got.autocontinue}")
    if sent.positional:  # as the firmware stores it, to one float32 step (and 6 decimals)
        expected = profile.stored_altitude(sent.z)
        if abs(expected - got.z) > abs(float(np.spacing(np.float32(expected)))) + 1e-6:
            diffs.append(f"{where}: z {got.z!r} read back, {expected!r} expected for "
                         f"{sent.z!r} sent (off by {got.z - expected:+.4f} m)")
    elif abs(sent.z - got.z) > profile.z_tol_m * max(1.0, abs(sent.z) / 1000.0):
        diffs.append(f"{where}: z {sent.z} != {got.z}")
    for i, (a, b) in enumerate(zip(sent.params, got.params, strict=True), start=1):
        nan_as_zero = profile.protocol.nan_params_as_zero and (math.isnan(a) or math.isnan(b))
        if not (nan_as_zero or _close(a, b, profile.param_tol)):
            diffs.append(f"{where}: param{i} {a} != {b}")
    return diffs


def diff_items(sent: Sequence[MissionItem], got: Sequence[MissionItem],
               firmware: Firmware) -> list[str]:
    """Differences between an uploaded wire list and its read-back, within the profile's
    tolerances; an empty list means the vehicle holds the mission we sent.
    """
    profile = PROFILES[Firmware(firmware)]
    if len(sent) != len(got):
        return [f"count {len(sent)} sent, {len(got)} read back"]
    start = 1 if profile.home_item else 0  # ArduPilot rewrites seq 0 with the real home
    diffs: list[str] = []
    for a, b in zip(sent[start:], got[start:], strict=True):
        diffs.extend(_diff_one(a, b, profile))
    return diffs


def _seq_ranges(seqs: Sequence[int]) -> str:
    """``[1, 3, 4, 5]`` -> ``"1, 3-5"``."""
    runs: list[list[int]] = []
    for seq in sorted(set(seqs)):
        if runs and seq == runs[-1][1] + 1:
            runs[-1][1] = seq
        else:
            runs.append([seq, seq])
    return ", ".join(str(a) if a == b else f"{a}-{b}" for a, b in runs)


def _frame_problem(item: MissionItem, profile: FirmwareProfile) -> str | None:
    if item.frame == FRAME_TERRAIN and profile.reports.terrain_database:
        return ("terrain frame: the vehicle flies above its own terrain database, not our "
                "DEM; upload and fly serve it our DEM, and fly starts only once it is loaded")
    if item.frame == FRAME_MISSION:
        return ("frame 2 (MISSION) on a position: ArduPilot reads the altitude as AMSL, "
                "PX4 rejects it; use frame 0 or 3")
    if item.frame not in profile.positional_frames:
        return f"frame {item.frame} is not accepted by {profile.firmware.name} for a position"
    return None


def mission_warnings(mission: Mission) -> tuple[str, ...]:
    """Things a pilot should know before flying this mission on its firmware (one line each).

    Items are numbered by wire seq (ArduPilot: the first item is 1). Items sharing a problem
    share one line: ``"item 3 NAV_WAYPOINT: ..."`` for one, ``"items 1, 3-25: ..."`` for many.
    """
    profile = profile_for(mission.firmware, mission.vehicle_type)
    by_problem: dict[str, list[MissionItem]] = {}
    for item in mission.positional_items:
        problem = _frame_problem(item, profile)
        if problem is not None:
            by_problem.setdefault(problem, []).append(item)
    out: list[str] = []
    for problem, items in by_problem.items():
        if len(items) == 1:
            item = items[0]
            where = f"item {item.seq + profile.seq_offset} {command_name(item.command)}"
        else:
            where = "items " + _seq_ranges([i.seq + profile.seq_offset for i in items])
        out.append(f"{where}: {problem}")
    if profile.mode_rules.auto_needs_takeoff and not any(
            i.command in (NAV_TAKEOFF, NAV_VTOL_TAKEOFF) for i in mission.items):
        out.append("no NAV_TAKEOFF: ArduPilot refuses AUTO on the ground without one")
    return tuple(out)
