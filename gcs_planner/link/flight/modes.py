"""Flight modes as the vehicle's profile has them: names, the mission mode, DO_SET_MODE."""

from __future__ import annotations

from gcs_planner.link.connection import Vehicle
from gcs_planner.link.mav import Message, mavlink
from gcs_planner.vehicles.profile import FirmwareProfile

__all__ = ["ARMED", "mode_table", "mode_name", "in_mission_mode", "set_mode_command", "armed"]

ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED


def armed(heartbeat: Message | None) -> bool:
    """Whether ``heartbeat`` shows the vehicle armed (False without one)."""
    return heartbeat is not None and bool(heartbeat.base_mode & ARMED)


def mode_table(vehicle: Vehicle) -> dict[str, int]:
    """The vehicle's own flight modes, NAME -> HEARTBEAT custom_mode: ArduPilot's per
    vehicle type (Copter, Plane, Rover, ... as pymavlink maps MAV_TYPE), PX4's main/sub modes;
    empty for a firmware without flight modes (generic)."""
    return dict(vehicle.profile.modes.names_for(vehicle.mav_type))


def mode_name(vehicle: Vehicle, heartbeat: Message) -> str:
    """The vehicle's flight mode as its firmware names it (a number when unknown):
    ArduPilot's names for its vehicle type (custom_mode 11 is a plane's RTL, a copter's
    DRIFT), PX4's main.sub names, for a generic vehicle AUTO or not."""
    name = vehicle.profile.mode_name(int(heartbeat.custom_mode), vehicle.mav_type)
    if name is not None:
        return name
    return "AUTO" if heartbeat.base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED else "not AUTO"


def in_mission_mode(vehicle: Vehicle, heartbeat: Message) -> bool:
    """True when ``heartbeat`` reports the firmware's mission mode (generic: the AUTO flag)."""
    profile = vehicle.profile
    auto = profile.start.auto_mode
    if auto is None:
        return bool(heartbeat.base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED)
    return profile.mode_params(int(heartbeat.custom_mode)) == profile.mode_params(auto)


def set_mode_command(profile: FirmwareProfile, custom_mode: int) -> tuple[int, ...]:
    """The DO_SET_MODE command (number and params) that selects ``custom_mode``."""
    return (mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            *profile.mode_params(custom_mode))
