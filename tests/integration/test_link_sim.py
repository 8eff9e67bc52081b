"""SimVehicle behaviour per profile, driven directly on a fake clock."""

from __future__ import annotations

import math

import numpy as np

from gcs_planner.link import Peer, UploadMachine
from gcs_planner.link.loopback import Loopback
from gcs_planner.link.mav import GCS, Codec, item_to_msg, mavlink, msg_to_item
from gcs_planner.link.sim import ARDUPILOT, PX4, SimConfig, SimVehicle
from gcs_planner.mission import Firmware, to_vehicle_items
from gcs_planner.mission.items import MissionItem
from gcs_planner.testing import BOOTED
from gcs_planner.testing import sample_waypoints as waypoints
from gcs_planner.vehicles import wire_altitude

VEHICLE = Peer(1, 1)


def _feed(vehicle: SimVehicle, msg, now: float = 0.0):
    codec = Codec(GCS)
    return [out for m in codec.parse(codec.pack(msg)) for out in vehicle.on_message(m, now)]


def test_ardupilot_nacks_out_of_order_items_and_px4_ignores_them():
    for profile, expected in ((ARDUPILOT, [13]), (PX4, [])):
        vehicle = SimVehicle(SimConfig(profile=profile, **BOOTED))
        _feed(vehicle, mavlink.MAVLink_mission_count_message(1, 1, 3, 0))
        item = MissionItem(seq=2, frame=0, command=16, x=1, y=1, z=10.0)
        out = _feed(vehicle, item_to_msg(item, VEHICLE))
        assert [m.type for m in out if m.get_type() == "MISSION_ACK"] == expected


def test_profiles_request_with_their_own_message_and_re_request_on_their_timer():
    for profile, kind in ((ARDUPILOT, "MISSION_REQUEST"), (PX4, "MISSION_REQUEST_INT")):
        vehicle = SimVehicle(SimConfig(profile=profile, **BOOTED))
        out = _feed(vehicle, mavlink.MAVLink_mission_count_message(1, 1, 3, 0))
        assert [m.get_type() for m in out] == [kind]
        again = [m for m in vehicle.on_tick(profile.rerequest_s + 0.001)
                 if m.get_type() == kind]
        assert again and again[0].seq == 0


def test_nan_where_not_allowed_is_invalid_param():
    vehicle = SimVehicle(SimConfig(profile=ARDUPILOT, **BOOTED))
    _feed(vehicle, mavlink.MAVLink_mission_count_message(1, 1, 1, 0))
    bad = mavlink.MAVLink_mission_item_int_message(1, 1, 0, 0, 16, 0, 1, math.nan, 0, 0, 0,
                                                   1, 1, 10.0, 0)
    out = _feed(vehicle, bad)
    assert [m.type for m in out] == [6]  # INVALID_PARAM1


def test_ardupilot_refuses_auto_without_takeoff_and_clear_while_flying():
    vehicle = SimVehicle(SimConfig(profile=ARDUPILOT, **BOOTED))
    lb = Loopback(vehicle)
    lb.run(UploadMachine(to_vehicle_items(waypoints(3)), VEHICLE))
    _feed(vehicle, mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0))
    out = _feed(vehicle, mavlink.MAVLink_command_long_message(1, 1, 176, 0, 1, 3, 0, 0, 0, 0, 0))
    assert any(m.get_type() == "STATUSTEXT" and "Takeoff" in m.text for m in out)
    assert not vehicle.flying


def test_home_position_is_sent_on_request():
    vehicle = SimVehicle(SimConfig(profile=PX4, **BOOTED))
    out = _feed(vehicle, mavlink.MAVLink_command_long_message(1, 1, 512, 0, 242, 0, 0, 0, 0,
                                                              0, 0))
    home = [m for m in out if m.get_type() == "HOME_POSITION"]
    assert home and home[0].latitude == vehicle.config.home.lat_e7


def test_mission_current_reports_total_without_the_home_item():
    vehicle = SimVehicle(SimConfig(profile=ARDUPILOT, **BOOTED))
    Loopback(vehicle).run(UploadMachine(to_vehicle_items(waypoints(4)), VEHICLE))
    status = [m for m in vehicle.on_tick(5.0) if m.get_type() == "MISSION_CURRENT"]
    assert status and status[0].total == 4 and status[0].seq == 1
    px4 = SimVehicle(SimConfig(profile=PX4, **BOOTED))
    empty = [m for m in px4.on_tick(5.0) if m.get_type() == "MISSION_CURRENT"]
    assert empty[0].total == 65535 and empty[0].mission_state == 1
    assert Firmware.PX4 is px4.profile.firmware


def test_wire_altitude_never_lets_the_vehicle_store_less_than_planned():
    # Every whole-centimetre altitude from -500 m to 9000 m: the float32 sent is >= the
    # altitude (PX4 keeps it), and ArduPilot's (int32)(z * 100.0f) gives at least its
    # centimetres; nearest-float32 alone loses a centimetre for 1 value in 18.
    k = np.arange(-50_000, 900_000, 7)
    z = k / 100.0
    sent = np.array([wire_altitude(v) for v in z], dtype=np.float32)
    assert np.all(sent.astype(np.float64) >= z)
    ulp = np.spacing(np.abs(z).astype(np.float32)).astype(np.float64)
    assert np.all(sent.astype(np.float64) - z <= ulp)  # one float32 step at most
    stored = np.trunc(sent * np.float32(100.0)).astype(np.int64)
    assert np.all(stored >= k)
    nearest = np.trunc(z.astype(np.float32) * np.float32(100.0)).astype(np.int64)
    assert (nearest < k).mean() > 0.03  # what plain float32 would have done
    # a value read back (already the float32 sent) goes out unchanged: no creeping up
    again = np.array([wire_altitude(float(v)) for v in sent], dtype=np.float32)
    np.testing.assert_array_equal(again, sent)


def test_positional_altitudes_go_out_rounded_up_other_param7_as_is():
    wp = MissionItem(seq=1, frame=0, command=16, x=461000000, y=-299000000, z=1079.59)
    msg = item_to_msg(wp, VEHICLE)
    assert msg.z >= 1079.59 and np.float32(msg.z) == msg.z
    assert int(np.float32(msg.z) * np.float32(100.0)) == 107959
    speed = MissionItem(seq=2, frame=2, command=178, param1=1.0, param2=10.0, z=0.3)
    assert item_to_msg(speed, VEHICLE).z == 0.3


def test_ardupilot_sim_stores_truncated_centimetres_as_the_real_firmware_does():
    # SITL (ArduCopter) stored 1079.5895157572866 sent as the nearest float32 as 1079.58: the
    # sim must too, so a GCS that sends plain float32 fails its verify here as on a vehicle.
    vehicle = SimVehicle(SimConfig(profile=ARDUPILOT, **BOOTED))
    raw = mavlink.MAVLink_mission_item_int_message(
        1, 1, 1, 0, 16, 0, 1, 0, 2.0, 0, 0, 461000000, -299000000, 1079.5895157572866, 0)
    stored = vehicle.server._as_stored(msg_to_item(raw))
    assert stored.z == 1079.5799560546875  # whole cm x 0.01 in float32, as SITL reads it
    rounded_up = msg_to_item(item_to_msg(MissionItem(seq=1, frame=0, command=16, x=461000000,
                                                     y=-299000000, z=1079.5895157572866),
                                         VEHICLE))
    assert vehicle.server._as_stored(rounded_up).z == 1079.5899658203125


def _count(n: int):
    return mavlink.MAVLink_mission_count_message(1, 1, n, 0)


def _acks(out, to: Peer | None = None):
    return [(m.type, Peer(m.target_system, m.target_component)) for m in out
            if m.get_type() == "MISSION_ACK" and (to is None or m.target_system == to.system)]


def test_a_second_uploader_is_refused_with_each_firmwares_answer():
    other = Peer(254, 190)
    for profile in (ARDUPILOT, PX4):
        vehicle = SimVehicle(SimConfig(profile=profile, **BOOTED))
        _feed(vehicle, _count(3))
        _feed(vehicle, item_to_msg(MissionItem(seq=0, frame=0, command=16, x=1, y=1, z=10.0),
                                   VEHICLE))
        codec = Codec(other)
        out = [o for m in codec.parse(codec.pack(_count(5))) for o in vehicle.on_message(m, 0.0)]
        if profile is ARDUPILOT:  # MissionItemProtocol::handle_mission_count: DENIED to it
            assert _acks(out) == [(14, other)]
        else:  # mavlink_mission.cpp: ERROR "busy", addressed to the transfer's partner
            assert _acks(out) == [(1, GCS)]
        assert vehicle.server.state.value == "receiving" and vehicle.server.partner == GCS
        rest = [MissionItem(seq=s, frame=0, command=16, x=1, y=1, z=10.0) for s in (1, 2)]
        for item in rest:
            out = _feed(vehicle, item_to_msg(item, VEHICLE))
        assert _acks(out) == [(0, GCS)] and len(vehicle.mission) == 3


def test_the_gcs_cancel_ends_an_upload_ardupilot_keeping_what_it_stored():
    old = [MissionItem(seq=s, frame=0, command=16, x=5, y=5, z=50.0) for s in range(5)]
    for profile, kept in ((ARDUPILOT, 3), (PX4, 0)):
        vehicle = SimVehicle(SimConfig(profile=profile, **BOOTED))
        vehicle.server.mission = list(old)
        _feed(vehicle, _count(5))
        for s in range(3):
            _feed(vehicle, item_to_msg(MissionItem(seq=s, frame=0, command=16, x=1, y=1,
                                                   z=10.0), VEHICLE))
        _feed(vehicle, mavlink.MAVLink_mission_ack_message(1, 1, 15, 0))  # CANCELLED
        assert vehicle.server.state.value == "idle"
        assert not [m for m in vehicle.on_tick(profile.rerequest_s + 1.0)
                    if m.get_type().startswith("MISSION_REQUEST")]  # no more requests
        stored = vehicle.mission[1:]  # ArduPilot writes its own home into seq 0
        assert [i.x for i in stored] == ([1] * kept + [5] * (5 - kept))[1:]
