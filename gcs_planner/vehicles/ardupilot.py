"""ArduPilot: ArduCopter and ArduPlane, as measured on SITL (the May 2025 build in
``../shared/sitl``) or read in the ArduPilot source."""

from __future__ import annotations

import dataclasses

from gcs_planner.mavlink_ids import FRAME_MISSION, FRAME_TERRAIN, FRAME_TERRAIN_INT, Firmware
from gcs_planner.vehicles.airframes import Airframe
from gcs_planner.vehicles.ardupilot_modes import (
    ARDUCOPTER_MODES,
    ARDUPLANE_MODES,
    CopterMode,
    PlaneMode,
)
from gcs_planner.vehicles.conduct import (
    Arming,
    BatteryRule,
    MissionStart,
    ModeRules,
    Reports,
)
from gcs_planner.vehicles.mission_commands import ARDUCOPTER_COMMANDS
from gcs_planner.vehicles.params import INT8, INT16, INT32, REAL32, Param, ParamSet
from gcs_planner.vehicles.profile import FirmwareProfile, FlightStart
from gcs_planner.vehicles.protocol import (
    NO_TERRAIN_FRAMES,
    FenceParams,
    MissionProtocol,
)
from gcs_planner.vehicles.rates import ARDUCOPTER_RATES, ARDUPLANE_RATES
from gcs_planner.vehicles.telemetry import ARDUCOPTER_GROUPS, EKF, Telemetry

__all__ = ["ARDUCOPTER", "ARDUPLANE", "ARDUPILOT_PROTOCOL", "ARDUPILOT_FENCE", "ARDUCOPTER_PARAMS",
           "ARDUPLANE_PARAMS", "ARDUCOPTER_BANNER", "ARDUPLANE_BANNER"]

ARDUPILOT_PROTOCOL = MissionProtocol(
    Firmware.ARDUPILOT, request_int=False, rerequest_s=1.0, abort_s=8.0,
    abort_ack=True, atomic=False, nack_out_of_order=True, reack_last=False,
    positional_frames=NO_TERRAIN_FRAMES | {FRAME_MISSION, FRAME_TERRAIN, FRAME_TERRAIN_INT},
    command_frames=None, commands=ARDUCOPTER_COMMANDS.commands, home_item=True,
    centimetre_altitudes=True, nan_params_as_zero=True, keeps_autocontinue=False,
    command_frame_readback=0, buffered_lists=frozenset({1}))
"""Shared by every ArduPilot vehicle (AP_Mission, MissionItemProtocol_Waypoints; the fence
is buffered until complete, rally points are written as they arrive). ``commands``: every
command AP_Mission converts (``mission_commands``, where ArduPlane's table lacks
NAV_SPLINE_WAYPOINT)."""

ARDUPILOT_FENCE = FenceParams(
    enable="FENCE_ENABLE", types="FENCE_TYPE", zones_bit=4, circle_bit=2, radius="FENCE_RADIUS",
    alt_max_bit=1, alt_max="FENCE_ALT_MAX", margin="FENCE_MARGIN",
    bit_names=((1, "max altitude"), (2, "circle centred on home"),
               (4, "inclusion/exclusion circles and polygons"), (8, "min altitude")))
"""AC_Fence (May 2025): FENCE_TYPE bits AC_FENCE_TYPE_ALT_MAX 1, _CIRCLE 2, _POLYGON 4 (the
uploaded fence: polygons and circles alike, ``AC_PolyFence_loader::breached``), _ALT_MIN 8;
FENCE_ENABLE 1 enables every configured type but the floor (``AC_Fence::update``).
Defaults: Copter 7, Plane 4."""

# ArduCopter, values and types read from SITL (copter.parm defaults, May 2025 build): the
# parameters a ground station reads before a flight and those the simulator gives a meaning.
# SITL's build names the system ids MAV_SYSID / MAV_GCS_SYSID (SYSID_THISMAV / SYSID_MYGCS
# before 4.7).
ARDUCOPTER_PARAMS = (
    Param("FORMAT_VERSION", INT16, 120), Param("RTL_ALT", INT32, 1500),
    Param("RTL_SPEED", INT16, 0), Param("RTL_ALT_FINAL", INT16, 0),
    Param("RTL_LOIT_TIME", INT32, 5000), Param("WPNAV_SPEED", REAL32, 1000),
    Param("WPNAV_SPEED_UP", REAL32, 250), Param("WPNAV_SPEED_DN", REAL32, 150),
    Param("WPNAV_RADIUS", REAL32, 200), Param("WPNAV_ACCEL", REAL32, 250),
    Param("LAND_SPEED", INT16, 50), Param("LAND_ALT_LOW", INT16, 1000),
    Param("PILOT_SPEED_UP", INT16, 250), Param("WP_YAW_BEHAVIOR", INT8, 2),
    Param("ANGLE_MAX", INT16, 3000), Param("TERRAIN_ENABLE", INT8, 1),
    Param("TERRAIN_SPACING", INT16, 100), Param("TERRAIN_OFS_MAX", REAL32, 30),
    Param("DISARM_DELAY", INT8, 10), Param("ARMING_CHECK", INT32, 1),
    Param("MAV_SYSID", INT16, 1), Param("MAV_GCS_SYSID", INT16, 255),
    Param("FENCE_ENABLE", INT8, 0), Param("FENCE_TYPE", INT8, 7),
    Param("FENCE_ACTION", INT8, 1), Param("FENCE_ALT_MAX", REAL32, 100),
    Param("FENCE_RADIUS", REAL32, 150), Param("FENCE_MARGIN", REAL32, 2),
    Param("FENCE_TOTAL", INT8, 0), Param("RALLY_TOTAL", INT8, 0),
    Param("FS_GCS_ENABLE", INT8, 0),
    Param("FS_THR_ENABLE", INT8, 1), Param("BATT_MONITOR", INT8, 4),
    Param("BATT_CAPACITY", INT32, 3300), Param("BATT_LOW_VOLT", REAL32, 10.5),
    Param("BATT_CRT_VOLT", REAL32, 0), Param("BATT_LOW_MAH", REAL32, 0),
    Param("BATT_ARM_VOLT", REAL32, 0), Param("BATT_FS_LOW_ACT", INT8, 0),
    Param("GPS1_TYPE", INT8, 1), Param("MIS_TOTAL", INT16, 0, read_only=True),
    Param("MIS_RESTART", INT8, 0), Param("STAT_BOOTCNT", INT16, 1),
    Param("STAT_FLTTIME", INT32, 0), Param("STAT_RUNTIME", INT32, 0),
    Param("BARO1_GND_PRESS", REAL32, 101324.9765625, read_only=True),
)
# FENCE_TOTAL and RALLY_TOTAL are INT8 on that build (AC_Fence ``AP_Int8 _total``, AP_Rally);
# the vehicle sets them itself after every fence or rally change (write_fence: fence items
# but the return point, + 2, or 0 below 3 such items; the number of rally points).
# ArduPlane, read from SITL the same way (plane.parm): AIRSPEED_CRUISE, AIRSPEED_MIN,
# AIRSPEED_MAX, WP_RADIUS and WP_LOITER_RAD come from that file, the rest are defaults.
# Plane has no DISARM_DELAY: it disarms LAND_DISARMDELAY s after a landing only.
ARDUPLANE_PARAMS = (
    Param("FORMAT_VERSION", INT16, 13), Param("RTL_ALTITUDE", REAL32, 100),
    Param("RTL_RADIUS", INT16, 0), Param("RTL_AUTOLAND", INT8, 0),
    Param("AIRSPEED_CRUISE", REAL32, 22), Param("AIRSPEED_MIN", INT16, 10),
    Param("AIRSPEED_MAX", INT16, 30), Param("WP_RADIUS", INT16, 50),
    Param("WP_LOITER_RAD", INT16, 80), Param("TKOFF_ALT", INT16, 50),
    Param("TKOFF_DIST", INT16, 200), Param("TECS_CLMB_MAX", REAL32, 5),
    Param("TECS_SINK_MAX", REAL32, 5), Param("TECS_SINK_MIN", REAL32, 2),
    Param("LAND_FLARE_ALT", REAL32, 3), Param("LAND_DISARMDELAY", INT8, 20),
    Param("ROLL_LIMIT_DEG", REAL32, 65), Param("PTCH_LIM_MAX_DEG", REAL32, 25),
    Param("ALT_SLOPE_MIN", INT16, 15),
    Param("PTCH_LIM_MIN_DEG", REAL32, -20), Param("INITIAL_MODE", INT8, 0),
    Param("TERRAIN_ENABLE", INT8, 1), Param("TERRAIN_SPACING", INT16, 100),
    Param("TERRAIN_FOLLOW", INT32, 0), Param("TERRAIN_OFS_MAX", REAL32, 30),
    Param("ARMING_CHECK", INT32, 1), Param("MAV_SYSID", INT16, 1),
    Param("MAV_GCS_SYSID", INT16, 255), Param("FENCE_ENABLE", INT8, 0),
    Param("FENCE_TYPE", INT8, 4), Param("FENCE_ACTION", INT8, 1),
    Param("FENCE_ALT_MAX", REAL32, 100), Param("FENCE_RADIUS", REAL32, 300),
    Param("FENCE_MARGIN", REAL32, 2), Param("FENCE_TOTAL", INT8, 0),
    Param("RALLY_TOTAL", INT8, 0), Param("FS_GCS_ENABL", INT8, 0), Param("THR_FAILSAFE", INT8, 1),
    Param("BATT_MONITOR", INT8, 4), Param("BATT_CAPACITY", INT32, 3300),
    Param("BATT_LOW_VOLT", REAL32, 0), Param("BATT_CRT_VOLT", REAL32, 0),
    Param("BATT_LOW_MAH", REAL32, 0), Param("BATT_ARM_VOLT", REAL32, 0),
    Param("BATT_FS_LOW_ACT", INT8, 0), Param("GPS1_TYPE", INT8, 1),
    Param("MIS_TOTAL", INT16, 1, read_only=True), Param("MIS_RESTART", INT8, 0),
    Param("STAT_BOOTCNT", INT16, 1), Param("STAT_FLTTIME", INT32, 0),
    Param("STAT_RUNTIME", INT32, 0),
    Param("BARO1_GND_PRESS", REAL32, 101324.53125, read_only=True),
)
# GCS_MAVLINK::send_banner, measured on SITL
ARDUCOPTER_BANNER = ("ArduCopter V4.7.0-dev (90700977)", "5d1219c7c4c5404aaa1f6d2a48adfda4",
                     "Frame: QUAD/PLUS")
ARDUPLANE_BANNER = ("ArduPlane V4.7.0-dev (90700977)", "5d1219c7c4c5404aaa1f6d2a48adfda4")

_PARAM_ROLES = {"system": "MAV_SYSID", "terrain_enable": "TERRAIN_ENABLE",
                "terrain_spacing": "TERRAIN_SPACING", "arming_check": "ARMING_CHECK",
                "runtime": "STAT_RUNTIME"}
_TELEMETRY = Telemetry(streams_position=False, estimator=EKF, estimators=frozenset({EKF}),
                       groups=ARDUCOPTER_GROUPS)
_MODE_RULES = ModeRules(
    refused_result="FAILED", failed_text="Mode change to {name} failed: {reason}",
    failed_severity=4, mission_start=MissionStart.AUTO)

# ArduCopter SITL, disarmed in STABILIZE with a 3D fix: SYS_STATUS present / enabled / health
_COPTER_SENSORS = (1399979055, 1382128687, 1467063343)
_PLANE_SENSORS = (325188671, 308379711, 322011199)  # ArduPlane SITL, MANUAL, 3D fix

ARDUCOPTER = FirmwareProfile(
    firmware=Firmware.ARDUPILOT, airframe=Airframe.COPTER, label="ArduCopter",
    protocol=ARDUPILOT_PROTOCOL, modes=ARDUCOPTER_MODES,
    # GUIDED -> arm -> AUTO -> MISSION_START, as Mission Planner and QGC do on a Copter.
    start=FlightStart(CopterMode.GUIDED, CopterMode.AUTO, mission_start=True),
    rates=ARDUCOPTER_RATES, telemetry=_TELEMETRY,
    params=ParamSet(ARDUCOPTER_PARAMS, encoding="c_cast", banner=ARDUCOPTER_BANNER,
                    unknown_texts=False, disarm_delay="DISARM_DELAY", **_PARAM_ROLES),
    arming=Arming(
        refused_result="FAILED", disarm_refused_result="FAILED",
        gps_text="PreArm: GPS 1: Bad fix", no_position_text="Arm: Need Position Estimate",
        battery_text="PreArm: Battery 1 low voltage failsafe",  # AP_BattMonitor
        needs_mission_text="Arm: Mode requires mission",
        not_armable_text="Arm: {name} mode not armable",
        terrain_checks=True,  # AP_Arming::terrain_checks
        armed_text="Arming motors", disarmed_text="Disarming motors",
        disarm_resets_mission=True, land_disarm_s=0.5,  # about 0.5 s, measured on SITL
        battery=BatteryRule("BATT_LOW_VOLT", volts=True)),
    mode_rules=dataclasses.replace(_MODE_RULES, auto_needs_takeoff=True,
                                   auto_waits_for_start=True),
    reports=Reports(
        sensors=_COPTER_SENSORS, unknown_message_result="FAILED",  # SITL: MSG_LAST
        ready_text="ArduPilot Ready", boot_upload_text="Only 0 items are supported",
        reached_text="Reached command #{seq}", reports_land_reached=False,
        mission_state_by_mode=True, standby_on_ground=True,
        vtol_state=3,  # MAV_VTOL_STATE_MC, as ArduCopter SITL reports it
        terrain_database=True),
    z_tol_m=0.006, param_tol=1.0,
    takeoff_here=True)  # Copter climbs in place and ignores NAV_TAKEOFF's lat/lon
"""ArduCopter (any multirotor or heli running it)."""

ARDUPLANE = FirmwareProfile(
    firmware=Firmware.ARDUPILOT, airframe=Airframe.PLANE, label="ArduPlane",
    protocol=ARDUPILOT_PROTOCOL, modes=ARDUPLANE_MODES,
    # Arm in MANUAL, then AUTO (it takes off at once); MISSION_START after it is accepted
    # and harmless. Armed first, as with DO_LAND_START in the mission it refuses to arm in
    # AUTO ("PreArm: In landing sequence").
    start=FlightStart(PlaneMode.MANUAL, PlaneMode.AUTO, mission_start=True),
    rates=ARDUPLANE_RATES, telemetry=_TELEMETRY,
    params=ParamSet(ARDUPLANE_PARAMS, encoding="c_cast", banner=ARDUPLANE_BANNER,
                    unknown_texts=False, **_PARAM_ROLES),
    arming=Arming(
        refused_result="FAILED", disarm_refused_result="FAILED",
        gps_text="PreArm: GPS 1: Bad fix", no_position_text="Arm: AHRS: waiting for home",
        battery_text="PreArm: Battery 1 low voltage failsafe",
        not_armable_text="Arm: {name} mode not armable", terrain_checks=True,
        armed_text="Throttle armed", disarmed_text="Throttle disarmed",
        auto_disarm_text="Auto disarmed", ground_disarm=False,
        land_disarm_s=20.0,  # LAND_DISARMDELAY
        battery=BatteryRule("BATT_LOW_VOLT", volts=True)),
    mode_rules=dataclasses.replace(_MODE_RULES, mission_needs_items=False,
                                   mission_end_rtl=True),
    reports=Reports(
        sensors=_PLANE_SENSORS, unknown_message_result="FAILED",
        ready_text="ArduPilot Ready", boot_upload_text="Only 0 items are supported",
        reached_text="Reached waypoint #{seq} dist 0m", reports_land_reached=False,
        mission_state_by_mode=True, standby_on_ground=True,
        vtol_state=0,  # MAV_VTOL_STATE_UNDEFINED (no QuadPlane)
        terrain_database=True),
    z_tol_m=0.006, param_tol=1.0, takeoff_here=True,  # it takes off along its heading
    kinematics="plane")
"""ArduPlane (a fixed wing without QuadPlane)."""
