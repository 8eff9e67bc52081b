"""Which mission commands each firmware accepts, and the form it stores each one in.

An autopilot does not keep a mission item as sent: it converts it into its own storage
and builds the item again for a download. So a command it has no conversion for is refused
(MAV_MISSION_UNSUPPORTED), and a stored item reads back with params truncated to the
integer slot they are kept in, dropped, or folded into flags. This module says both, per
firmware, as data: a ``StoredForm`` per accepted command, one ``Rule`` per field.

ArduPilot: ``libraries/AP_Mission/AP_Mission.cpp`` at commit 90700977 (May 2025, the build
of ``../shared/sitl``, "V4.7.0-dev"): ``mavlink_int_to_mission_cmd`` (the ``switch`` on
``cmd.id``, default ``MAV_MISSION_UNSUPPORTED``; ``stored_in_location`` commands keep
lat/lon as int32 and the altitude as int32 centimetres with relative/terrain flags, all
others keep no position) and ``mission_cmd_to_mavlink_int`` (the read-back). The same
AP_Mission serves ArduCopter and ArduPlane; ``APM_BUILD_TYPE(APM_BUILD_ArduPlane)`` makes
NAV_SPLINE_WAYPOINT unsupported and keeps NAV_WAYPOINT's acceptance radius and pass-by
distance (two bytes) where Copter keeps the delay. The source read was an earlier revision
of that file (the code index holds no copy at 90700977); the commands added since
(DO_RETURN_PATH_START, SET_CAMERA_*, IMAGE_/VIDEO_*_CAPTURE, JUMP_TAG, DO_JUMP_TAG, the
gimbal and engine fields) take their slots from SITL's read-backs. Every rule below was
checked against that SITL, both airframes (``tests/sitl/test_sitl_mission_commands.py``),
with values that show each slot's width and sign; C's float-to-integer conversion on
x86-64 (truncation to int32, then the low bits) is ``_c_int``.

PX4: ``src/modules/mavlink/mavlink_mission.cpp``,
``MavlinkMissionManager::parse_mavlink_mission_item`` and ``format_mavlink_mission_item``
(the v1.14 line; no PX4 SITL here, so not measured): a global frame (0, 3 and their _INT
forms) takes only the positional commands, MAV_FRAME_MISSION only the others, any other
frame is UNSUPPORTED_FRAME; positional items keep only their named params (yaw as radians
wrapped to [0, 2 pi)), the others keep param1-7 as floats.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs_planner.mavlink_ids import FRAME_GLOBAL, FRAME_MISSION, FRAME_RELATIVE, Firmware
from gcs_planner.vehicles.altitude import ardupilot_centimetres

__all__ = ["Rule", "StoredForm", "CommandTable", "ARDUCOPTER_COMMANDS", "ARDUPLANE_COMMANDS",
           "PX4_COMMANDS", "command_table", "px4_frame_ok", "ardupilot_altitude",
           "stored_param", "stored_xy", "stored_z", "RULES"]

Rule = str
"""How one field is kept: one of ``RULES``' names."""

_F32_100 = np.float32(100.0)
_F32_CENTI = np.float32(0.01)


def _f32(v: float | np.floating[Any]) -> float:
    return float(np.float32(v))


def _c_int(v: float, bits: int, signed: bool) -> int:
    """C's ``(intN_t)`` / ``(uintN_t)`` of a float on x86-64: truncate to int32
    (``cvttss2si``: NaN and out-of-range give INT32_MIN), then keep the low ``bits``."""
    f = float(np.float32(v))
    n = math.trunc(f) if math.isfinite(f) and -2**31 <= f < 2**31 else -2**31
    n &= (1 << bits) - 1
    return n - (1 << bits) if signed and n >= 1 << (bits - 1) else n


def _int_rule(bits: int, signed: bool) -> Callable[[float], float]:
    return lambda v: float(_c_int(v, bits, signed))


def _centi_u16(v: float) -> float:
    """``cmd.p1 = packet.param1*100`` (uint16), read back ``cmd.p1 * 0.01f``."""
    return _f32(np.float32(_c_int(float(np.float32(v) * _F32_100), 16, False)) * _F32_CENTI)


def ardupilot_altitude(z: float) -> float:
    """The altitude ArduPilot reads back for ``z`` sent: whole centimetres, truncated
    (``ardupilot_centimetres``), times ``0.01f`` in float32 (``mission_cmd_to_mavlink_int``;
    SITL: 1234.5671 reads back 1234.5599365234375, not float32(1234.56))."""
    return _f32(np.float32(ardupilot_centimetres(z)) * _F32_CENTI)


def _signed_u16(v: float) -> float:
    """A loiter radius: ``fabsf`` into uint16, its sign kept as the ccw flag."""
    magnitude = float(_c_int(abs(v), 16, False))
    return -magnitude if v < 0 else magnitude


def _max255_u16(v: float) -> float:
    """``uint16_t x = param; MIN(0xFF, x)`` (ArduPlane's waypoint radius bytes)."""
    return float(min(255, _c_int(v, 16, False)))


def _f16(v: float) -> float:
    """``Float16_t::set``: IEEE half precision, rounded to nearest (SITL: 1.0007 -> 1.00098,
    70000.5 -> inf)."""
    with np.errstate(over="ignore"):
        return float(np.float16(np.float32(v)))


def _wrap_yaw(v: float) -> float:
    """PX4: ``wrap_2pi(radians(param4))`` stored, ``degrees()`` read back (NaN stays NaN)."""
    if math.isnan(v):
        return v
    rad = float(np.float32(np.float32(v) * np.float32(math.pi / 180.0)))
    rad = math.fmod(rad, 2 * math.pi)
    if rad < 0:
        rad += 2 * math.pi
    return _f32(np.float32(rad) * np.float32(180.0 / math.pi))


RULES: Mapping[str, Callable[[float], float]] = {
    "f32": _f32,  # a float slot: kept as the float32 sent
    "zero": lambda v: 0.0,  # not stored: reads back 0
    "u8": _int_rule(8, False), "i8": _int_rule(8, True),
    "u16": _int_rule(16, False), "i16": _int_rule(16, True),
    "gt0": lambda v: 1.0 if v > 0 else 0.0,  # a flag: param > 0 (xtrack, start, cold start)
    "bit0": lambda v: float(_c_int(v, 32, False) & 1),  # bit 0 of the integer
    "sign": lambda v: -1.0 if v < 0 else 1.0,  # only the ccw flag: -1 or 1
    "centi_u16": _centi_u16, "signed_u16": _signed_u16, "max255_u16": _max255_u16,
    "clamp_u16": lambda v: float(_c_int(min(max(_f32(v), 0.0), 65535.0), 16, False)),
    "abs180_i16": lambda v: float(_c_int(v, 16, True)) if abs(_f32(v)) <= 180 else 0.0,
    "abs90_i16": lambda v: float(_c_int(v, 16, True)) if abs(_f32(v)) <= 90 else 0.0,
    "yaw_i16": lambda v: float(_c_int(v, 16, True)) if -180 <= _f32(v) <= 360 else 0.0,
    "f16": _f16, "wrap_yaw": _wrap_yaw,
    "mount_mode": lambda v: 2.0,  # DO_MOUNT_CONTROL reads back z = MAV_MOUNT_MODE_MAVLINK_TARGETING
    "loiter_turns": lambda v: v,  # param1 and param3 share one uint16: see ``stored_param``
}
"""Each rule: the value read back for the float sent (x/y: the int32 sent, as a float)."""


@dataclass(frozen=True, slots=True)
class StoredForm:
    """How a firmware keeps one command: a rule per param, and either a position
    (``location``: lat/lon kept, the altitude in the firmware's altitude form, the frame
    kept) or rules for x, y and z (the frame then reads back as 0 on ArduPilot)."""

    params: tuple[Rule, Rule, Rule, Rule]
    location: bool = False
    x: Rule = "zero"
    y: Rule = "zero"
    z: Rule = "zero"


@dataclass(frozen=True, slots=True)
class CommandTable:
    """A firmware's accepted commands and their stored forms. ``positional`` applies in a
    global frame and ``other`` in MAV_FRAME_MISSION when ``by_frame`` (PX4: the frame
    decides which list, any other frame is UNSUPPORTED_FRAME); otherwise the command alone
    decides (ArduPilot: ``other`` holds every command, the frame is checked only for
    location commands)."""

    firmware: Firmware
    other: Mapping[int, StoredForm]
    positional: Mapping[int, StoredForm]
    by_frame: bool = False

    @property
    def commands(self) -> frozenset[int]:
        """Every command accepted in some frame."""
        return frozenset(self.other) | frozenset(self.positional)

    def form(self, command: int, frame: int) -> StoredForm | None:
        """The stored form of ``command`` sent in canonical ``frame`` (0, 2, 3, 10); None
        when the firmware refuses it as UNSUPPORTED."""
        if not self.by_frame:
            return self.other.get(command)
        if frame == FRAME_MISSION:
            return self.other.get(command)
        return self.positional.get(command)


def stored_param(form: StoredForm, index: int, params: tuple[float, float, float, float]
                 ) -> float:
    """Param ``index`` (1-4) as the firmware reads it back, given all four sent."""
    rule = form.params[index - 1]
    if rule != "loiter_turns":
        return RULES[rule](params[index - 1])
    # NAV_LOITER_TURNS: p1 = MIN(255, param1) as uint16, radius byte ORed into the high
    # byte (|param3| <= 255 as is, else /10 with a flag so the read-back is x10); the
    # read-back is LOWBYTE (turns) and HIGHBYTE (radius, signed by the ccw flag)
    turns = _c_int(min(255.0, _f32(params[0])), 16, False)
    radius = abs(_f32(params[2]))
    scaled = radius > 255
    byte = min(255, _c_int(radius * 0.1, 32, False)) if scaled else _c_int(radius, 8, False)
    packed = (turns | (byte << 8)) & 0xFFFF
    if index == 1:
        return float(packed & 0xFF)
    value = float((packed >> 8) * (10 if scaled else 1))
    return -value if params[2] < 0 else value


_INT_BITS = {"u8": (8, False), "i8": (8, True), "u16": (16, False), "i16": (16, True)}


def _int_field(rule: Rule, value: int) -> int:
    """An int32 x/y into an integer slot: the low bits, as C converts between integers;
    a float slot (PX4's params[4], a double) keeps it whole."""
    if rule == "zero":
        return 0
    if rule == "f32":
        return value
    bits, signed = _INT_BITS[rule]
    n = value & ((1 << bits) - 1)
    return n - (1 << bits) if signed and n >= 1 << (bits - 1) else n


def stored_xy(form: StoredForm, x: int, y: int) -> tuple[int, int]:
    """x and y (int32) as read back; a location keeps both."""
    if form.location:
        return x, y
    return _int_field(form.x, x), _int_field(form.y, y)


def stored_z(form: StoredForm, z: float) -> float:
    """z of a command without a location, as read back (a location's altitude follows
    the firmware's altitude rule instead)."""
    return RULES[form.z](z)


def _f(*params: Rule, location: bool = False, x: Rule = "zero", y: Rule = "zero",
       z: Rule = "zero") -> StoredForm:
    padded = (*params, *("zero",) * (4 - len(params)))
    return StoredForm((padded[0], padded[1], padded[2], padded[3]), location, x, y, z)


def _at(*params: Rule) -> StoredForm:
    """A command stored with a location."""
    return dataclasses.replace(_f(*params), location=True)


Z = "zero"
# ArduPilot, AP_Mission::mavlink_int_to_mission_cmd (see the module docstring): the
# Mission_Command field each param goes to gives its rule (cmd.p1 is uint16).
_ARDUPILOT: dict[int, StoredForm] = {
    16: _at("u16"),  # NAV_WAYPOINT: delay (Copter; Plane below)
    17: _at(Z, Z, "signed_u16"),  # NAV_LOITER_UNLIM: radius, ccw
    18: _at("loiter_turns", Z, "loiter_turns", "gt0"),  # NAV_LOITER_TURNS
    19: _at("u16", Z, "sign", "gt0"),  # NAV_LOITER_TIME: time, ccw, xtrack
    20: _f(),  # NAV_RETURN_TO_LAUNCH
    21: _at("u16", Z, Z, "sign"),  # NAV_LAND: abort altitude, yaw direction
    22: _at("u16"),  # NAV_TAKEOFF: minimum pitch
    30: _at("u16"),  # NAV_CONTINUE_AND_CHANGE_ALT
    31: _at(Z, "signed_u16", Z, "gt0"),  # NAV_LOITER_TO_ALT: radius, xtrack
    82: _at("u16"),  # NAV_SPLINE_WAYPOINT (Copter only)
    83: _f("f32", "f32", "u8"),  # NAV_ALTITUDE_WAIT: altitude, descent rate, wiggle time
    84: _at(),  # NAV_VTOL_TAKEOFF
    85: _at("u16"),  # NAV_VTOL_LAND: options
    92: _at("u16"),  # NAV_GUIDED_ENABLE
    93: _f("f32", "i8", "i8", "i8"),  # NAV_DELAY: seconds, hour, min, sec (int8)
    94: _at("centi_u16"),  # NAV_PAYLOAD_PLACE: max descent, cm in uint16
    112: _f("f32"),  # CONDITION_DELAY
    114: _f("f32"),  # CONDITION_DISTANCE
    115: _f("f32", "f32", "i8", "u8"),  # CONDITION_YAW: angle, rate, direction, relative
    177: _f("u16", "i16"),  # DO_JUMP: target, repeat count
    178: _f("u8", "f32", "f32"),  # DO_CHANGE_SPEED: type, speed, throttle
    179: _at("u16"),  # DO_SET_HOME
    181: _f("u8", "u8"),  # DO_SET_RELAY
    182: _f("u8", "i16", "f32"),  # DO_REPEAT_RELAY
    183: _f("u8", "u16"),  # DO_SET_SERVO: channel, PWM
    184: _f("u8", "u16", "i16", "f32"),  # DO_REPEAT_SERVO
    188: _at(),  # DO_RETURN_PATH_START
    189: _at(),  # DO_LAND_START
    191: _at(),  # DO_GO_AROUND
    193: _f("u16"),  # DO_PAUSE_CONTINUE
    194: _f("u16"),  # DO_SET_REVERSE
    195: _at("u16"),  # DO_SET_ROI_LOCATION
    197: _f("u16"),  # DO_SET_ROI_NONE
    201: _at("u16"),  # DO_SET_ROI
    202: _f("u8", "u16", "u8", "u16", x="u8", y="u8", z="f32"),  # DO_DIGICAM_CONFIGURE
    203: _f("u8", "u8", "i8", "u8", x="u8", y="u8"),  # DO_DIGICAM_CONTROL
    205: _f("f32", "f32", "f32", z="mount_mode"),  # DO_MOUNT_CONTROL: pitch, roll, yaw
    206: _f("f32", Z, "u8"),  # DO_SET_CAM_TRIGG_DIST: metres, trigger once
    207: _f("u16"),  # DO_FENCE_ENABLE
    208: _f("u16"),  # DO_PARACHUTE
    210: _f("u16"),  # DO_INVERTED_FLIGHT
    211: _f("u8", "u8"),  # DO_GRIPPER: number, action
    212: _f("u16"),  # DO_AUTOTUNE_ENABLE
    213: _f("f32", "f32", "u8"),  # NAV_SET_YAW_SPEED: angle, speed, relative
    215: _f("u16"),  # DO_SET_RESUME_REPEAT_DIST
    216: _f("u16"),  # DO_SPRAYER
    217: _f("u16", "f32", "f32", "f32"),  # DO_SEND_SCRIPT_MESSAGE
    218: _f("u16", "u8"),  # DO_AUX_FUNCTION: function, switch position
    222: _f("u16", "f32", "f32", "f32"),  # DO_GUIDED_LIMITS
    223: _f("gt0", "gt0", "centi_u16", "bit0"),  # DO_ENGINE_CONTROL
    531: _f("u8", "f32"),  # SET_CAMERA_ZOOM: type, value
    532: _f("u8", "f32"),  # SET_CAMERA_FOCUS: type, value
    534: _f("u8", "u8", "u8"),  # SET_CAMERA_SOURCE
    600: _f("u16"),  # JUMP_TAG
    601: _f("u16", "i16"),  # DO_JUMP_TAG: tag, repeat count
    1000: _f("i8", "i16", "i8", "i8", x="u8", z="u8"),  # DO_GIMBAL_MANAGER_PITCHYAW
    2000: _f("u8", "f32", "u16", "u16"),  # IMAGE_START_CAPTURE
    2001: _f("u16"),  # IMAGE_STOP_CAPTURE
    2500: _f("u8"),  # VIDEO_START_CAPTURE
    2501: _f("u8"),  # VIDEO_STOP_CAPTURE
    3000: _f("u8"),  # DO_VTOL_TRANSITION: target state
    42600: _f("u8", "u8", "f32", "f32"),  # DO_WINCH: number, action, length, rate
    42702: _f("u8", "u8", "f16", "f16", x="i16", y="i16"),  # NAV_SCRIPT_TIME (scripting)
    42703: _f("clamp_u16", "abs180_i16", "abs90_i16", "yaw_i16", x="i16"),  # NAV_ATTITUDE_TIME
}

ARDUCOPTER_COMMANDS = CommandTable(Firmware.ARDUPILOT, _ARDUPILOT, {})
"""ArduCopter: every command AP_Mission converts, NAV_WAYPOINT keeping its delay."""

ARDUPLANE_COMMANDS = CommandTable(
    Firmware.ARDUPILOT,
    {**{c: f for c, f in _ARDUPILOT.items() if c != 82},
     16: _at(Z, "max255_u16", "max255_u16")},  # acceptance radius, pass-by distance
    {})
"""ArduPlane: no NAV_SPLINE_WAYPOINT; NAV_WAYPOINT keeps radius and pass-by (bytes)."""

_YAW = "wrap_yaw"
_PX4_POSITIONAL: dict[int, StoredForm] = {
    16: _at("f32", "f32", Z, _YAW),  # time inside, acceptance radius, yaw
    17: _at(Z, Z, "f32", _YAW),  # NAV_LOITER_UNLIM: radius, yaw
    19: _at("f32", "gt0", "f32", "gt0"),  # NAV_LOITER_TIME: time, heading, radius, xtrack
    21: _at(Z, "f32", Z, _YAW),  # NAV_LAND: precision land, yaw
    22: _at(Z, Z, Z, _YAW),  # NAV_TAKEOFF: yaw
    31: _at("gt0", "f32", Z, "gt0"),  # NAV_LOITER_TO_ALT: heading, radius, xtrack
    80: _at("f32"),  # NAV_ROI (ROI_LOCATION or ROI_NONE only)
    201: _at("f32"),  # DO_SET_ROI (ROI_LOCATION or ROI_NONE only)
    195: _at(),  # DO_SET_ROI_LOCATION
    84: _at(Z, Z, Z, _YAW),  # NAV_VTOL_TAKEOFF
    85: _at(Z, Z, Z, _YAW),  # NAV_VTOL_LAND
    4501: _at(),  # CONDITION_GATE
    5000: _at(), 5001: _at("u16"), 5002: _at("u16"),  # fence
    5003: _at("f32"), 5004: _at("f32"), 5100: _at(),  # circles, rally
}
_ALL_FLOATS = _f("f32", "f32", "f32", "f32", x="f32", y="f32", z="f32")
_PX4_MISSION: dict[int, StoredForm] = {
    177: _f("u16", "u16", Z, Z, x="f32", y="f32", z="f32"),  # DO_JUMP: index, repeat count
    **{c: _ALL_FLOATS for c in (
        80, 201,  # NAV_ROI / DO_SET_ROI (ROI_NONE, WPNEXT, WPINDEX only)
        42600, 211, 178, 179, 189, 2003, 203, 204, 205, 1000, 532, 1001, 2000, 2001, 2500,
        2501, 200, 206, 260, 214, 530, 3000, 93, 20, 196, 197, 112, 114, 187)},
}
PX4_COMMANDS = CommandTable(Firmware.PX4, _PX4_MISSION, _PX4_POSITIONAL, by_frame=True)
"""PX4 (parse_mavlink_mission_item): the global-frame and the MAV_FRAME_MISSION lists."""

_GLOBAL_FRAMES = frozenset({FRAME_GLOBAL, FRAME_RELATIVE})


def command_table(firmware: Firmware, *, plane: bool = False) -> CommandTable | None:
    """The table of ``firmware`` (ArduPilot: ArduPlane's with ``plane``); None for the
    generic profile, which keeps what it is sent."""
    if firmware is Firmware.ARDUPILOT:
        return ARDUPLANE_COMMANDS if plane else ARDUCOPTER_COMMANDS
    if firmware is Firmware.PX4:
        return PX4_COMMANDS
    return None


def px4_frame_ok(frame: int) -> bool:
    """PX4 takes the global frames (0, 3 and their _INT forms, given canonical) and
    MAV_FRAME_MISSION; any other is UNSUPPORTED_FRAME."""
    return frame in _GLOBAL_FRAMES or frame == FRAME_MISSION
