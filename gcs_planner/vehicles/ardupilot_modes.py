"""ArduPilot's flight modes per vehicle: Copter and Plane numbers from the firmware source,
and the names ground stations use for every ArduPilot vehicle (pymavlink's tables)."""

from __future__ import annotations

from collections.abc import Mapping
from enum import IntEnum

from gcs_planner.vehicles.modes import (
    GUIDED_ENABLED,
    MANUAL_INPUT_ENABLED,
    STABILIZE_ENABLED,
    ArduPilotModes,
    Mode,
    Role,
)

__all__ = ["CopterMode", "PlaneMode", "COPTER_MODE_NAMES", "PLANE_MODE_NAMES",
           "ROVER_MODE_NAMES", "SUB_MODE_NAMES", "TRACKER_MODE_NAMES", "BLIMP_MODE_NAMES",
           "ardupilot_mode_names", "ARDUCOPTER_MODES", "ARDUPLANE_MODES"]

CopterMode = IntEnum("CopterMode", {
    "STABILIZE": 0, "ACRO": 1, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6,
    "CIRCLE": 7, "LAND": 9, "DRIFT": 11, "SPORT": 13, "FLIP": 14, "AUTOTUNE": 15,
    "POSHOLD": 16, "BRAKE": 17, "THROW": 18, "AVOID_ADSB": 19, "GUIDED_NOGPS": 20,
    "SMART_RTL": 21, "FLOWHOLD": 22, "FOLLOW": 23, "ZIGZAG": 24, "SYSTEMID": 25,
    "AUTOROTATE": 26, "AUTO_RTL": 27, "TURTLE": 28})
"""ArduCopter flight modes: HEARTBEAT custom_mode, DO_SET_MODE param2 (ArduCopter/mode.h
``Mode::Number``)."""
PlaneMode = IntEnum("PlaneMode", {
    "MANUAL": 0, "CIRCLE": 1, "STABILIZE": 2, "TRAINING": 3, "ACRO": 4, "FLY_BY_WIRE_A": 5,
    "FLY_BY_WIRE_B": 6, "CRUISE": 7, "AUTOTUNE": 8, "AUTO": 10, "RTL": 11, "LOITER": 12,
    "TAKEOFF": 13, "AVOID_ADSB": 14, "GUIDED": 15, "INITIALISING": 16, "QSTABILIZE": 17,
    "QHOVER": 18, "QLOITER": 19, "QLAND": 20, "QRTL": 21, "QAUTOTUNE": 22, "QACRO": 23,
    "THERMAL": 24, "LOITER_ALT_QLAND": 25, "AUTOLAND": 26})
"""ArduPlane flight modes (ArduPlane/mode.h ``Mode::Number``; AUTOLAND is the newest)."""

# The names ground stations use, NAME -> custom_mode, as pymavlink's mavutil maps them per
# vehicle (mode_mapping_acm, _apm, _rover, _sub, _tracker, _blimp): they keep numbers the
# firmware has retired (Copter POSITION 8, OF_LOITER 10) and short names (Plane FBWA).
COPTER_MODE_NAMES: Mapping[str, int] = {
    "STABILIZE": 0, "ACRO": 1, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6,
    "CIRCLE": 7, "POSITION": 8, "LAND": 9, "OF_LOITER": 10, "DRIFT": 11, "SPORT": 13,
    "FLIP": 14, "AUTOTUNE": 15, "POSHOLD": 16, "BRAKE": 17, "THROW": 18, "AVOID_ADSB": 19,
    "GUIDED_NOGPS": 20, "SMART_RTL": 21, "FLOWHOLD": 22, "FOLLOW": 23, "ZIGZAG": 24,
    "SYSTEMID": 25, "AUTOROTATE": 26, "AUTO_RTL": 27, "TURTLE": 28, "RATE_ACRO": 29}
PLANE_MODE_NAMES: Mapping[str, int] = {
    "MANUAL": 0, "CIRCLE": 1, "STABILIZE": 2, "TRAINING": 3, "ACRO": 4, "FBWA": 5, "FBWB": 6,
    "CRUISE": 7, "AUTOTUNE": 8, "AUTO": 10, "RTL": 11, "LOITER": 12, "TAKEOFF": 13,
    "AVOID_ADSB": 14, "GUIDED": 15, "INITIALISING": 16, "QSTABILIZE": 17, "QHOVER": 18,
    "QLOITER": 19, "QLAND": 20, "QRTL": 21, "QAUTOTUNE": 22, "QACRO": 23, "THERMAL": 24,
    "LOITERALTQLAND": 25, "AUTOLAND": 26}
ROVER_MODE_NAMES: Mapping[str, int] = {
    "MANUAL": 0, "ACRO": 1, "LEARNING": 2, "STEERING": 3, "HOLD": 4, "LOITER": 5, "FOLLOW": 6,
    "SIMPLE": 7, "DOCK": 8, "CIRCLE": 9, "AUTO": 10, "RTL": 11, "SMART_RTL": 12, "GUIDED": 15,
    "INITIALISING": 16}
SUB_MODE_NAMES: Mapping[str, int] = {
    "STABILIZE": 0, "ACRO": 1, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "CIRCLE": 7,
    "SURFACE": 9, "POSHOLD": 16, "MANUAL": 19}
TRACKER_MODE_NAMES: Mapping[str, int] = {
    "MANUAL": 0, "STOP": 1, "SCAN": 2, "GUIDED": 4, "AUTO": 10, "INITIALISING": 16}
BLIMP_MODE_NAMES: Mapping[str, int] = {
    "LAND": 0, "MANUAL": 1, "VELOCITY": 2, "LOITER": 3, "RTL": 4, "AUTO": 5, "HOLD": 6}

_BY_MAV_TYPE: Mapping[int, Mapping[str, int]] = {
    **dict.fromkeys((2, 3, 4, 13, 14, 15, 29, 35), COPTER_MODE_NAMES),
    **dict.fromkeys((1, 19, 20, 21), PLANE_MODE_NAMES),  # fixed wing, QuadPlane VTOLs
    **dict.fromkeys((10, 11), ROVER_MODE_NAMES),  # ground rover, surface boat
    12: SUB_MODE_NAMES, 5: TRACKER_MODE_NAMES, 7: BLIMP_MODE_NAMES}


def ardupilot_mode_names(mav_type: int) -> Mapping[str, int]:
    """The mode names of the ArduPilot vehicle a HEARTBEAT's MAV_TYPE runs (Copter's for a
    type pymavlink does not map, as pymavlink's ``mode_mapping_byname`` users fall back to a
    quadrotor)."""
    return _BY_MAV_TYPE.get(mav_type, COPTER_MODE_NAMES)


_AP_BASE = STABILIZE_ENABLED | MANUAL_INPUT_ENABLED  # every ArduCopter mode (SITL)
_POSITION_CONTROL = _AP_BASE | GUIDED_ENABLED  # modes that hold a position (GUIDED_ENABLED)


def _mode(mode: IntEnum, role: Role, *, position: bool = True, armable: bool = True,
            flags: int = _POSITION_CONTROL) -> Mode:
    return Mode(int(mode), mode.name, role, needs_position=position, armable=armable,
                base_flags=flags)


_C = CopterMode
# The ArduCopter modes the simulator flies (others: "No such mode"). AUTO, RTL and LAND do
# not allow arming (AUTO_OPTIONS "allow arming" off); AUTO, GUIDED, LOITER and RTL need a
# position; each but STABILIZE holds a position (HEARTBEAT GUIDED_ENABLED, measured on SITL).
ARDUCOPTER_MODES = ArduPilotModes(
    names=COPTER_MODE_NAMES,
    flown={m.custom_mode: m for m in (
        _mode(_C.STABILIZE, Role.MANUAL, position=False, flags=_AP_BASE),
        _mode(_C.AUTO, Role.MISSION, armable=False),
        _mode(_C.GUIDED, Role.HOLD),
        _mode(_C.LOITER, Role.HOLD),
        _mode(_C.RTL, Role.RETURN, armable=False),
        _mode(_C.LAND, Role.LAND, position=False, armable=False))},
    initial=_C.STABILIZE, mission=_C.AUTO, alarm={"rtl": _C.RTL, "loiter": _C.LOITER},
    by_mav_type=_BY_MAV_TYPE)

_P = PlaneMode
# The ArduPlane modes the simulator flies; HEARTBEAT base_mode measured on ArduPlane SITL
# (May 2025): 81 (MANUAL_INPUT | STABILIZE | CUSTOM) in MANUAL, STABILIZE and FBWA, 89 (also
# GUIDED_ENABLED) in AUTO, RTL, LOITER, GUIDED and TAKEOFF. RTL is not armable ("PreArm: RTL
# mode not armable"); AUTO is (it takes off at once). ArduPlane has no LAND mode.
ARDUPLANE_MODES = ArduPilotModes(
    names=PLANE_MODE_NAMES,
    flown={m.custom_mode: m for m in (
        _mode(_P.MANUAL, Role.MANUAL, position=False, flags=_AP_BASE),
        _mode(_P.STABILIZE, Role.MANUAL, position=False, flags=_AP_BASE),
        _mode(_P.FLY_BY_WIRE_A, Role.MANUAL, position=False, flags=_AP_BASE),
        _mode(_P.AUTO, Role.MISSION),
        _mode(_P.RTL, Role.RETURN, armable=False),
        _mode(_P.LOITER, Role.HOLD),
        _mode(_P.GUIDED, Role.HOLD))},
    initial=_P.MANUAL, mission=_P.AUTO, alarm={"rtl": _P.RTL, "loiter": _P.LOITER},
    by_mav_type=_BY_MAV_TYPE)
