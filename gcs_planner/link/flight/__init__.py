"""The flight as sans-IO machines: readiness, the start per firmware, the watch with its
end conditions and alarms, and the one mode switch; ``fly`` runs them over a link."""

from gcs_planner.link.flight.fly import (
    arm_when_ready,
    fly_mission,
    request_telemetry,
    wait_ready_to_fly,
)
from gcs_planner.link.flight.mission import FlightMachine
from gcs_planner.link.flight.modes import ARMED, in_mission_mode, mode_name, mode_table
from gcs_planner.link.flight.phases import WatchState
from gcs_planner.link.flight.ready import ReadyMachine
from gcs_planner.link.flight.start import Started, StartMachine
from gcs_planner.link.flight.state import FlightLog, OnAlarm, Position, WatchOptions
from gcs_planner.link.flight.switch import Switch, SwitchMachine, Verdict
from gcs_planner.link.flight.watch import FlightWatch

__all__ = ["ARMED", "FlightLog", "FlightMachine", "FlightWatch", "OnAlarm", "Position",
           "ReadyMachine", "StartMachine", "Started", "Switch", "SwitchMachine", "Verdict",
           "WatchOptions", "WatchState", "arm_when_ready", "fly_mission", "in_mission_mode",
           "mode_name", "mode_table", "request_telemetry", "wait_ready_to_fly"]
