"""The flight's modes come from the vehicle's profile for its firmware and airframe: an
ArduPlane is named, started and sent home in its own mode numbers, not ArduCopter's."""

from __future__ import annotations

from gcs_planner.link.connection import Vehicle
from gcs_planner.link.flight.modes import in_mission_mode, mode_name, mode_table, set_mode_command
from gcs_planner.link.mav import Message, Peer, mavlink
from gcs_planner.vehicles import ARDUPLANE, CopterMode, PlaneMode, Px4Auto, Px4Main, px4_custom_mode

PEER = Peer(1, 1)
COPTER = Vehicle(PEER, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, mavlink.MAV_TYPE_QUADROTOR)
PLANE = Vehicle(PEER, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, mavlink.MAV_TYPE_FIXED_WING)
ROVER = Vehicle(PEER, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, mavlink.MAV_TYPE_GROUND_ROVER)
PX4 = Vehicle(PEER, mavlink.MAV_AUTOPILOT_PX4, mavlink.MAV_TYPE_QUADROTOR)
GENERIC = Vehicle(PEER, mavlink.MAV_AUTOPILOT_GENERIC, mavlink.MAV_TYPE_QUADROTOR)


def _heartbeat(vehicle: Vehicle, custom_mode: int, *, auto: bool = False) -> Message:
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
        mavlink.MAV_MODE_FLAG_AUTO_ENABLED if auto else 0)
    return mavlink.MAVLink_heartbeat_message(vehicle.mav_type, vehicle.autopilot, base,
                                             custom_mode, mavlink.MAV_STATE_ACTIVE, 3)


def test_a_plane_is_named_started_and_sent_home_in_plane_modes():
    assert PLANE.profile is ARDUPLANE
    assert mode_table(PLANE)["RTL"] == PlaneMode.RTL and mode_table(COPTER)["RTL"] == 6
    assert mode_name(PLANE, _heartbeat(PLANE, 11)) == "RTL"
    assert mode_name(COPTER, _heartbeat(COPTER, 11)) == "DRIFT"
    assert in_mission_mode(PLANE, _heartbeat(PLANE, PlaneMode.AUTO))
    assert not in_mission_mode(PLANE, _heartbeat(PLANE, CopterMode.AUTO))
    assert PLANE.profile.alarm_mode("rtl") == PlaneMode.RTL
    assert COPTER.profile.alarm_mode("rtl") == CopterMode.RTL


def test_other_ardupilot_vehicles_keep_their_own_names():
    assert mode_table(ROVER)["HOLD"] == 4
    assert mode_name(ROVER, _heartbeat(ROVER, 4)) == "HOLD"
    assert mode_name(ROVER, _heartbeat(ROVER, 99)) == "mode 99"


def test_px4_and_generic_modes():
    mission = px4_custom_mode(Px4Main.AUTO, Px4Auto.MISSION)
    assert mode_table(PX4)["MISSION"] == mission
    assert mode_name(PX4, _heartbeat(PX4, mission)) == "AUTO.MISSION"
    assert in_mission_mode(PX4, _heartbeat(PX4, mission))
    assert set_mode_command(PX4.profile, mission) == (
        mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 4)
    assert mode_table(GENERIC) == {}
    assert mode_name(GENERIC, _heartbeat(GENERIC, 0, auto=True)) == "AUTO"
    assert mode_name(GENERIC, _heartbeat(GENERIC, 0)) == "not AUTO"
    assert in_mission_mode(GENERIC, _heartbeat(GENERIC, 0, auto=True))
    assert GENERIC.profile.alarm_mode("rtl") is None
