"""Flight modes per firmware: their names, the mission mode, DO_SET_MODE, the alarm's mode."""

from __future__ import annotations

from gcs_planner.link.connection import Vehicle
from gcs_planner.link.flight.state import OnAlarm
from gcs_planner.link.mav import Message, mavlink, mavutil
from gcs_planner.mission.model import Firmware
from gcs_planner.mission.profiles import (
    PROFILES,
    CopterMode,
    FirmwareProfile,
    Px4Auto,
    Px4Main,
    px4_custom_mode,
)

__all__ = ["ARMED", "mode_table", "mode_name", "in_mission_mode", "set_mode_command",
           "alarm_mode", "armed"]

ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED


def armed(heartbeat: Message | None) -> bool:
    """Whether ``heartbeat`` shows the vehicle armed (False without one)."""
    return heartbeat is not None and bool(heartbeat.base_mode & ARMED)


def mode_table(vehicle: Vehicle) -> dict[str, int]:
    """The vehicle's own flight modes, NAME -> HEARTBEAT custom_mode: ArduPilot's per
    airframe (Copter, Plane, Rover, ... as pymavlink maps MAV_TYPE), PX4's main/sub modes;
    empty for a firmware without flight modes (generic)."""
    if vehicle.firmware is Firmware.ARDUPILOT:
        return dict(mavutil.mode_mapping_byname(vehicle.mav_type) or
                    mavutil.mode_mapping_byname(mavlink.MAV_TYPE_QUADROTOR))
    if vehicle.firmware is Firmware.PX4:
        return {name: px4_custom_mode(main, sub)
                for name, (_, main, sub) in mavutil.px4_map.items()}
    return {}


def mode_name(vehicle: Vehicle, heartbeat: Message) -> str:
    """The vehicle's flight mode as its firmware names it (a number when unknown):
    ArduPilot's names for its airframe (custom_mode 11 is a plane's RTL, a copter's DRIFT),
    PX4's main.sub names, for a generic vehicle AUTO or not."""
    custom = int(heartbeat.custom_mode)
    if vehicle.firmware is Firmware.ARDUPILOT:
        names = {value: name for name, value in mode_table(vehicle).items()}
        return names.get(custom, f"mode {custom}")
    name = PROFILES[vehicle.firmware].mode_name(custom)
    if name is not None:
        return name
    return "AUTO" if heartbeat.base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED else "not AUTO"


def in_mission_mode(vehicle: Vehicle, heartbeat: Message) -> bool:
    """True when ``heartbeat`` reports the firmware's mission mode (generic: the AUTO flag)."""
    profile = PROFILES[vehicle.firmware]
    auto = profile.start.auto_mode
    if auto is None:
        return bool(heartbeat.base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED)
    return profile.mode_params(int(heartbeat.custom_mode)) == profile.mode_params(auto)


def set_mode_command(profile: FirmwareProfile, custom_mode: int) -> tuple[int, ...]:
    """The DO_SET_MODE command (number and params) that selects ``custom_mode``."""
    return (mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            *profile.mode_params(custom_mode))


_ALARM_MODES: dict[Firmware, dict[str, int]] = {
    Firmware.ARDUPILOT: {"rtl": CopterMode.RTL, "loiter": CopterMode.LOITER},
    Firmware.PX4: {"rtl": px4_custom_mode(Px4Main.AUTO, Px4Auto.RTL),
                   "loiter": px4_custom_mode(Px4Main.AUTO, Px4Auto.LOITER)},  # Return, Hold
}


def alarm_mode(firmware: Firmware, on_alarm: OnAlarm) -> int | None:
    """The HEARTBEAT custom_mode ``on_alarm`` commands on ``firmware``: ArduCopter RTL or
    LOITER, PX4 AUTO.RTL (Return) or AUTO.LOITER (Hold); None for "none" and for the generic
    profile, which knows no flight modes."""
    return _ALARM_MODES.get(firmware, {}).get(on_alarm)

