"""The facts in vehicles/ against their sources: MAVLink numbers (pymavlink), the firmware
parameter defaults (PX4 source, ArduPilot SITL's defaults files), and each other (rates are
the parameter defaults, the simulator's settings name parameters of the table)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import gcs_planner
from gcs_planner.link.mav import mavlink, mavutil
from gcs_planner.vehicles import (
    ALL_PROFILES,
    ARDUCOPTER,
    ARDUPLANE,
    GENERIC,
    PX4,
    airframes,
    params,
    telemetry,
)
from gcs_planner.vehicles.protocol import COMMON_COMMANDS, SPLINE_WAYPOINT
from gcs_planner.vehicles.px4 import PX4_SENSORS


def _defaults(profile) -> dict[str, float]:
    return {p.name: p.default for p in profile.params.table}


def test_mavlink_numbers_are_pymavlinks():
    for name in ("UINT8", "INT8", "UINT16", "INT16", "UINT32", "INT32", "REAL32"):
        assert getattr(params, name) == getattr(mavlink, "MAV_PARAM_TYPE_" + name)
    for name in ("ALL", "EXTENDED_STATUS", "POSITION", "EXTRA3"):
        assert getattr(telemetry, "DATA_STREAM_" + name) == getattr(mavlink,
                                                                    "MAV_DATA_STREAM_" + name)
    names = {mavlink.enums["MAV_CMD"][c].name.removeprefix("MAV_CMD_") for c in COMMON_COMMANDS}
    assert {"NAV_WAYPOINT", "NAV_TAKEOFF", "NAV_LAND", "DO_JUMP", "DO_GRIPPER"} <= names
    assert len(names) == len(COMMON_COMMANDS) == 23
    assert SPLINE_WAYPOINT == mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT
    assert ARDUCOPTER.reports.vtol_state == mavlink.MAV_VTOL_STATE_MC
    assert ARDUPLANE.reports.vtol_state == mavlink.MAV_VTOL_STATE_UNDEFINED  # SITL: 0


def test_px4_sensor_bits():
    bits = ("SENSOR_3D_GYRO", "SENSOR_3D_ACCEL", "SENSOR_3D_MAG", "SENSOR_ABSOLUTE_PRESSURE",
            "SENSOR_GPS", "AHRS", "SENSOR_BATTERY", "PREARM_CHECK", "SENSOR_MOTOR_OUTPUTS")
    expected = 0
    for bit in bits:
        expected |= getattr(mavlink, "MAV_SYS_STATUS_" + bit)
    assert expected == PX4_SENSORS


def test_airframe_types_are_pymavlinks():
    """Copters are what pymavlink maps to ArduCopter's modes; VTOLs its VTOL_* types."""
    acm = {t for t, table in mavutil.AP_MAV_TYPE_MODE_MAP.items()
           if table is mavutil.mode_mapping_acm}
    assert airframes.COPTER_TYPES == acm
    assert airframes.PLANE_TYPES == {mavlink.MAV_TYPE_FIXED_WING}
    vtol = {getattr(mavlink, n) for n in dir(mavlink) if n.startswith("MAV_TYPE_VTOL_")}
    assert vtol <= airframes.VTOL_TYPES


@pytest.mark.parametrize("profile", ALL_PROFILES, ids=lambda p: p.label)
def test_parameter_tables_are_well_formed(profile):
    table = profile.params.table
    names = [p.name for p in table]
    assert len(set(names)) == len(names) and all(len(n) <= 16 for n in names)
    types = {getattr(mavlink, n) for n in dir(mavlink) if n.startswith("MAV_PARAM_TYPE_")}
    assert all(p.type in types for p in table)
    assert (profile.params.encoding == "c_cast") == (profile is ARDUCOPTER
                                                     or profile is ARDUPLANE)


# PX4 parameter defaults (PARAM_DEFINE_FLOAT in PX4/PX4-Autopilot: commander_params.c,
# battery_params.c, multicopter position control): checked in the source
PX4_SOURCE = {"COM_DISARM_PRFLT": 10.0, "COM_DISARM_LAND": 2.0, "BAT_LOW_THR": 0.15,
              "MPC_Z_V_AUTO_UP": 3.0}


def test_px4_defaults_are_its_source():
    defaults = _defaults(PX4)
    assert {k: defaults[k] for k in PX4_SOURCE} == PX4_SOURCE
    assert PX4.arming.land_disarm_s == defaults["COM_DISARM_LAND"]
    assert PX4.rates.climb_m_s == defaults["MPC_Z_V_AUTO_UP"]
    assert PX4.rates.descent_m_s == defaults["MPC_Z_V_AUTO_DN"]
    assert PX4.rates.land_m_s == defaults["MPC_LAND_SPEED"]


def test_px4_normal_streams_are_its_mavlink_main():
    """mavlink_main.cpp MAVLINK_MODE_NORMAL: SYS_STATUS and GPS_RAW_INT 1 Hz,
    BATTERY_STATUS, ESTIMATOR_STATUS and HOME_POSITION 0.5 Hz, EXTENDED_SYS_STATE 1 Hz."""
    t = PX4.telemetry
    assert dict(t.status_periods) == {"SYS_STATUS": 1.0, "GPS_RAW_INT": 1.0,
                                      "BATTERY_STATUS": 2.0, "ESTIMATOR_STATUS": 2.0,
                                      "HOME_POSITION": 2.0}
    assert t.ext_sys_state_s == 1.0 and t.streams_position and t.groups is None
    assert not t.offers("EKF_STATUS_REPORT") and t.offers("ESTIMATOR_STATUS")
    assert not ARDUCOPTER.telemetry.offers("ESTIMATOR_STATUS")
    assert GENERIC.telemetry.offers("ESTIMATOR_STATUS") and GENERIC.telemetry.offers(
        "EKF_STATUS_REPORT")


def test_arducopter_rates_are_its_parameter_defaults():
    """WPNAV_SPEED_UP (also the takeoff's), WPNAV_SPEED_DN, LAND_SPEED below LAND_ALT_LOW,
    WPNAV_ACCEL; centimetres in the table."""
    d = _defaults(ARDUCOPTER)
    r = ARDUCOPTER.rates
    assert (r.takeoff_m_s, r.climb_m_s, r.descent_m_s) == (d["WPNAV_SPEED_UP"] / 100,
                                                           d["WPNAV_SPEED_UP"] / 100,
                                                           d["WPNAV_SPEED_DN"] / 100)
    assert (r.land_m_s, r.land_slow_m) == (d["LAND_SPEED"] / 100, d["LAND_ALT_LOW"] / 100)
    assert r.accel_m_s2 == d["WPNAV_ACCEL"] / 100


def test_arduplane_rates_are_its_parameter_defaults():
    d = _defaults(ARDUPLANE)
    r = ARDUPLANE.rates
    assert (r.takeoff_m_s, r.climb_m_s, r.descent_m_s, r.land_m_s) == (
        d["TECS_CLMB_MAX"], d["TECS_CLMB_MAX"], d["TECS_SINK_MAX"], d["TECS_SINK_MIN"])
    assert (r.airspeed_m_s, r.loiter_radius_m, r.land_slow_m) == (
        d["AIRSPEED_CRUISE"], d["WP_LOITER_RAD"], d["LAND_FLARE_ALT"])
    assert ARDUPLANE.arming.land_disarm_s == d["LAND_DISARMDELAY"]
    assert "DISARM_DELAY" not in d and not ARDUPLANE.arming.ground_disarm


def _parm(name: str) -> dict[str, float]:
    """A SITL defaults file: ``$GCS_PLANNER_SITL``, else ``../shared/sitl`` beside the
    checkout (skipped when absent)."""
    folder = os.environ.get("GCS_PLANNER_SITL") or \
        Path(gcs_planner.__file__).resolve().parents[1].parent / "shared" / "sitl"
    path = Path(folder) / name
    if not path.is_file():
        pytest.skip(f"no {path}")
    values = {}
    for line in path.read_text().splitlines():
        fields = line.split("#", 1)[0].split()
        if len(fields) == 2:
            values[fields[0]] = float(fields[1])
    return values


def test_arduplane_table_has_the_sitl_defaults_file_values():
    """SITL boots with plane.parm over the firmware defaults: the table's values for the
    parameters in that file are the file's."""
    parm, d = _parm("plane.parm"), _defaults(ARDUPLANE)
    shared = set(parm) & set(d)
    assert {"AIRSPEED_CRUISE", "WP_LOITER_RAD", "WP_RADIUS", "AIRSPEED_MIN"} <= shared
    assert {k: d[k] for k in shared} == {k: parm[k] for k in shared}


def test_arducopter_table_has_the_sitl_defaults_file_values():
    parm, d = _parm("copter.parm"), _defaults(ARDUCOPTER)
    shared = set(parm) & set(d)
    assert "FENCE_RADIUS" in shared
    assert {k: d[k] for k in shared} == {k: parm[k] for k in shared}


@pytest.mark.parametrize("profile", ALL_PROFILES, ids=lambda p: p.label)
def test_the_simulator_settings_name_parameters_of_the_table(profile):
    """ParamSet checks its roles itself; a firmware with a disarm delay disarms on the
    ground, and the battery rule reads a parameter of its table."""
    p = profile.params
    assert (p.disarm_delay is not None) == profile.arming.ground_disarm
    rule = profile.arming.battery
    assert rule is None or rule.param in {q.name for q in p.table}
    with pytest.raises(ValueError, match="not in the table"):
        type(p)(p.table, disarm_delay="NO_SUCH_PARAM")
