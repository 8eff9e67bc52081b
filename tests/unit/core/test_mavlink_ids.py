"""The MAVLink numbers vehicles/ and mission/ share are pymavlink's, and Firmware reads the
names and MAV_AUTOPILOT numbers a user or a HEARTBEAT gives."""

from __future__ import annotations

import pytest

from gcs_planner import mavlink_ids as ids
from gcs_planner.link.mav import mavlink


def test_frame_numbers_are_pymavlinks():
    for ours, theirs in (("GLOBAL", "GLOBAL"), ("MISSION", "MISSION"),
                         ("RELATIVE", "GLOBAL_RELATIVE_ALT"), ("TERRAIN", "GLOBAL_TERRAIN_ALT"),
                         ("GLOBAL_INT", "GLOBAL_INT"),
                         ("RELATIVE_INT", "GLOBAL_RELATIVE_ALT_INT"),
                         ("TERRAIN_INT", "GLOBAL_TERRAIN_ALT_INT")):
        assert getattr(ids, f"FRAME_{ours}") == getattr(mavlink, f"MAV_FRAME_{theirs}"), ours
    assert ids.GLOBAL_FRAMES == {ids.FRAME_GLOBAL, ids.FRAME_RELATIVE, ids.FRAME_TERRAIN}


def test_firmware_values_are_mav_autopilot_numbers():
    assert ids.Firmware.ARDUPILOT == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert ids.Firmware.PX4 == mavlink.MAV_AUTOPILOT_PX4
    assert ids.Firmware.GENERIC == mavlink.MAV_AUTOPILOT_GENERIC


def test_firmware_from_a_name_or_a_heartbeat():
    assert ids.Firmware.parse(" PX4 ") is ids.Firmware.PX4
    with pytest.raises(ValueError, match="unknown firmware 'apm'; expected ardupilot, px4 "
                       "or generic"):
        ids.Firmware.parse("apm")
    assert ids.Firmware.of_autopilot(3) is ids.Firmware.ARDUPILOT
    assert ids.Firmware.of_autopilot(mavlink.MAV_AUTOPILOT_INVALID) is ids.Firmware.GENERIC


def test_the_mission_model_uses_the_shared_firmware():
    from gcs_planner.mission import Firmware, commands

    assert Firmware is ids.Firmware and commands.GLOBAL_FRAMES is ids.GLOBAL_FRAMES
