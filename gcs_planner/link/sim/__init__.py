"""The simulated vehicle: ArduPilot-, PX4- and MAVLink-spec-like mission protocol, flight
modes, arming, parameters, health telemetry and faults, a kinematic flight per airframe
(copter, plane) that can hit the ground, and a server with one or more ground station ports.

Every per-firmware and per-airframe fact it follows lives in ``gcs_planner.vehicles``
(``SimConfig.facts``); ``vehicle.SimVehicle`` puts together the parts that follow them.
"""

from gcs_planner.link.sim.config import AIRFRAMES, airframe_type
from gcs_planner.link.sim.flight import Flight, Phase, TrackSample
from gcs_planner.link.sim.health import GPS_FIXES
from gcs_planner.link.sim.mission_server import MissionServer, validate_item
from gcs_planner.link.sim.params import ParamTable
from gcs_planner.link.sim.plane import PlaneFlight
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

__all__ = ["AIRFRAMES", "ARDUPILOT", "GENERIC", "GPS_FIXES", "PX4", "Flight", "MissionServer",
           "ParamTable", "Phase", "PlaneFlight", "SimConfig", "SimServer", "SimVehicle",
           "TerrainDatabase", "TrackSample", "VehicleProfile", "airframe_type", "validate_item",
           "vehicle_profile"]
