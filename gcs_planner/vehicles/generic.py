"""The generic MAVLink vehicle: the MAVLink spec as written (e.g. a vehicle on MAVSDK's
mission server), which most non-ArduPilot/PX4 vehicles follow."""

from __future__ import annotations

from gcs_planner.mavlink_ids import FRAME_MISSION, Firmware
from gcs_planner.vehicles.airframes import Airframe
from gcs_planner.vehicles.conduct import Arming, MissionStart, ModeRules, Reports
from gcs_planner.vehicles.modes import NO_MODES
from gcs_planner.vehicles.params import ParamSet
from gcs_planner.vehicles.profile import FirmwareProfile, FlightStart
from gcs_planner.vehicles.protocol import COMMON_COMMANDS, NO_TERRAIN_FRAMES, MissionProtocol
from gcs_planner.vehicles.px4 import PX4_SENSORS
from gcs_planner.vehicles.rates import ARDUCOPTER_RATES
from gcs_planner.vehicles.telemetry import EKF, ESTIMATOR, Telemetry

__all__ = ["GENERIC", "GENERIC_PROTOCOL"]

# No home row, MISSION_REQUEST_INT, the old mission kept until the new one is complete,
# MAV_FRAME_MISSION for non-positional items.
GENERIC_PROTOCOL = MissionProtocol(
    Firmware.GENERIC, request_int=True, rerequest_s=1.5, abort_s=5.0,
    abort_ack=True, atomic=True, nack_out_of_order=False, reack_last=True,
    positional_frames=NO_TERRAIN_FRAMES, command_frames=frozenset({FRAME_MISSION}),
    commands=COMMON_COMMANDS)

GENERIC = FirmwareProfile(
    firmware=Firmware.GENERIC, airframe=Airframe.COPTER, label="generic MAVLink",
    protocol=GENERIC_PROTOCOL, modes=NO_MODES,
    start=FlightStart(None, None, mission_start=True),  # ARM and MISSION_START, no modes
    rates=ARDUCOPTER_RATES,
    telemetry=Telemetry(streams_position=True, estimator=EKF,
                        estimators=frozenset({EKF, ESTIMATOR})),
    params=ParamSet(),  # it serves none
    arming=Arming(
        refused_result="TEMPORARILY_REJECTED", disarm_refused_result="DENIED",
        gps_text="Preflight Fail: GPS fix too low", no_position_text="Arming denied: not ready",
        home_on_arm=False,  # it keeps its first home
        ground_disarm=False),
    mode_rules=ModeRules(refused_result="TEMPORARILY_REJECTED", failed_text="",
                         failed_severity=4, mission_start=MissionStart.ARMED_FIRST),
    reports=Reports(sensors=(PX4_SENSORS,) * 3),
    z_tol_m=1e-3, param_tol=1e-4, survey_camera="capture")
"""Any other MAVLink vehicle (MAV_AUTOPILOT neither ArduPilot nor PX4)."""
