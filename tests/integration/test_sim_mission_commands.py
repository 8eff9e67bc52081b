"""The simulator accepts and stores mission commands as the firmware does (issue 27, point 3),
on a fake clock: the real upload and download machines against ``SimVehicle``. The values
read back are ArduCopter SITL's (May 2025 build), from ``tests/sitl/
test_sitl_mission_commands.py``, which checks every command against SITL itself."""

from __future__ import annotations

import dataclasses
import math

import pytest

from gcs_planner.link import DownloadMachine, Peer, UploadMachine
from gcs_planner.link.loopback import Loopback
from gcs_planner.link.mav import Codec, mavlink
from gcs_planner.link.sim import ARDUPILOT, PX4, MissionServer, SimConfig, SimVehicle
from gcs_planner.mission.items import MissionItem
from gcs_planner.testing.simulator import BOOTED
from gcs_planner.vehicles.mission_commands import ARDUPLANE_COMMANDS

VEHICLE = Peer(1, 1)
HOME = SimConfig().home
AUX_FUNCTION, PAYLOAD_PLACE, NAV_WAYPOINT, SPLINE = 218, 94, 16, 82
SET_MODE = 176  # MAV_CMD_DO_SET_MODE: a command, not a mission item, on ArduPilot


def _items(*body: MissionItem) -> tuple[MissionItem, ...]:
    home = MissionItem(seq=0, frame=0, command=NAV_WAYPOINT, x=HOME.lat_e7, y=HOME.lon_e7,
                       z=HOME.alt_amsl_m)
    return (home, *(dataclasses.replace(item, seq=seq) for seq, item in enumerate(body, 1)))


def _round_trip(vehicle: SimVehicle, items: tuple[MissionItem, ...]):
    lb = Loopback(vehicle)
    upload = lb.run(UploadMachine(items, VEHICLE))
    return upload, lb


def test_do_aux_function_is_accepted_and_stored_as_uint16_function_and_uint8_switch():
    vehicle = SimVehicle(SimConfig(profile=ARDUPILOT, **BOOTED))
    aux = MissionItem(seq=1, frame=2, command=AUX_FUNCTION, param1=300.75, param2=-2.25)
    upload, lb = _round_trip(vehicle, _items(aux))
    assert upload.result().acked
    got = lb.run(DownloadMachine(VEHICLE)).result().items
    assert len(got) == 2
    # SITL: function 300.75 -> 300 (uint16), switch position -2.25 -> 254 (uint8); frame 0
    assert (got[1].command, got[1].frame, got[1].param1, got[1].param2) == (218, 0, 300.0,
                                                                            254.0)


def test_nav_payload_place_keeps_its_descent_as_uint16_centimetres_and_its_location():
    vehicle = SimVehicle(SimConfig(profile=ARDUPILOT, **BOOTED))
    place = MissionItem(seq=1, frame=3, command=PAYLOAD_PLACE, param1=-7.0,
                        x=HOME.lat_e7 + 9_000, y=HOME.lon_e7, z=12.345)
    upload, lb = _round_trip(vehicle, _items(place))
    assert upload.result().acked
    back = lb.run(DownloadMachine(VEHICLE)).result().items[1]
    # SITL: -700 cm wraps to 64836 in uint16, read back * 0.01f
    assert back.param1 == pytest.approx(648.36, abs=1e-4) and back.param1 != 648.36
    assert (back.frame, back.x, back.y) == (3, HOME.lat_e7 + 9_000, HOME.lon_e7)
    # the upload rounds 12.345 up to 12.35 (wire_altitude); read back 1235 cm * 0.01f
    assert back.z == 12.34999942779541


def test_a_command_ardupilot_has_no_conversion_for_is_refused_as_unsupported():
    vehicle = SimVehicle(SimConfig(profile=ARDUPILOT, **BOOTED))
    waypoint = MissionItem(seq=1, frame=3, command=NAV_WAYPOINT, x=HOME.lat_e7,
                           y=HOME.lon_e7, z=20.0)
    set_mode = MissionItem(seq=2, frame=2, command=SET_MODE, param1=1.0, param2=4.0)
    lb = Loopback(vehicle)
    machine = lb.run(UploadMachine(_items(waypoint, set_mode), VEHICLE))
    acks = [m for m in lb.sent_by_vehicle if m.get_type() == "MISSION_ACK"]
    assert [a.type for a in acks] == [mavlink.MAV_MISSION_UNSUPPORTED]
    assert machine.done and machine.error is not None
    # ArduPilot wrote the items before the refused one as they arrived
    assert [i.command for i in vehicle.server.mission] == [NAV_WAYPOINT, NAV_WAYPOINT]


def _server(table=None, profile=ARDUPILOT) -> MissionServer:
    return MissionServer(profile, VEHICLE, commands=table)


def _ack_for(server: MissionServer, *raw: tuple) -> list[int]:
    """Upload home + ``raw`` MISSION_ITEM_INT fields (frame, command, p1-p4, x, y, z) and
    return the MISSION_ACK types the server sent."""
    gcs, vehicle = Codec(Peer(255, 190)), Codec(VEHICLE)
    out: list = []

    def send(msg) -> None:  # packed and parsed, so it carries the GCS's ids
        for parsed in vehicle.parse(gcs.pack(msg)):
            out.extend(server.on_message(parsed, 0.0))

    send(mavlink.MAVLink_mission_count_message(1, 1, len(raw) + 1, 0))
    rows = [(0, NAV_WAYPOINT, 0, 0, 0, 0, HOME.lat_e7, HOME.lon_e7, 10.0), *raw]
    for seq, (frame, command, p1, p2, p3, p4, x, y, z) in enumerate(rows):
        if any(m.get_type() == "MISSION_ACK" for m in out):
            break
        send(mavlink.MAVLink_mission_item_int_message(1, 1, seq, frame, command, 0, 1, p1, p2,
                                                      p3, p4, x, y, z, 0))
    return [m.type for m in out if m.get_type() == "MISSION_ACK"]


def test_arduplane_refuses_a_spline_waypoint_which_arducopter_stores():
    spline = (3, SPLINE, 0, 0, 0, 0, HOME.lat_e7, HOME.lon_e7, 20.0)
    assert _ack_for(_server(), spline) == [mavlink.MAV_MISSION_ACCEPTED]
    assert _ack_for(_server(ARDUPLANE_COMMANDS), spline) == [mavlink.MAV_MISSION_UNSUPPORTED]


def test_ardupilot_ignores_the_frame_of_a_command_without_a_location():
    # SITL: DO_AUX_FUNCTION in MAV_FRAME_LOCAL_NED (1) is stored; NAV_WAYPOINT there is not
    aux = (1, AUX_FUNCTION, 5, 2, 0, 0, 0, 0, 0.0)
    waypoint = (1, NAV_WAYPOINT, 0, 0, 0, 0, HOME.lat_e7, HOME.lon_e7, 20.0)
    server = _server()
    assert _ack_for(server, aux) == [mavlink.MAV_MISSION_ACCEPTED]
    assert (server.mission[1].frame, server.mission[1].param1) == (0, 5.0)
    assert _ack_for(_server(), waypoint) == [mavlink.MAV_MISSION_UNSUPPORTED_FRAME]


def test_an_unsupported_command_with_a_nan_param1_is_invalid_param1_as_on_sitl():
    assert _ack_for(_server(), (2, SET_MODE, math.nan, 0, 0, 0, 0, 0, 0.0)) == [
        mavlink.MAV_MISSION_INVALID_PARAM1]


def test_px4_takes_a_waypoint_only_in_a_global_frame_and_a_jump_only_in_frame_mission():
    waypoint = (3, NAV_WAYPOINT, 0, 2, 0, 0, HOME.lat_e7, HOME.lon_e7, 20.0)
    assert _ack_for(_server(profile=PX4), waypoint) == [mavlink.MAV_MISSION_ACCEPTED]
    assert _ack_for(_server(profile=PX4), (2, NAV_WAYPOINT, 0, 0, 0, 0, 0, 0, 20.0)) == [
        mavlink.MAV_MISSION_UNSUPPORTED]
    assert _ack_for(_server(profile=PX4), (3, 177, 1, 1, 0, 0, HOME.lat_e7, HOME.lon_e7,
                                           0.0)) == [mavlink.MAV_MISSION_UNSUPPORTED]
    assert _ack_for(_server(profile=PX4), (10, NAV_WAYPOINT, 0, 0, 0, 0, HOME.lat_e7,
                                           HOME.lon_e7, 20.0)) == [
        mavlink.MAV_MISSION_UNSUPPORTED_FRAME]
