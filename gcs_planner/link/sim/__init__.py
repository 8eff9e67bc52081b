"""The simulated vehicle: ArduPilot- and PX4-like mission protocol and a kinematic flight."""

from gcs_planner.link.sim.flight import Flight, Phase, TrackSample
from gcs_planner.link.sim.mission_server import MissionServer, validate_item
from gcs_planner.link.sim.profiles import ARDUPILOT, PX4, VehicleProfile, vehicle_profile
from gcs_planner.link.sim.server import SimServer
from gcs_planner.link.sim.vehicle import SimConfig, SimVehicle

__all__ = ["ARDUPILOT", "PX4", "Flight", "MissionServer", "Phase", "SimConfig", "SimServer",
           "SimVehicle", "TrackSample", "VehicleProfile", "validate_item", "vehicle_profile"]
