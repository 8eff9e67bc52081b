"""Missions: MAVLink items, firmware profiles, the path builder and mission files."""

from gcs_planner.mission.builder import (
    AltitudeFrame,
    BuildOptions,
    Finish,
    HeightSource,
    build_mission,
)
from gcs_planner.mission.files import load_mission, save_mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Firmware, Home, Mission
from gcs_planner.mission.profiles import (
    PROFILES,
    diff_items,
    from_vehicle_items,
    mission_warnings,
    to_vehicle_items,
)

__all__ = [
    "AltitudeFrame", "BuildOptions", "Finish", "Firmware", "HeightSource", "Home",
    "Mission", "MissionItem", "PROFILES", "build_mission", "diff_items", "from_vehicle_items",
    "load_mission", "mission_warnings", "save_mission", "to_vehicle_items",
]
