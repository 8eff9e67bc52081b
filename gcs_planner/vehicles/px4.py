"""PX4 (multicopter), as read in the PX4 source (v1.14 defaults, Commander, mavlink module)."""

from __future__ import annotations

from gcs_planner.mavlink_ids import FRAME_MISSION, Firmware
from gcs_planner.vehicles.airframes import Airframe
from gcs_planner.vehicles.conduct import (
    Arming,
    BatteryRule,
    MissionStart,
    ModeRules,
    Reports,
)
from gcs_planner.vehicles.mission_commands import PX4_COMMANDS
from gcs_planner.vehicles.modes import (
    AUTO_ENABLED,
    GUIDED_ENABLED,
    MANUAL_INPUT_ENABLED,
    STABILIZE_ENABLED,
    Mode,
    Px4Auto,
    Px4Main,
    Px4Modes,
    Role,
    px4_custom_mode,
)
from gcs_planner.vehicles.params import INT32, REAL32, Param, ParamSet
from gcs_planner.vehicles.profile import FirmwareProfile, FlightStart
from gcs_planner.vehicles.protocol import NO_TERRAIN_FRAMES, MissionProtocol
from gcs_planner.vehicles.rates import PX4_RATES
from gcs_planner.vehicles.telemetry import ESTIMATOR, PX4_NORMAL_PERIODS, Telemetry

__all__ = ["PX4", "PX4_PROTOCOL", "PX4_PARAMS", "PX4_MODES", "PX4_MODE_NAMES",
           "PX4_SENSORS"]

PX4_PROTOCOL = MissionProtocol(
    Firmware.PX4, request_int=True, rerequest_s=0.25, abort_s=5.0,
    abort_ack=False, atomic=True, nack_out_of_order=False, reack_last=True,
    busy_answers_partner=True, positional_frames=NO_TERRAIN_FRAMES,
    command_frames=frozenset({FRAME_MISSION}), commands=PX4_COMMANDS.commands)
"""mavlink_mission.cpp: MISSION_REQUEST_INT, the old mission kept until the new one is in;
``commands`` as parse_mavlink_mission_item takes them (``mission_commands.PX4_COMMANDS``)."""

# PX4 (parameter defaults of PX4 v1.14, multicopter): speeds in m/s, delays in s.
PX4_PARAMS = (
    Param("MAV_SYS_ID", INT32, 1), Param("MAV_COMP_ID", INT32, 1),
    Param("MPC_XY_CRUISE", REAL32, 5.0), Param("MPC_XY_VEL_MAX", REAL32, 12.0),
    Param("MPC_Z_V_AUTO_UP", REAL32, 3.0), Param("MPC_Z_V_AUTO_DN", REAL32, 1.5),
    Param("MPC_LAND_SPEED", REAL32, 0.7), Param("MIS_TAKEOFF_ALT", REAL32, 2.5),
    Param("NAV_ACC_RAD", REAL32, 10.0), Param("RTL_RETURN_ALT", REAL32, 60.0),
    Param("RTL_DESCEND_ALT", REAL32, 30.0), Param("COM_DISARM_PRFLT", REAL32, 10.0),
    Param("COM_DISARM_LAND", REAL32, 2.0), Param("COM_ARM_WO_GPS", INT32, 1),
    Param("GF_ACTION", INT32, 2), Param("GF_MAX_HOR_DIST", REAL32, 0.0),
    Param("GF_MAX_VER_DIST", REAL32, 0.0), Param("BAT1_N_CELLS", INT32, 3),
    Param("BAT1_CAPACITY", REAL32, -1.0), Param("BAT_LOW_THR", REAL32, 0.15),
    Param("BAT_CRIT_THR", REAL32, 0.07), Param("BAT_EMERGEN_THR", REAL32, 0.05),
    Param("SYS_AUTOSTART", INT32, 4001),
)

# Ground stations' PX4 mode names -> custom_mode (pymavlink's mavutil.px4_map)
PX4_MODE_NAMES = {
    "MANUAL": px4_custom_mode(Px4Main.MANUAL), "STABILIZED": px4_custom_mode(Px4Main.STABILIZED),
    "ACRO": px4_custom_mode(Px4Main.ACRO), "RATTITUDE": px4_custom_mode(Px4Main.RATTITUDE),
    "ALTCTL": px4_custom_mode(Px4Main.ALTCTL), "POSCTL": px4_custom_mode(Px4Main.POSCTL),
    "LOITER": px4_custom_mode(Px4Main.AUTO, Px4Auto.LOITER),
    "MISSION": px4_custom_mode(Px4Main.AUTO, Px4Auto.MISSION),
    "RTL": px4_custom_mode(Px4Main.AUTO, Px4Auto.RTL),
    "LAND": px4_custom_mode(Px4Main.AUTO, Px4Auto.LAND),
    "RTGS": px4_custom_mode(Px4Main.AUTO, Px4Auto.RTGS),
    "FOLLOWME": px4_custom_mode(Px4Main.AUTO, Px4Auto.FOLLOW_TARGET),
    "OFFBOARD": px4_custom_mode(Px4Main.OFFBOARD),
    "TAKEOFF": px4_custom_mode(Px4Main.AUTO, Px4Auto.TAKEOFF)}

# HEARTBEAT base_mode flags per main mode, as PX4 sets them (get_mavlink_navigation_mode)
_MANUAL = MANUAL_INPUT_ENABLED
_ALTCTL = MANUAL_INPUT_ENABLED | STABILIZE_ENABLED
_POSCTL = _ALTCTL | GUIDED_ENABLED
_AUTO = AUTO_ENABLED | GUIDED_ENABLED | STABILIZE_ENABLED


def _auto(sub: int, label: str, role: Role) -> Mode:
    return Mode(px4_custom_mode(Px4Main.AUTO, sub), label, role, base_flags=_AUTO)


# The PX4 modes the simulator flies, labelled as PX4 names them in its messages; all but
# Manual and Altitude need a position ("Switching to X is currently not available").
PX4_MODES = Px4Modes(
    names=PX4_MODE_NAMES,
    flown={m.custom_mode: m for m in (
        Mode(px4_custom_mode(Px4Main.MANUAL), "Manual", Role.MANUAL, needs_position=False,
             base_flags=_MANUAL),
        Mode(px4_custom_mode(Px4Main.ALTCTL), "Altitude", Role.MANUAL, needs_position=False,
             base_flags=_ALTCTL),
        Mode(px4_custom_mode(Px4Main.POSCTL), "Position", Role.HOLD, base_flags=_POSCTL),
        _auto(Px4Auto.TAKEOFF, "Takeoff", Role.HOLD),
        _auto(Px4Auto.LOITER, "Hold", Role.HOLD),
        _auto(Px4Auto.MISSION, "Mission", Role.MISSION),
        _auto(Px4Auto.RTL, "Return", Role.RETURN),
        _auto(Px4Auto.LAND, "Land", Role.LAND))},
    initial=px4_custom_mode(Px4Main.POSCTL),
    mission=px4_custom_mode(Px4Main.AUTO, Px4Auto.MISSION),
    alarm={"rtl": px4_custom_mode(Px4Main.AUTO, Px4Auto.RTL),  # Return
           "loiter": px4_custom_mode(Px4Main.AUTO, Px4Auto.LOITER)})  # Hold

# SYS_STATUS bits: 3D gyro, accel, mag, absolute pressure, GPS, motor outputs, AHRS,
# battery, pre-arm check (MAV_SYS_STATUS_*; a test checks the sum)
PX4_SENSORS = 0x1220802F

PX4 = FirmwareProfile(
    firmware=Firmware.PX4, airframe=Airframe.COPTER, label="PX4",
    protocol=PX4_PROTOCOL, modes=PX4_MODES,
    # Mission mode (AUTO.MISSION), then arm: PX4 takes off by itself.
    start=FlightStart(None, px4_custom_mode(Px4Main.AUTO, Px4Auto.MISSION),
                      mission_start=False),
    rates=PX4_RATES,
    telemetry=Telemetry(streams_position=True, estimator=ESTIMATOR,
                        estimators=frozenset({ESTIMATOR}), status_periods=PX4_NORMAL_PERIODS),
    params=ParamSet(PX4_PARAMS, encoding="bytewise", unknown_texts=True,
                    disarm_delay="COM_DISARM_PRFLT", system="MAV_SYS_ID",
                    component="MAV_COMP_ID"),
    arming=Arming(
        refused_result="TEMPORARILY_REJECTED", disarm_refused_result="TEMPORARILY_REJECTED",
        gps_text="Preflight Fail: GPS fix too low",
        no_position_text="Preflight Fail: ekf2 missing data",
        auto_disarm_text="Disarmed by {why}",
        land_disarm_s=2.0,  # COM_DISARM_LAND
        battery=BatteryRule("BAT_LOW_THR", volts=False)),
    mode_rules=ModeRules(
        refused_result="TEMPORARILY_REJECTED",
        failed_text="Switching to {name} is currently not available", failed_severity=2,
        mission_start=MissionStart.MODE_AND_ARM, checks_disarmed=True),
    reports=Reports(sensors=(PX4_SENSORS,) * 3),
    z_tol_m=1e-3, param_tol=1e-4)
"""PX4 on a multicopter."""
