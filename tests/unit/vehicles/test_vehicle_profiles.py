"""One FirmwareProfile per firmware and airframe: the lookup, and the rules the ground station
builds wire lists by (home row, frames, stored altitude, start sequence)."""

from __future__ import annotations

import math

import pytest

from gcs_planner.mission import Firmware
from gcs_planner.mission.commands import FRAME_GLOBAL, FRAME_MISSION, FRAME_RELATIVE, FRAME_TERRAIN
from gcs_planner.vehicles import (
    ALL_PROFILES,
    ARDUCOPTER,
    ARDUPLANE,
    GENERIC,
    PROFILES,
    PX4,
    Airframe,
    CopterMode,
    PlaneMode,
    airframe_class,
    airframe_of,
    profile_for,
    px4_custom_mode,
    stored_altitude,
)
from gcs_planner.vehicles.conduct import MissionStart


@pytest.mark.parametrize(("firmware", "airframe", "expected"), [
    (Firmware.ARDUPILOT, None, ARDUCOPTER), ("ardupilot", "copter", ARDUCOPTER),
    (Firmware.ARDUPILOT, "plane", ARDUPLANE), (3, 1, ARDUPLANE),  # MAV_TYPE_FIXED_WING
    (Firmware.ARDUPILOT, 20, ARDUPLANE),  # VTOL_QUADROTOR: a QuadPlane runs ArduPlane
    (Firmware.ARDUPILOT, 13, ARDUCOPTER), (Firmware.ARDUPILOT, 10, ARDUCOPTER),  # rover: none
    ("px4", None, PX4), (Firmware.PX4, Airframe.PLANE, PX4),  # only its multicopter
    ("generic", "plane", GENERIC), (8, None, GENERIC),  # MAV_AUTOPILOT_INVALID: generic
])
def test_profile_for_picks_the_firmware_then_the_airframe(firmware, airframe, expected):
    assert profile_for(firmware, airframe) is expected


def test_profile_for_names_the_choices_it_refuses():
    with pytest.raises(ValueError, match="expected ardupilot, px4 or generic"):
        profile_for("betaflight")
    with pytest.raises(ValueError, match="expected copter, plane or vtol"):
        profile_for("ardupilot", "blimp")


def test_profiles_by_firmware_are_their_multicopters():
    assert dict(PROFILES) == {Firmware.ARDUPILOT: ARDUCOPTER, Firmware.PX4: PX4,
                              Firmware.GENERIC: GENERIC}
    assert {(p.firmware, p.airframe) for p in ALL_PROFILES} == {
        (Firmware.ARDUPILOT, Airframe.COPTER), (Firmware.ARDUPILOT, Airframe.PLANE),
        (Firmware.PX4, Airframe.COPTER), (Firmware.GENERIC, Airframe.COPTER)}


def test_home_row_and_frames_as_each_firmware_stores_a_mission():
    for p in (ARDUCOPTER, ARDUPLANE):
        assert p.home_item and p.seq_offset == 1 and p.command_frame is None
        assert p.positional_frames == {FRAME_GLOBAL, FRAME_RELATIVE, FRAME_TERRAIN}
        assert not p.compare_autocontinue and not p.compare_command_frame
    for p in (PX4, GENERIC):
        assert not p.home_item and p.seq_offset == 0 and p.command_frame == FRAME_MISSION
        assert p.positional_frames == {FRAME_GLOBAL, FRAME_RELATIVE}
        assert p.compare_autocontinue and p.compare_command_frame


@pytest.mark.parametrize("z", [0.0, 1.01, 12.345, 99.999, 1417.37, -3.2])
def test_the_stored_altitude_rule(z):
    """ArduPilot keeps whole centimetres (never below what was asked: ``wire_altitude``),
    the others the float32 it was sent."""
    cm = stored_altitude(z, Firmware.ARDUPILOT)
    assert cm == ARDUPLANE.stored_altitude(z)
    assert math.isclose(cm * 100, round(cm * 100), abs_tol=1e-3)
    assert round(cm * 100) >= round(z * 100)
    assert abs(stored_altitude(z, Firmware.PX4) - z) < 1e-3 * max(1.0, abs(z))


def test_start_sequences():
    assert (ARDUCOPTER.start.arm_mode, ARDUCOPTER.start.auto_mode,
            ARDUCOPTER.start.mission_start) == (CopterMode.GUIDED, CopterMode.AUTO, True)
    assert (ARDUPLANE.start.arm_mode, ARDUPLANE.start.auto_mode,
            ARDUPLANE.start.mission_start) == (PlaneMode.MANUAL, PlaneMode.AUTO, True)
    assert (PX4.start.arm_mode, PX4.start.auto_mode, PX4.start.mission_start) == (
        None, px4_custom_mode(4, 4), False)
    assert (GENERIC.start.arm_mode, GENERIC.start.auto_mode) == (None, None)
    assert [p.mode_rules.mission_start for p in (ARDUCOPTER, ARDUPLANE, PX4, GENERIC)] == [
        MissionStart.AUTO, MissionStart.AUTO, MissionStart.MODE_AND_ARM,
        MissionStart.ARMED_FIRST]


def test_only_arducopter_waits_for_mission_start_and_needs_a_takeoff():
    assert ARDUCOPTER.mode_rules.auto_waits_for_start and ARDUCOPTER.mode_rules.auto_needs_takeoff
    assert not ARDUPLANE.mode_rules.auto_waits_for_start
    assert ARDUPLANE.mode_rules.mission_end_rtl and not ARDUCOPTER.mode_rules.mission_end_rtl


def test_takeoff_position_rule():
    assert ARDUCOPTER.takeoff_here and ARDUPLANE.takeoff_here
    assert not PX4.takeoff_here and not GENERIC.takeoff_here


@pytest.mark.parametrize(("mav_type", "kind"), [
    (2, "copter"), (13, "copter"), (4, "copter"), (1, "plane"), (20, "vtol"), (47, "vtol"),
    (10, "type 10")])
def test_airframe_classes(mav_type, kind):
    assert airframe_class(mav_type) == kind
    assert (airframe_of(mav_type) is None) == kind.startswith("type")


def test_kinematics_per_airframe():
    assert ARDUCOPTER.kinematics == PX4.kinematics == GENERIC.kinematics == "copter"
    assert ARDUPLANE.kinematics == "plane"
    assert ARDUPLANE.rates.airspeed_m_s is not None and ARDUCOPTER.rates.airspeed_m_s is None

