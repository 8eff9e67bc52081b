"""The simulated vehicle: ArduPilot-, PX4- and MAVLink-spec-like mission protocol, flight
modes, arming and telemetry, and a kinematic flight."""

from gcs_planner.link.sim.flight import Flight, Phase, TrackSample
from gcs_planner.link.sim.mission_server import MissionServer, validate_item
from gcs_planner.link.sim.profiles import (
    ARDUPILOT,
    GENERIC,
    PX4,
    VehicleProfile,
    vehicle_profile,
)
from gcs_planner.link.sim.server import SimServer
from gcs_planner.link.sim.terrain import TerrainDatabase
from gcs_planner.link.sim.vehicle import SimConfig, SimVehicle

__all__ = ["ARDUPILOT", "GENERIC", "PX4", "Flight", "MissionServer", "Phase", "SimConfig",
           "SimServer", "SimVehicle", "TerrainDatabase", "TrackSample", "VehicleProfile",
           "validate_item", "vehicle_profile"]
