"""Flight modes in vehicles/: the numbers are the firmware's own (checked against its source
and against pymavlink's tables, which ground stations use), names and params round-trip."""

from __future__ import annotations

import pytest

from gcs_planner.link.mav import mavlink, mavutil
from gcs_planner.vehicles import ARDUCOPTER, ARDUPLANE, GENERIC, PX4
from gcs_planner.vehicles import modes as m
from gcs_planner.vehicles.ardupilot_modes import (
    COPTER_MODE_NAMES,
    PLANE_MODE_NAMES,
    CopterMode,
    PlaneMode,
    ardupilot_mode_names,
)
from gcs_planner.vehicles.modes import Px4Auto, Px4Main, Role, px4_custom_mode, px4_mode
from gcs_planner.vehicles.px4 import PX4_MODE_NAMES

# ArduCopter/mode.h, enum class Mode::Number (ArduPilot/ardupilot, commit 0063905772)
ARDUCOPTER_SOURCE = {
    "STABILIZE": 0, "ACRO": 1, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6,
    "CIRCLE": 7, "LAND": 9, "DRIFT": 11, "SPORT": 13, "FLIP": 14, "AUTOTUNE": 15,
    "POSHOLD": 16, "BRAKE": 17, "THROW": 18, "AVOID_ADSB": 19, "GUIDED_NOGPS": 20,
    "SMART_RTL": 21, "FLOWHOLD": 22, "FOLLOW": 23, "ZIGZAG": 24, "SYSTEMID": 25,
    "AUTOROTATE": 26, "AUTO_RTL": 27, "TURTLE": 28}
# ArduPlane/mode.h, enum Mode::Number (commit 00bc48841c; AUTOLAND 26 is newer, as in
# pymavlink's mode_mapping_apm and the May 2025 SITL build)
ARDUPLANE_SOURCE = {
    "MANUAL": 0, "CIRCLE": 1, "STABILIZE": 2, "TRAINING": 3, "ACRO": 4, "FLY_BY_WIRE_A": 5,
    "FLY_BY_WIRE_B": 6, "CRUISE": 7, "AUTOTUNE": 8, "AUTO": 10, "RTL": 11, "LOITER": 12,
    "TAKEOFF": 13, "AVOID_ADSB": 14, "GUIDED": 15, "INITIALISING": 16, "QSTABILIZE": 17,
    "QHOVER": 18, "QLOITER": 19, "QLAND": 20, "QRTL": 21, "QAUTOTUNE": 22, "QACRO": 23,
    "THERMAL": 24, "LOITER_ALT_QLAND": 25}
# src/modules/commander/px4_custom_mode.h (PX4/PX4-Autopilot): PX4_CUSTOM_MAIN_MODE_* from
# MANUAL = 1 (SIMPLE 9 is reserved), PX4_CUSTOM_SUB_MODE_AUTO_* from READY = 1
PX4_MAIN_SOURCE = {"MANUAL": 1, "ALTCTL": 2, "POSCTL": 3, "AUTO": 4, "ACRO": 5, "OFFBOARD": 6,
                   "STABILIZED": 7, "RATTITUDE": 8, "TERMINATION": 10}
PX4_AUTO_SOURCE = {"READY": 1, "TAKEOFF": 2, "LOITER": 3, "MISSION": 4, "RTL": 5, "LAND": 6,
                   "RTGS": 7, "FOLLOW_TARGET": 8, "PRECLAND": 9, "VTOL_TAKEOFF": 10}


def test_mode_numbers_are_the_firmware_sources():
    assert {c.name: c.value for c in CopterMode} == ARDUCOPTER_SOURCE
    plane = {c.name: c.value for c in PlaneMode}
    assert plane.pop("AUTOLAND") == 26 and plane == ARDUPLANE_SOURCE
    assert {c.name: c.value for c in Px4Main} == PX4_MAIN_SOURCE
    assert {c.name: c.value for c in Px4Auto} == PX4_AUTO_SOURCE


def test_mode_names_are_pymavlinks_tables_for_every_mav_type():
    """The same NAME -> custom_mode a ground station gets from mavutil (``mode_table``)."""
    for mav_type in range(0, 45):
        mapping = mavutil.mode_mapping_byname(mav_type) or \
            mavutil.mode_mapping_byname(mavlink.MAV_TYPE_QUADROTOR)
        assert dict(ardupilot_mode_names(mav_type)) == dict(mapping), mav_type
    assert PX4_MODE_NAMES == {name: px4_custom_mode(main, sub)
                              for name, (_, main, sub) in mavutil.px4_map.items()}


def test_the_source_enums_agree_with_the_ground_station_names():
    assert all(COPTER_MODE_NAMES[c.name] == c for c in CopterMode)
    short = {"FLY_BY_WIRE_A": "FBWA", "FLY_BY_WIRE_B": "FBWB",
             "LOITER_ALT_QLAND": "LOITERALTQLAND"}
    assert all(PLANE_MODE_NAMES[short.get(c.name, c.name)] == c for c in PlaneMode)


def test_mode_flags_are_the_mavlink_bits():
    for name in ("CUSTOM_MODE_ENABLED", "AUTO_ENABLED", "GUIDED_ENABLED", "STABILIZE_ENABLED",
                 "MANUAL_INPUT_ENABLED", "SAFETY_ARMED"):
        assert getattr(m, name) == getattr(mavlink, "MAV_MODE_FLAG_" + name)


@pytest.mark.parametrize(("main", "sub"), [(1, 0), (3, 0), (4, 4), (4, 5), (255, 255)])
def test_px4_custom_mode_round_trips(main, sub):
    assert px4_mode(px4_custom_mode(main, sub)) == (main, sub)
    assert px4_mode(px4_custom_mode(main, sub) | 0x1234) == (main, sub)  # reserved bits


def test_mode_names_as_each_firmware_says_them():
    assert ARDUCOPTER.mode_name(3) == "AUTO" and ARDUCOPTER.mode_name(7) == "CIRCLE"
    assert ARDUCOPTER.mode_name(99) == "mode 99"
    assert ARDUPLANE.mode_name(11) == "RTL" and ARDUPLANE.mode_name(5) == "FBWA"
    assert PX4.mode_name(px4_custom_mode(4, 4)) == "AUTO.MISSION"
    assert PX4.mode_name(px4_custom_mode(3)) == "POSCTL"
    assert PX4.mode_name(px4_custom_mode(99)) == "main 99"
    assert GENERIC.mode_name(0) is None


def test_do_set_mode_params_and_back():
    assert ARDUCOPTER.mode_params(CopterMode.LOITER) == (5, 0)
    assert PX4.mode_params(px4_custom_mode(4, 5)) == (4, 5)
    custom = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert ARDUCOPTER.modes.from_command(custom, 6, 0) == 6
    assert ARDUCOPTER.modes.from_command(0, 6, 0) is None  # no custom mode: DENIED
    assert PX4.modes.from_command(custom, 4, 0) == px4_custom_mode(4, 4)  # AUTO: MISSION
    assert PX4.modes.from_command(mavlink.MAV_MODE_FLAG_AUTO_ENABLED, 0, 0) == \
        px4_custom_mode(4, 4)
    assert PX4.modes.from_command(custom, -1, 0) is None
    assert not GENERIC.modes.settable


def test_ardupilot_names_follow_the_heartbeats_vehicle_type():
    """A rover on the ArduCopter profile is named as Rover; other tables ignore the type."""
    assert ARDUCOPTER.modes.names_for(mavlink.MAV_TYPE_GROUND_ROVER) is ardupilot_mode_names(
        mavlink.MAV_TYPE_GROUND_ROVER)
    assert ARDUCOPTER.mode_name(4, mavlink.MAV_TYPE_GROUND_ROVER) == "HOLD"
    assert ARDUCOPTER.mode_name(4) == "GUIDED" and ARDUPLANE.mode_name(11) == "RTL"
    assert ARDUPLANE.modes.names_for(mavlink.MAV_TYPE_FIXED_WING) is PLANE_MODE_NAMES
    assert PX4.modes.names_for(mavlink.MAV_TYPE_FIXED_WING) is PX4_MODE_NAMES
    assert GENERIC.modes.names_for(mavlink.MAV_TYPE_QUADROTOR) == {}


def test_alarm_modes_per_firmware_and_airframe():
    """ArduCopter RTL/LOITER, ArduPlane its own RTL/LOITER, PX4 Return/Hold, generic none."""
    assert (ARDUCOPTER.alarm_mode("rtl"), ARDUCOPTER.alarm_mode("loiter")) == (6, 5)
    assert (PX4.alarm_mode("rtl"), PX4.alarm_mode("loiter")) == (px4_custom_mode(4, 5),
                                                                 px4_custom_mode(4, 3))
    assert (ARDUPLANE.alarm_mode("rtl"), ARDUPLANE.alarm_mode("loiter")) == (11, 12)
    assert ARDUCOPTER.alarm_mode("none") is None and GENERIC.alarm_mode("rtl") is None


def test_each_table_flies_its_mission_mode_and_starts_in_a_flown_mode():
    for profile in (ARDUCOPTER, ARDUPLANE, PX4):
        modes = profile.modes
        assert modes.mode(modes.initial) is not None
        assert modes.mode(modes.mission).role is Role.MISSION
        assert modes.mode(modes.rtl).role is Role.RETURN
        assert profile.start.auto_mode == modes.mission
        assert all(modes.name_of(n) is not None for n in modes.flown)


def test_heartbeat_flags_as_sitl_reports_them():
    """base_mode besides CUSTOM_MODE_ENABLED, disarmed: ArduCopter SITL 81 in STABILIZE,
    89 in GUIDED; ArduPlane SITL 81 in MANUAL and FBWA, 89 in AUTO, RTL, LOITER, GUIDED."""
    custom = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert custom | ARDUCOPTER.modes.base_flags(CopterMode.STABILIZE) == 81
    assert custom | ARDUCOPTER.modes.base_flags(CopterMode.GUIDED) == 89
    for mode, flags in ((0, 81), (5, 81), (10, 89), (11, 89), (12, 89), (15, 89)):
        assert custom | ARDUPLANE.modes.base_flags(mode) == flags, mode
    auto = mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    assert PX4.modes.base_flags(px4_custom_mode(4, 4)) & auto


def test_which_modes_arm_and_need_a_position():
    copter = ARDUCOPTER.modes
    assert [c.name for c in CopterMode if copter.mode(c) and not copter.mode(c).armable] == \
        ["AUTO", "RTL", "LAND"]
    assert not copter.mode(CopterMode.STABILIZE).needs_position
    assert ARDUPLANE.modes.mode(PlaneMode.AUTO).armable  # it takes off at once
    assert not ARDUPLANE.modes.mode(PlaneMode.RTL).armable  # "Arm: RTL mode not armable"
    px4 = PX4.modes
    assert [px4.mode(px4_custom_mode(main)).needs_position for main in (1, 2, 3)] == \
        [False, False, True]
