"""MAV_CMD and MAV_FRAME numbers the mission model knows, with names and location flags."""

from __future__ import annotations

# The frame numbers live below vehicles/ and mission/, which both use them.
from gcs_planner.mavlink_ids import (
    FRAME_GLOBAL,
    FRAME_GLOBAL_INT,
    FRAME_MISSION,
    FRAME_RELATIVE,
    FRAME_RELATIVE_INT,
    FRAME_TERRAIN,
    FRAME_TERRAIN_INT,
    GLOBAL_FRAMES,
)

__all__ = [
    "FRAME_GLOBAL", "FRAME_MISSION", "FRAME_RELATIVE", "FRAME_TERRAIN", "FRAME_GLOBAL_INT",
    "FRAME_RELATIVE_INT", "FRAME_TERRAIN_INT",
    "CANONICAL_FRAMES", "GLOBAL_FRAMES", "FRAME_SYNONYMS",
    "NAV_WAYPOINT", "NAV_LOITER_UNLIM", "NAV_RETURN_TO_LAUNCH", "NAV_LAND", "NAV_TAKEOFF",
    "NAV_VTOL_TAKEOFF", "NAV_VTOL_LAND", "NAV_LOITER_TURNS", "NAV_LOITER_TIME",
    "NAV_LOITER_TO_ALT", "DO_JUMP", "DO_CHANGE_SPEED", "DO_LAND_START",
    "command_name", "frame_name", "has_location", "canonical_frame",
]

CANONICAL_FRAMES = frozenset({FRAME_GLOBAL, FRAME_MISSION, FRAME_RELATIVE, FRAME_TERRAIN})
# The _INT global frames were superseded in 2024-03 by 0/3/10 (NOTES 2.1 correction): read
# them as synonyms, never write them.
FRAME_SYNONYMS = {FRAME_GLOBAL_INT: FRAME_GLOBAL, FRAME_RELATIVE_INT: FRAME_RELATIVE,
                  FRAME_TERRAIN_INT: FRAME_TERRAIN}

_FRAME_NAMES = {
    0: "GLOBAL", 1: "LOCAL_NED", 2: "MISSION", 3: "GLOBAL_RELATIVE_ALT", 4: "LOCAL_ENU",
    5: "GLOBAL_INT", 6: "GLOBAL_RELATIVE_ALT_INT", 7: "LOCAL_OFFSET_NED", 8: "BODY_NED",
    9: "BODY_OFFSET_NED", 10: "GLOBAL_TERRAIN_ALT", 11: "GLOBAL_TERRAIN_ALT_INT",
    12: "BODY_FRD", 20: "LOCAL_FRD", 21: "LOCAL_FLU",
}

NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_RETURN_TO_LAUNCH = 16, 17, 20
NAV_LOITER_TURNS, NAV_LOITER_TIME, NAV_LOITER_TO_ALT = 18, 19, 31
NAV_LAND, NAV_TAKEOFF, NAV_VTOL_TAKEOFF, NAV_VTOL_LAND = 21, 22, 84, 85
DO_JUMP, DO_CHANGE_SPEED, DO_LAND_START = 177, 178, 189

# id -> (name, has_location); has_location agrees with pymavlink's MAV_CMD metadata
# (a test checks it), so x/y mean degE7 exactly where QGC and MAVProxy scale them.
_COMMANDS: dict[int, tuple[str, bool]] = {
    16: ("NAV_WAYPOINT", True), 17: ("NAV_LOITER_UNLIM", True),
    18: ("NAV_LOITER_TURNS", True), 19: ("NAV_LOITER_TIME", True),
    20: ("NAV_RETURN_TO_LAUNCH", False), 21: ("NAV_LAND", True), 22: ("NAV_TAKEOFF", True),
    30: ("NAV_CONTINUE_AND_CHANGE_ALT", False), 31: ("NAV_LOITER_TO_ALT", True),
    80: ("NAV_ROI", True), 82: ("NAV_SPLINE_WAYPOINT", True), 84: ("NAV_VTOL_TAKEOFF", True),
    85: ("NAV_VTOL_LAND", True), 92: ("NAV_GUIDED_ENABLE", False), 93: ("NAV_DELAY", False),
    94: ("NAV_PAYLOAD_PLACE", True), 112: ("CONDITION_DELAY", False),
    113: ("CONDITION_CHANGE_ALT", False), 114: ("CONDITION_DISTANCE", False),
    115: ("CONDITION_YAW", False), 176: ("DO_SET_MODE", False), 177: ("DO_JUMP", False),
    178: ("DO_CHANGE_SPEED", False), 179: ("DO_SET_HOME", True), 181: ("DO_SET_RELAY", False),
    182: ("DO_REPEAT_RELAY", False), 183: ("DO_SET_SERVO", False),
    184: ("DO_REPEAT_SERVO", False), 189: ("DO_LAND_START", True),
    191: ("DO_GO_AROUND", False), 194: ("DO_SET_REVERSE", False),
    195: ("DO_SET_ROI_LOCATION", True), 196: ("DO_SET_ROI_WPNEXT_OFFSET", False),
    197: ("DO_SET_ROI_NONE", False), 201: ("DO_SET_ROI", True),
    202: ("DO_DIGICAM_CONFIGURE", False), 203: ("DO_DIGICAM_CONTROL", False),
    205: ("DO_MOUNT_CONTROL", False), 206: ("DO_SET_CAM_TRIGG_DIST", False),
    207: ("DO_FENCE_ENABLE", False), 208: ("DO_PARACHUTE", False), 211: ("DO_GRIPPER", False),
    212: ("DO_AUTOTUNE_ENABLE", False), 214: ("DO_SET_CAM_TRIGG_INTERVAL", False),
    222: ("DO_GUIDED_LIMITS", False), 223: ("DO_ENGINE_CONTROL", False),
    224: ("DO_SET_MISSION_CURRENT", False), 1000: ("DO_GIMBAL_MANAGER_PITCHYAW", False),
    2000: ("IMAGE_START_CAPTURE", False), 2001: ("IMAGE_STOP_CAPTURE", False),
    2500: ("VIDEO_START_CAPTURE", False), 2501: ("VIDEO_STOP_CAPTURE", False),
    3000: ("DO_VTOL_TRANSITION", False), 42600: ("DO_WINCH", False),
}


def command_name(command: int) -> str:
    """Short MAV_CMD name without the prefix, or ``CMD_<n>`` for one we do not know."""
    entry = _COMMANDS.get(command)
    return entry[0] if entry else f"CMD_{command}"


def frame_name(frame: int) -> str:
    """Short MAV_FRAME name without the prefix, or ``FRAME_<n>``."""
    return _FRAME_NAMES.get(frame, f"FRAME_{frame}")


def canonical_frame(frame: int) -> int:
    """Map the superseded _INT frames 5/6/11 to 0/3/10; other frames unchanged."""
    return FRAME_SYNONYMS.get(frame, frame)


def has_location(command: int, frame: int) -> bool:
    """True when x/y are lat/lon degE7 and z an altitude for this command and frame.

    Known commands follow pymavlink's ``has_location``; for an unknown (vendor) command we
    follow QGC and decide by the frame: a global frame means x/y are a position.
    """
    entry = _COMMANDS.get(command)
    if entry is not None:
        return entry[1]
    return canonical_frame(frame) in GLOBAL_FRAMES
