"""The firmware command tables (``vehicles.mission_commands``): what is accepted and the
stored form of each field. Expected values are ArduCopter/ArduPlane SITL's read-backs (May
2025 build; ``tests/sitl/test_sitl_mission_commands.py`` compares every command)."""

from __future__ import annotations

import math

import pytest

from gcs_planner.link.mav import mavlink
from gcs_planner.mavlink_ids import Firmware
from gcs_planner.vehicles.ardupilot import ARDUPILOT_PROTOCOL
from gcs_planner.vehicles.mission_commands import (
    ARDUCOPTER_COMMANDS,
    ARDUPLANE_COMMANDS,
    PX4_COMMANDS,
    RULES,
    ardupilot_altitude,
    command_table,
    stored_param,
    stored_xy,
    stored_z,
)
from gcs_planner.vehicles.px4 import PX4_PROTOCOL

AUX, PAYLOAD, WAYPOINT, SPLINE, LOITER_TURNS, SET_MODE = 218, 94, 16, 82, 18, 176
LAT, LON = 460_612_345, -299_387_654


def _params(command: int, params, table=ARDUCOPTER_COMMANDS, frame: int = 0):
    form = table.form(command, frame)
    assert form is not None
    return tuple(stored_param(form, i, params) for i in range(1, 5))


def test_do_aux_function_and_payload_place_are_accepted_by_both_ardupilot_airframes():
    for table in (ARDUCOPTER_COMMANDS, ARDUPLANE_COMMANDS):
        assert {AUX, PAYLOAD} <= table.commands
    assert {AUX, PAYLOAD} <= ARDUPILOT_PROTOCOL.commands


def test_do_aux_function_keeps_a_uint16_function_and_a_uint8_switch_position():
    assert _params(AUX, (1.5, 2.5, 3.5, 4.5)) == (1.0, 2.0, 0.0, 0.0)
    assert _params(AUX, (300.75, -2.25, 70000.5, -1.0)) == (300.0, 254.0, 0.0, 0.0)
    assert _params(AUX, (-7.0, 65537.0, -300.0, 255.0)) == (65529.0, 1.0, 0.0, 0.0)


def test_payload_place_keeps_its_descent_as_uint16_centimetres_and_a_location():
    form = ARDUCOPTER_COMMANDS.form(PAYLOAD, 3)
    assert form is not None and form.location
    assert _params(PAYLOAD, (300.75, 0, 0, 0))[0] == 300.75
    assert _params(PAYLOAD, (-7.0, 0, 0, 0))[0] == 648.3599853515625  # 64836 cm * 0.01f


def test_commands_without_a_conversion_are_not_in_the_ardupilot_tables():
    assert ARDUCOPTER_COMMANDS.form(SET_MODE, 2) is None  # DO_SET_MODE: COMMAND_LONG only
    assert ARDUCOPTER_COMMANDS.form(400, 2) is None  # COMPONENT_ARM_DISARM
    assert len(ARDUCOPTER_COMMANDS.commands) == 64  # SITL stored 64 of pymavlink's 218
    assert ARDUPLANE_COMMANDS.commands == ARDUCOPTER_COMMANDS.commands - {SPLINE}


def test_the_waypoint_keeps_copter_delay_or_plane_radius_and_pass_by_bytes():
    assert _params(WAYPOINT, (300.75, -2.25, 70000.5, -1.0)) == (300.0, 0.0, 0.0, 0.0)
    assert _params(WAYPOINT, (1.5, 2.5, 3.5, 4.5), ARDUPLANE_COMMANDS) == (0.0, 2.0, 3.0, 0.0)
    # uint16 then MIN(255): -2.25 -> 65534 -> 255
    assert _params(WAYPOINT, (0, -2.25, 70000.5, 0), ARDUPLANE_COMMANDS)[1:3] == (255.0, 255.0)


def test_loiter_turns_packs_turns_and_radius_into_one_uint16():
    assert _params(LOITER_TURNS, (1.5, 2.5, 3.5, 4.5)) == (1.0, 0.0, 3.0, 1.0)
    assert _params(LOITER_TURNS, (300.75, -2.25, 70000.5, -1.0)) == (255.0, 0.0, 2550.0, 0.0)
    # -7 turns fill the high byte too: the radius reads back 255 x 10, counter-clockwise
    assert _params(LOITER_TURNS, (-7.0, 65537.0, -300.0, 255.0)) == (249.0, 0.0, -2550.0, 1.0)


def test_integer_slots_truncate_and_wrap_as_c_does_on_x86_64():
    assert [RULES["i8"](v) for v in (2.5, -2.25, 65537.0, 170.0, 200.0)] == [
        2.0, -2.0, 1.0, -86.0, -56.0]  # NAV_DELAY hour/min/sec
    assert [RULES["u8"](v) for v in (300.75, -7.0, math.nan)] == [44.0, 249.0, 0.0]
    assert RULES["u16"](70000.5) == 4464.0 and RULES["i16"](-300.0) == -300.0
    assert RULES["f16"](1.0007) == 1.0009765625 and RULES["f16"](70000.5) == math.inf


def test_x_and_y_without_a_location_keep_their_low_bits():
    digicam = ARDUCOPTER_COMMANDS.form(202, 2)
    script = ARDUCOPTER_COMMANDS.form(42702, 2)
    waypoint = ARDUCOPTER_COMMANDS.form(WAYPOINT, 3)
    mount = ARDUCOPTER_COMMANDS.form(205, 2)
    assert None not in (digicam, script, waypoint, mount)
    assert stored_xy(digicam, LAT, LON) == (249, 250)
    assert stored_xy(script, LAT, LON) == (25337, -19206)  # int16
    assert stored_xy(waypoint, LAT, LON) == (LAT, LON)
    assert stored_z(digicam, 12.345) == pytest.approx(12.345, abs=1e-6)
    assert stored_z(mount, 9.0) == 2.0  # DO_MOUNT_CONTROL reads back its mount mode


def test_ardupilot_reads_an_altitude_back_as_whole_centimetres_times_0_01f():
    assert ardupilot_altitude(1234.5671) == 1234.5599365234375
    assert ardupilot_altitude(12.345) == 12.34000015258789
    assert ardupilot_altitude(-5.5) == -5.5


def test_px4_takes_positional_commands_in_global_frames_and_others_in_frame_mission():
    assert PX4_COMMANDS.form(WAYPOINT, 3) is not None
    assert PX4_COMMANDS.form(WAYPOINT, 2) is None
    assert PX4_COMMANDS.form(177, 2) is not None and PX4_COMMANDS.form(177, 0) is None
    assert PX4_COMMANDS.form(LOITER_TURNS, 0) is None  # not in parse_mavlink_mission_item
    assert PX4_PROTOCOL.commands == PX4_COMMANDS.commands


def test_px4_keeps_the_waypoint_yaw_as_radians_wrapped_to_a_turn():
    got = _params(WAYPOINT, (2.0, 3.0, 9.0, -90.0), PX4_COMMANDS, frame=3)
    assert got[:3] == (2.0, 3.0, 0.0)
    assert got[3] == pytest.approx(270.0, abs=1e-4)
    assert math.isnan(_params(WAYPOINT, (0, 0, 0, math.nan), PX4_COMMANDS, frame=3)[3])


def test_each_firmware_has_its_table_and_the_generic_profile_none():
    assert command_table(Firmware.ARDUPILOT) is ARDUCOPTER_COMMANDS
    assert command_table(Firmware.ARDUPILOT, plane=True) is ARDUPLANE_COMMANDS
    assert command_table(Firmware.PX4) is PX4_COMMANDS
    assert command_table(Firmware.GENERIC) is None


def test_every_table_command_is_a_mav_cmd_pymavlink_names():
    for table in (ARDUCOPTER_COMMANDS, PX4_COMMANDS):
        unknown = sorted(c for c in table.commands if c not in mavlink.enums["MAV_CMD"])
        assert unknown == []
