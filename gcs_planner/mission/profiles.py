"""Firmware profiles: what ArduPilot and PX4 store, the item lists they expect on the wire,
and how their flight modes are numbered and their missions started."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numpy as np

from gcs_planner.errors import InputError
from gcs_planner.mission.commands import (
    DO_JUMP,
    FRAME_GLOBAL,
    FRAME_MISSION,
    FRAME_RELATIVE,
    FRAME_TERRAIN,
    NAV_TAKEOFF,
    NAV_VTOL_TAKEOFF,
    NAV_WAYPOINT,
    command_name,
)
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Firmware, Home, Mission

__all__ = [
    "FirmwareProfile", "PROFILES", "FlightStart", "FlightRates", "CopterMode", "Px4Main",
    "Px4Auto", "px4_custom_mode", "px4_mode", "to_vehicle_items", "from_vehicle_items",
    "diff_items", "mission_warnings", "wire_altitude", "stored_altitude",
    "ardupilot_centimetres",
]

_F32_100 = np.float32(100.0)


def ardupilot_centimetres(z: float) -> int:
    """What ArduPilot stores for an altitude received as float32 ``z``: ``(int32)(z * 100.0f)``,
    truncated (AP_Mission::mavlink_int_to_mission_cmd)."""
    return math.trunc(float(np.float32(z) * _F32_100))


def wire_altitude(z: float) -> float:
    """The float32 to send for altitude ``z`` so that what the vehicle stores is never lower.

    The nearest float32 can lie below ``z``, and ArduPilot truncates ``z * 100.0f`` to whole
    centimetres, which for one centimetre value in 18 gives the centimetre below. So: the
    smallest float32 >= z whose ArduPilot centimetres are >= ``ceil(z * 100)``; PX4 keeps that
    float32 itself. A value within one float32 step above a whole centimetre counts as that
    centimetre, so a value read back from a vehicle goes out again unchanged.
    """
    f = np.float32(z)
    if float(f) < z:
        f = np.nextafter(f, np.float32(np.inf))
    cm = math.ceil(z * 100.0)
    if (cm - 1) / 100.0 >= z - abs(float(np.spacing(f))):
        cm -= 1
    # up to the centimetre itself at once, then a step or two
    if ardupilot_centimetres(float(f)) < cm:
        f = max(f, np.float32(cm / 100.0))
    while ardupilot_centimetres(float(f)) < cm:
        f = np.nextafter(f, np.float32(np.inf))
    return float(f)


def stored_altitude(z: float, firmware: Firmware) -> float:
    """The altitude a vehicle holds, and reads back, after ``z`` was sent (``wire_altitude``):
    ArduPilot whole centimetres, PX4 and generic vehicles the float32 itself."""
    f = np.float32(wire_altitude(z))
    if Firmware(firmware) is Firmware.ARDUPILOT:
        return float(np.float32(ardupilot_centimetres(float(f)) / 100.0))
    return float(f)


CopterMode = IntEnum("CopterMode", {
    "STABILIZE": 0, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6, "LAND": 9,
    "POSHOLD": 16, "BRAKE": 17, "SMART_RTL": 21})
"""ArduCopter flight modes: HEARTBEAT custom_mode, DO_SET_MODE param2 (Copter Mode::Number)."""
Px4Main = IntEnum("Px4Main", {"MANUAL": 1, "ALTCTL": 2, "POSCTL": 3, "AUTO": 4, "OFFBOARD": 6})
"""PX4 main modes (px4_custom_mode.h PX4_CUSTOM_MAIN_MODE_*)."""
Px4Auto = IntEnum("Px4Auto", {"READY": 1, "TAKEOFF": 2, "LOITER": 3, "MISSION": 4, "RTL": 5,
                              "LAND": 6})
"""PX4 sub modes of AUTO (PX4_CUSTOM_SUB_MODE_AUTO_*)."""


def px4_custom_mode(main: int, sub: int = 0) -> int:
    """PX4's HEARTBEAT custom_mode: main mode in bits 16-23, sub mode in bits 24-31
    (px4_custom_mode.h: reserved uint16, main_mode uint8, sub_mode uint8)."""
    return (main & 0xFF) << 16 | (sub & 0xFF) << 24


def px4_mode(custom_mode: int) -> tuple[int, int]:
    """PX4's (main, sub) mode from a HEARTBEAT custom_mode (the inverse of
    ``px4_custom_mode``; the reserved low bits are ignored)."""
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


def _mode_label(modes: type[IntEnum], value: int, unknown: str) -> str:
    try:
        return modes(value).name
    except ValueError:  # a mode newer than this table
        return f"{unknown}{value}"


@dataclass(frozen=True, slots=True)
class FlightStart:
    """How a firmware's mission is started: the flight mode to arm in (a HEARTBEAT
    custom_mode; None: arm as it is), its mission mode (None: it has none, the spec's AUTO
    flag tells), and whether MAV_CMD_MISSION_START must follow the arming."""

    arm_mode: int | None
    auto_mode: int | None
    mission_start: bool


@dataclass(frozen=True, slots=True)
class FlightRates:
    """How a firmware's multicopter flies a mission by default: vertical rates (m/s) and the
    acceleration and jerk its waypoint navigation ramps speed with.

    ``takeoff_m_s`` for the takeoff climb, ``climb_m_s``/``descent_m_s`` on a leg (the
    horizontal speed gives way where the height change needs longer), ``land_m_s`` for the
    last ``land_slow_m`` of a landing (above that it descends at ``descent_m_s``);
    ``accel_m_s2``/``jerk_m_s3`` horizontal and ``accel_z_m_s2``/``jerk_z_m_s3`` vertical
    (None: not modelled). These are the parameter defaults; a vehicle configured otherwise
    flies other times, which the fleet schedule's timing margin has to cover.
    """

    takeoff_m_s: float
    climb_m_s: float
    descent_m_s: float
    land_m_s: float
    land_slow_m: float
    accel_m_s2: float | None = None
    accel_z_m_s2: float | None = None
    jerk_m_s3: float | None = None
    jerk_z_m_s3: float | None = None


# ArduCopter (read from SITL, the defaults of AC_WPNav/AC_PosControl): WPNAV_SPEED_UP 250 cm/s
# (also the auto takeoff's), WPNAV_SPEED_DN 150 cm/s, LAND_SPEED 50 cm/s below LAND_ALT_LOW
# 1000 cm (LAND_SPEED_HIGH 0: WPNAV_SPEED_DN above), WPNAV_ACCEL 250 cm/s/s, WPNAV_ACCEL_Z
# 100 cm/s/s, WPNAV_JERK 1 m/s/s/s, PSC_JERK_Z 5 m/s/s/s.
ARDUCOPTER_RATES = FlightRates(2.5, 2.5, 1.5, 0.5, 10.0, 2.5, 1.0, 1.0, 5.0)
# PX4 multicopter: MPC_TKO_SPEED 1.5, MPC_Z_V_AUTO_UP 3, MPC_Z_V_AUTO_DN 1.5, MPC_LAND_SPEED
# 0.7 below MPC_LAND_ALT2 5 m; its acceleration is not modelled.
PX4_RATES = FlightRates(1.5, 3.0, 1.5, 0.7, 5.0)


@dataclass(frozen=True, slots=True)
class FirmwareProfile:
    """Per-firmware rules for building the wire list and comparing a read-back.

    Tolerances are for comparing uploaded items with a download (``diff_items``): ArduPilot
    keeps altitude as int32 centimetres and many params in 8/16-bit slots (whole seconds,
    metres up to 255), never stores ``autocontinue`` and returns DO_ items in frame 0; PX4
    keeps floats (float32 params and altitude) and the frames it was given (NOTES 1.12, 2.3).
    """

    firmware: Firmware
    home_item: bool
    positional_frames: frozenset[int]
    command_frame: int | None
    z_tol_m: float
    param_tol: float
    compare_autocontinue: bool
    compare_command_frame: bool
    start: FlightStart
    rates: FlightRates = ARDUCOPTER_RATES

    @property
    def seq_offset(self) -> int:
        """Wire seq of neutral item 0: 1 on ArduPilot (home is seq 0), 0 on PX4.

        Every user-facing item number (tables, warnings, errors, files) is the wire seq,
        ``item.seq + seq_offset``.
        """
        return 1 if self.home_item else 0

    def mode_name(self, custom_mode: int) -> str | None:
        """A HEARTBEAT custom_mode as the firmware names it (a number when unknown); None
        for a firmware without flight modes (generic)."""
        if self.firmware is Firmware.ARDUPILOT:
            return _mode_label(CopterMode, custom_mode, "mode ")
        if self.firmware is not Firmware.PX4:
            return None
        main, sub = px4_mode(custom_mode)
        name = _mode_label(Px4Main, main, "main ")
        return f"{name}.{_mode_label(Px4Auto, sub, '')}" if main == Px4Main.AUTO else name

    def mode_params(self, custom_mode: int) -> tuple[int, int]:
        """DO_SET_MODE param2 and param3 for a custom_mode: PX4 (main, sub), else (mode, 0);
        equal for two custom_modes exactly when they are the same flight mode."""
        return px4_mode(custom_mode) if self.firmware is Firmware.PX4 else (custom_mode, 0)


PROFILES: dict[Firmware, FirmwareProfile] = {
    Firmware.ARDUPILOT: FirmwareProfile(
        Firmware.ARDUPILOT, home_item=True,
        positional_frames=frozenset({FRAME_GLOBAL, FRAME_RELATIVE, FRAME_TERRAIN}),
        command_frame=None, z_tol_m=0.006, param_tol=1.0,
        compare_autocontinue=False, compare_command_frame=False,
        # GUIDED -> arm -> AUTO -> MISSION_START, as Mission Planner and QGC do on a Copter.
        start=FlightStart(CopterMode.GUIDED, CopterMode.AUTO, mission_start=True)),
    # The MAVLink spec as written (mission protocol, MAV_FRAME_MISSION for commands), which
    # MAVSDK's mission server and most non-ArduPilot/PX4 vehicles follow.
    Firmware.GENERIC: FirmwareProfile(
        Firmware.GENERIC, home_item=False,
        positional_frames=frozenset({FRAME_GLOBAL, FRAME_RELATIVE}),
        command_frame=FRAME_MISSION, z_tol_m=1e-3, param_tol=1e-4,
        compare_autocontinue=True, compare_command_frame=True,
        start=FlightStart(None, None, mission_start=True)),
    Firmware.PX4: FirmwareProfile(
        Firmware.PX4, home_item=False,
        positional_frames=frozenset({FRAME_GLOBAL, FRAME_RELATIVE}),
        command_frame=FRAME_MISSION, z_tol_m=1e-3, param_tol=1e-4,
        compare_autocontinue=True, compare_command_frame=True,
        # Mission mode (AUTO.MISSION), then arm: PX4 takes off by itself.
        start=FlightStart(None, px4_custom_mode(Px4Main.AUTO, Px4Auto.MISSION),
                          mission_start=False), rates=PX4_RATES),
}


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
    profile = PROFILES[mission.firmware]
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
        expected = stored_altitude(sent.z, profile.firmware)
        if abs(expected - got.z) > abs(float(np.spacing(np.float32(expected)))) + 1e-6:
            diffs.append(f"{where}: z {got.z!r} read back, {expected!r} expected for "
                         f"{sent.z!r} sent (off by {got.z - expected:+.4f} m)")
    elif abs(sent.z - got.z) > profile.z_tol_m * max(1.0, abs(sent.z) / 1000.0):
        diffs.append(f"{where}: z {sent.z} != {got.z}")
    for i, (a, b) in enumerate(zip(sent.params, got.params, strict=True), start=1):
        nan_as_zero = profile.firmware is Firmware.ARDUPILOT and (math.isnan(a) or math.isnan(b))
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
    if item.frame == FRAME_TERRAIN and profile.firmware is Firmware.ARDUPILOT:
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
    profile = PROFILES[mission.firmware]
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
    if profile.home_item and not any(i.command in (NAV_TAKEOFF, NAV_VTOL_TAKEOFF)
                                     for i in mission.items):
        out.append("no NAV_TAKEOFF: ArduPilot refuses AUTO on the ground without one")
    return tuple(out)
