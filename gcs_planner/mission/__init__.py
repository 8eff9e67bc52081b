"""Missions: MAVLink items, the wire lists a firmware expects, the path builder and mission
files."""

from gcs_planner.mission.builder import (
    AltitudeFrame,
    BuildOptions,
    Finish,
    build_mission,
)
from gcs_planner.mission.files import load_mission, save_mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Firmware, Home, Mission
from gcs_planner.mission.wire import (
    diff_items,
    from_vehicle_items,
    mission_warnings,
    to_vehicle_items,
)

__all__ = [
    "AltitudeFrame", "BuildOptions", "Finish", "Firmware", "Home",
    "Mission", "MissionItem", "build_mission", "diff_items", "from_vehicle_items",
    "load_mission", "mission_warnings", "save_mission", "to_vehicle_items",
]
