"""The old home of ``fly_mission`` and its helpers, kept for the callers that import them
from here (the services, the fleet, tests, benches); they live in ``link.flight``."""

from gcs_planner.link.flight import (
    FlightLog,
    Position,
    arm_when_ready,
    fly_mission,
    request_telemetry,
    wait_ready_to_fly,
)
from gcs_planner.link.vehicle_terrain import require_vehicle_terrain

__all__ = ["FlightLog", "Position", "arm_when_ready", "fly_mission", "request_telemetry",
           "require_vehicle_terrain", "wait_ready_to_fly"]
