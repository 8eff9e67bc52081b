"""The simulator behaves as the real firmware does (issue 11 item 4), on a fake clock.

ArduPilot facts were measured on ArduCopter SITL (../shared/sitl, May 2025 build): boot
NO_SPACE, "Arm: Need Position Estimate" (FAILED), no arming in AUTO, AUTO on the ground
waits for MISSION_START, DISARM_DELAY 10 s, no GLOBAL_POSITION_INT until asked, landed states
TAKEOFF -> IN_AIR -> LANDING -> ON_GROUND, no MISSION_ITEM_REACHED for the final LAND, and a
mission reset to item 1 on the disarm. PX4 facts are from its Commander source.
"""

from __future__ import annotations

import dataclasses

import pytest
from sim_messages import command_ack, of_type, run_ticks, send_to

from gcs_planner.link import DownloadMachine, Peer, UploadMachine
from gcs_planner.link.loopback import Loopback
from gcs_planner.link.mav import item_to_msg, mavlink
from gcs_planner.link.sim import ARDUPILOT, GENERIC, PX4, SimConfig, SimVehicle, vehicle_profile
from gcs_planner.link.sim.profiles import px4_custom_mode
from gcs_planner.mission import Firmware, Mission, to_vehicle_items
from gcs_planner.mission.items import MissionItem

VEHICLE = Peer(1, 1)
HOME = SimConfig().home
ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
ACCEPTED, TEMPORARILY_REJECTED, DENIED, FAILED = 0, 1, 2, 4
ON_GROUND, IN_AIR, TAKEOFF, LANDING = 1, 2, 3, 4
AUTO, GUIDED, LOITER = 3, 4, 5
PX4_MISSION = px4_custom_mode(4, 4)




def _command(vehicle: SimVehicle, now: float, command: int, *params: float):
    """COMMAND_LONG ``command``; (its COMMAND_ACK result, STATUSTEXTs, everything sent)."""
    result, out = command_ack(vehicle, now, command, *params)
    return result, _texts(out), out


def _texts(msgs) -> list[str]:
    return [m.text for m in msgs if m.get_type() == "STATUSTEXT"]





def _mission(firmware: Firmware = Firmware.ARDUPILOT) -> tuple[MissionItem, ...]:
    """Takeoff to 20 m, a waypoint 100 m north, land there (the wire list)."""
    north = HOME.lat_e7 + 9_000
    items = (MissionItem(seq=0, frame=3, command=22, z=20.0),
             MissionItem(seq=1, frame=3, command=16, x=north, y=HOME.lon_e7, z=20.0),
             MissionItem(seq=2, frame=3, command=21, x=north, y=HOME.lon_e7, z=0.0))
    return to_vehicle_items(Mission(items, HOME, firmware))


def _stored(items: tuple[MissionItem, ...]) -> tuple[MissionItem, ...]:
    return tuple(dataclasses.replace(item, current=0) for item in items)


def _ready(profile=ARDUPILOT, *, items=None, **config) -> tuple[SimVehicle, float]:
    """A vehicle powered on at 0 with ``items`` uploaded after its boot; (vehicle, now)."""
    config.setdefault("prearm_s", 0.5)
    vehicle = SimVehicle(SimConfig(profile=profile, **config))
    vehicle.on_tick(0.0)
    lb = Loopback(vehicle)
    lb.advance(max(vehicle.config.boot_s, vehicle.config.prearm_s) + 0.01)
    if items is None:
        items = _mission(profile.firmware)
    if items:
        assert lb.run(UploadMachine(items, VEHICLE)).result().acked
    return vehicle, lb.now


# --- ArduPilot ---------------------------------------------------------------------------
def test_ardupilot_boot_answers_no_space_then_accepts_the_upload():
    vehicle = SimVehicle(SimConfig(profile=ARDUPILOT))
    assert vehicle.config.boot_s == 0.3
    beat = of_type(vehicle.on_tick(0.0), "HEARTBEAT")
    assert beat[0].system_status == mavlink.MAV_STATE_BOOT
    out = send_to(vehicle, mavlink.MAVLink_mission_count_message(1, 1, 3, 0), 0.1)
    assert [m.type for m in of_type(out, "MISSION_ACK")] == [4]  # MAV_MISSION_NO_SPACE
    assert _texts(out) == ["Only 0 items are supported"]
    booted = vehicle.on_tick(0.31)  # booted: STANDBY at once, not a heartbeat later
    assert [m.system_status for m in of_type(booted, "HEARTBEAT")] == [mavlink.MAV_STATE_STANDBY]
    assert "ArduPilot Ready" in _texts(booted)
    out = send_to(vehicle, mavlink.MAVLink_mission_count_message(1, 1, 3, 0), 0.4)
    assert [(m.get_type(), m.seq) for m in out] == [("MISSION_REQUEST", 0)]


def test_ardupilot_refuses_to_arm_until_it_has_a_position_saying_why():
    vehicle = SimVehicle(SimConfig(profile=ARDUPILOT, prearm_s=1.0))
    vehicle.on_tick(0.0)
    result, texts, out = _command(vehicle, 0.5, 400, 1.0)
    assert result == FAILED and texts == ["Arm: Need Position Estimate"]
    assert of_type(out, "STATUSTEXT")[0].severity == mavlink.MAV_SEVERITY_CRITICAL
    assert not vehicle.armed
    result, texts, out = _command(vehicle, 1.0, 400, 1.0)
    assert result == ACCEPTED and texts == ["Arming motors"] and vehicle.armed
    assert of_type(out, "HEARTBEAT")[0].base_mode & ARMED


def test_ardupilot_will_not_arm_in_auto():
    vehicle, now = _ready(items=())
    assert _command(vehicle, now, 176, 1, AUTO)[0] == ACCEPTED  # disarmed: any mode
    assert _command(vehicle, now, 400, 1)[:2] == (FAILED, ["Arm: Mode requires mission"])
    vehicle, now = _ready()
    assert _command(vehicle, now, 176, 1, AUTO)[0] == ACCEPTED
    assert _command(vehicle, now, 400, 1)[:2] == (FAILED, ["Arm: AUTO mode not armable"])


def test_ardupilot_armed_in_auto_on_the_ground_waits_for_mission_start_then_disarms():
    vehicle, now = _ready(speedup=10.0)
    assert _command(vehicle, now, 176, 1, GUIDED)[0] == ACCEPTED
    assert _command(vehicle, now, 400, 1)[0] == ACCEPTED
    result, _, out = _command(vehicle, now, 176, 1, AUTO)
    assert result == ACCEPTED and of_type(out, "HEARTBEAT")[0].custom_mode == AUTO
    # 10 s of DISARM_DELAY at 10x: 0.95 s of the caller's clock and it still sits there
    out, later = run_ticks(vehicle, now, now + 0.95)
    assert vehicle.armed and vehicle.flight.alt == HOME.alt_amsl_m
    assert of_type(out, "MISSION_ITEM_REACHED") == [] and vehicle.landed_state == ON_GROUND
    out, _ = run_ticks(vehicle, later, later + 0.2, until=lambda v: not v.armed)
    assert not vehicle.armed and "Disarming motors" in _texts(out)
    assert not of_type(out, "HEARTBEAT")[-1].base_mode & ARMED
    assert _command(vehicle, later + 0.3, 300)[0] == ACCEPTED  # accepted, but disarmed
    run_ticks(vehicle, later + 0.3, later + 1.0)
    assert vehicle.flight.alt == HOME.alt_amsl_m


def test_guided_arm_auto_mission_start_flies_lands_and_disarms_without_reaching_land():
    vehicle, now = _ready(speedup=40.0)
    for command, params in ((176, (1, GUIDED)), (400, (1,)), (176, (1, AUTO)), (300, ())):
        assert _command(vehicle, now, command, *params)[0] == ACCEPTED, command
    out, _ = run_ticks(vehicle, now, now + 5.0, until=lambda v: not v.armed)
    assert [m.seq for m in of_type(out, "MISSION_ITEM_REACHED")] == [1, 2]  # no REACHED for LAND
    assert "Reached command #2" in _texts(out) and "Disarming motors" in _texts(out)
    assert not vehicle.armed and vehicle.landed_state == ON_GROUND
    beat = of_type(out, "HEARTBEAT")[-1]
    assert beat.custom_mode == AUTO and beat.system_status == mavlink.MAV_STATE_STANDBY
    assert not beat.base_mode & ARMED
    assert vehicle.current == 1  # the disarm resets the mission
    assert abs(vehicle.flight.lat - (HOME.lat_e7 + 9_000) / 1e7) < 1e-7


def test_ardupilot_heartbeat_reports_mode_armed_and_airborne():
    vehicle, now = _ready(speedup=40.0)
    beat = vehicle._heartbeat(now)
    assert beat.custom_mode == 0 and beat.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert beat.base_mode == 81 and beat.system_status == mavlink.MAV_STATE_STANDBY  # SITL
    _command(vehicle, now, 176, 1, GUIDED)
    assert vehicle._heartbeat(now).base_mode == 89
    _command(vehicle, now, 400, 1)
    beat = vehicle._heartbeat(now)
    assert beat.base_mode == 217 and beat.system_status == mavlink.MAV_STATE_STANDBY
    send_to(vehicle, mavlink.MAVLink_set_mode_message(1, 1, LOITER), now)  # SET_MODE: no ACK
    assert vehicle._heartbeat(now).custom_mode == LOITER
    result, texts, _ = _command(vehicle, now, 176, 1, 99)
    assert result == FAILED and texts == ["No such mode 99"]
    assert _command(vehicle, now, 176, 0, GUIDED)[0] == DENIED  # not a custom mode
    _command(vehicle, now, 176, 1, GUIDED)
    _command(vehicle, now, 300)
    run_ticks(vehicle, now, now + 0.3)
    assert vehicle._heartbeat(now + 0.3).system_status == mavlink.MAV_STATE_ACTIVE


def test_ardupilot_sends_no_position_until_asked_then_at_the_rate():
    vehicle, now = _ready()
    out, now = run_ticks(vehicle, now, now + 2.0, step=0.01)
    assert of_type(out, "GLOBAL_POSITION_INT") == [] and of_type(out, "EXTENDED_SYS_STATE") == []
    assert of_type(out, "HEARTBEAT") and of_type(out, "MISSION_CURRENT")  # always sent
    assert _command(vehicle, now, 511, 33, 100_000)[0] == ACCEPTED  # 10 Hz
    out, now = run_ticks(vehicle, now, now + 1.0, step=0.01)
    assert 9 <= len(of_type(out, "GLOBAL_POSITION_INT")) <= 11
    assert _command(vehicle, now, 511, 33, -1)[0] == ACCEPTED  # off again
    out, now = run_ticks(vehicle, now, now + 1.0, step=0.01)
    assert of_type(out, "GLOBAL_POSITION_INT") == []
    assert _command(vehicle, now, 511, 999, 100_000)[0] == DENIED


def test_request_data_stream_starts_and_stops_positions_on_ardupilot():
    vehicle, now = _ready()
    stream = mavlink.MAVLink_request_data_stream_message
    assert send_to(vehicle, stream(1, 1, mavlink.MAV_DATA_STREAM_POSITION, 4, 1), now) == []
    out, now = run_ticks(vehicle, now, now + 1.0, step=0.01)
    assert 3 <= len(of_type(out, "GLOBAL_POSITION_INT")) <= 5
    send_to(vehicle, stream(1, 1, mavlink.MAV_DATA_STREAM_POSITION, 4, 0), now)
    out, now = run_ticks(vehicle, now, now + 1.0, step=0.01)
    assert of_type(out, "GLOBAL_POSITION_INT") == []
    send_to(vehicle, stream(1, 1, mavlink.MAV_DATA_STREAM_ALL, 2, 1), now)
    out, now = run_ticks(vehicle, now, now + 1.0, step=0.01)
    assert 1 <= len(of_type(out, "GLOBAL_POSITION_INT")) <= 3


def test_extended_sys_state_reports_takeoff_in_air_landing_and_on_ground():
    vehicle, now = _ready(speedup=40.0)
    assert _command(vehicle, now, 511, 245, 20_000)[0] == ACCEPTED
    for command, params in ((176, (1, GUIDED)), (400, (1,)), (300, ())):
        assert _command(vehicle, now, command, *params)[0] == ACCEPTED
    out, _ = run_ticks(vehicle, now, now + 5.0, step=0.01, until=lambda v: not v.armed)
    out += vehicle.on_tick(now + 6.0)
    states = [m.landed_state for m in of_type(out, "EXTENDED_SYS_STATE")]
    distinct = [s for i, s in enumerate(states) if i == 0 or s != states[i - 1]]
    assert distinct == [TAKEOFF, IN_AIR, LANDING, ON_GROUND]  # as ArduCopter SITL said


def test_ardupilot_holds_in_loiter_and_resumes_in_auto():
    vehicle, now = _ready(speedup=40.0)
    for command, params in ((176, (1, GUIDED)), (400, (1,)), (300, ())):
        _command(vehicle, now, command, *params)
    _, now = run_ticks(vehicle, now, now + 5.0, until=lambda v: v.current == 2)
    _, now = run_ticks(vehicle, now, now + 0.05)
    assert _command(vehicle, now, 176, 1, LOITER)[0] == ACCEPTED
    where = (vehicle.flight.lat, vehicle.flight.alt)
    out, now = run_ticks(vehicle, now, now + 0.5)
    assert (vehicle.flight.lat, vehicle.flight.alt) == where
    assert of_type(out, "MISSION_CURRENT")[-1].mission_state == 4  # PAUSED
    assert _command(vehicle, now, 176, 1, AUTO)[0] == ACCEPTED
    out, _ = run_ticks(vehicle, now, now + 5.0, until=lambda v: not v.armed)
    assert [m.seq for m in of_type(out, "MISSION_ITEM_REACHED")] == [2]


def test_ardupilot_rtl_flies_home_lands_and_disarms_reporting_no_item():
    vehicle, now = _ready(speedup=40.0)
    for command, params in ((176, (1, GUIDED)), (400, (1,)), (300, ())):
        _command(vehicle, now, command, *params)
    _, now = run_ticks(vehicle, now, now + 5.0, until=lambda v: v.current == 2)
    _, now = run_ticks(vehicle, now, now + 0.1)
    assert vehicle.flight.lat > HOME.lat_deg
    assert _command(vehicle, now, 176, 1, 6)[0] == ACCEPTED  # RTL
    out, _ = run_ticks(vehicle, now, now + 5.0, until=lambda v: not v.armed)
    assert not vehicle.armed and of_type(out, "MISSION_ITEM_REACHED") == []
    assert abs(vehicle.flight.lat - HOME.lat_deg) < 1e-9
    assert vehicle.flight.alt == pytest.approx(HOME.alt_amsl_m)
    assert _command(vehicle, now, 300, 1, 0)[0] == DENIED  # first/last item: unsupported


def test_ardupilot_reads_back_non_positional_items_in_frame_0_and_whole_centimetres():
    speed = MissionItem(seq=1, frame=2, command=178, param1=1.0, param2=8.0)
    wp = MissionItem(seq=2, frame=3, command=16, x=HOME.lat_e7, y=HOME.lon_e7, z=20.004)
    home = MissionItem(seq=0, frame=0, command=16, x=HOME.lat_e7, y=HOME.lon_e7)
    vehicle, now = _ready(items=(home, speed, wp))
    lb = Loopback(vehicle)
    lb.now = now
    got = lb.run(DownloadMachine(VEHICLE)).result().items
    assert got[1].frame == 0 and got[2].frame == 3
    assert got[2].z == pytest.approx(20.01)  # sent rounded up to the cm, kept in cm


# --- PX4 ---------------------------------------------------------------------------------
def test_px4_mission_mode_then_arm_takes_off_and_disarms_after_landing():
    vehicle, now = _ready(PX4, speedup=40.0)
    beat = vehicle._heartbeat(now)
    assert beat.custom_mode == px4_custom_mode(3) and beat.autopilot == mavlink.MAV_AUTOPILOT_PX4
    result, _, out = _command(vehicle, now, 176, 1, 4, 4)
    assert result == ACCEPTED
    beat = of_type(out, "HEARTBEAT")[0]
    assert beat.custom_mode == PX4_MISSION == 0x04040000
    assert (beat.custom_mode >> 16) & 0xFF == 4 and (beat.custom_mode >> 24) & 0xFF == 4
    assert beat.base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    assert _command(vehicle, now, 400, 1)[0] == ACCEPTED  # no MISSION_START needed
    out, _ = run_ticks(vehicle, now, now + 5.0, until=lambda v: not v.armed)
    assert [m.seq for m in of_type(out, "MISSION_ITEM_REACHED")] == [0, 1, 2]
    assert "Disarmed by landing" in _texts(out) and not vehicle.armed
    assert of_type(out, "GLOBAL_POSITION_INT")  # streamed without a request


def test_px4_refuses_to_arm_or_enter_mission_mode_until_ready():
    vehicle = SimVehicle(SimConfig(profile=PX4, prearm_s=1.0))
    vehicle.on_tick(0.0)
    result, texts, _ = _command(vehicle, 0.5, 400, 1)
    assert result == TEMPORARILY_REJECTED and texts[0].startswith("Preflight Fail: ")
    result, texts, _ = _command(vehicle, 1.5, 176, 1, 4, 4)  # no mission yet
    assert result == TEMPORARILY_REJECTED and "Mission" in texts[0]
    result, texts, _ = _command(vehicle, 1.5, 300, 0, 0)
    assert result == DENIED and texts == ["Mission start denied! No valid mission"]


def test_px4_mission_start_arms_and_flies():
    vehicle, now = _ready(PX4, speedup=40.0)
    result, _, out = _command(vehicle, now, 300, 0, 2)
    assert result == ACCEPTED and vehicle.armed and vehicle.mode == PX4_MISSION
    out, _ = run_ticks(vehicle, now, now + 5.0, until=lambda v: not v.armed)
    assert [m.seq for m in of_type(out, "MISSION_ITEM_REACHED")] == [0, 1, 2]


def test_px4_disarms_when_armed_on_the_ground_without_taking_off():
    vehicle, now = _ready(PX4, speedup=10.0)
    assert _command(vehicle, now, 400, 1)[0] == ACCEPTED  # Position mode: it waits
    out, _ = run_ticks(vehicle, now, now + 0.95)
    assert vehicle.armed
    out, _ = run_ticks(vehicle, now + 0.95, now + 1.2, until=lambda v: not v.armed)
    assert not vehicle.armed and "Disarmed by auto preflight disarming" in _texts(out)


# --- generic (MAVLink spec) --------------------------------------------------------------
def test_generic_profile_heartbeat_autopilot_0_spec_mission_and_mission_start():
    assert vehicle_profile("generic") is GENERIC and vehicle_profile(Firmware.PX4) is PX4
    vehicle, now = _ready(GENERIC, items=(), speedup=40.0)
    beat = vehicle._heartbeat(now)
    assert beat.autopilot == mavlink.MAV_AUTOPILOT_GENERIC == 0
    assert beat.custom_mode == 0 and beat.base_mode == 0
    out = send_to(vehicle, mavlink.MAVLink_mission_count_message(1, 1, 3, 0), now)
    assert [m.get_type() for m in out] == ["MISSION_REQUEST_INT"]  # no home row asked for
    items = _mission(Firmware.GENERIC)
    assert len(items) == 3 and items[0].command == 22
    vehicle, now = _ready(GENERIC, items=items, speedup=40.0)
    assert vehicle.mission == _stored(items)
    assert _command(vehicle, now, 176, 1, 3)[0] == 3  # no flight modes: UNSUPPORTED
    assert _command(vehicle, now, 400, 1)[0] == ACCEPTED
    result, _, out = _command(vehicle, now, 300, 0, 0)
    assert result == ACCEPTED
    assert of_type(out, "HEARTBEAT")[0].base_mode & mavlink.MAV_MODE_FLAG_AUTO_ENABLED
    out, _ = run_ticks(vehicle, now, now + 5.0, until=lambda v: not v.armed)
    assert [m.seq for m in of_type(out, "MISSION_ITEM_REACHED")] == [0, 1, 2]
    assert of_type(out, "GLOBAL_POSITION_INT")  # streamed by default


def test_generic_profile_stores_atomically_and_wants_mav_frame_mission_for_commands():
    items = _mission(Firmware.GENERIC)
    vehicle, now = _ready(GENERIC, items=items)
    send_to(vehicle, mavlink.MAVLink_mission_count_message(1, 1, 2, 0), now)  # a new upload
    assert vehicle.mission == _stored(items)  # the old mission until the new one is complete
    bad = MissionItem(seq=0, frame=0, command=178, param1=1.0, param2=5.0)
    out = send_to(vehicle, item_to_msg(bad, VEHICLE), now)
    assert [m.type for m in of_type(out, "MISSION_ACK")] == [3]  # UNSUPPORTED outside frame 2
    assert vehicle.mission == _stored(items)


def test_sim_config_rejects_negative_firmware_timers():
    with pytest.raises(ValueError, match="prearm_s"):
        SimConfig(prearm_s=-1.0)


# --- home (issue 14 item 5) --------------------------------------------------------------
# ArduPilot: AP_Mission::read_cmd_from_storage serves index 0 as AP::ahrs().get_home(), and
# AP_Arming_Copter::arm moves an unlocked home to where the copter arms; SITL (May 2025) read
# seq 0 back as 0/0/0 before its home was set, sent no HOME_POSITION until then, and sent one
# unasked when the home was set and again on arming. PX4: Commander::arm calls
# HomePosition::setHomePosition. Relative altitudes are above that home (Location::get_alt_cm,
# PX4 MissionBlock: altitude + home alt).
def _home_row_elsewhere() -> MissionItem:
    return MissionItem(seq=0, frame=0, command=16, x=HOME.lat_e7 + 50_000, y=HOME.lon_e7,
                       z=321.0)


def test_ardupilot_reads_seq_0_back_as_its_own_home_never_the_uploaded_row():
    vehicle = SimVehicle(SimConfig(profile=ARDUPILOT, prearm_s=2.0))
    lb = Loopback(vehicle)
    lb.advance(0.5)  # booted, no position yet
    assert vehicle.home is None
    items = (_home_row_elsewhere(), *_mission()[1:])
    assert lb.run(UploadMachine(items, VEHICLE)).result().acked
    got = lb.run(DownloadMachine(VEHICLE)).result().items
    assert (got[0].x, got[0].y, got[0].z, got[0].frame) == (0, 0, 0.0, 0)  # as SITL
    # ArduPilot keeps NAV_LAND's param4 as a direction flag: 0 reads back as 1 (SITL)
    assert got[1:] == tuple(dataclasses.replace(i, param4=1.0) if i.command == 21 else i
                            for i in _stored(items[1:]))
    result, _, out = _command(vehicle, lb.now, 512, 242)
    assert result == ACCEPTED and of_type(out, "HOME_POSITION") == []  # no home yet
    lb.advance(2.0)  # the estimator has a position: home is where the vehicle stands
    announced = of_type(lb.sent_by_vehicle, "HOME_POSITION")
    assert [(m.latitude, m.longitude, m.altitude) for m in announced] == [
        (HOME.lat_e7, HOME.lon_e7, round(HOME.alt_amsl_m * 1000))]
    got = lb.run(DownloadMachine(VEHICLE)).result().items
    assert (got[0].x, got[0].y, got[0].z) == (HOME.lat_e7, HOME.lon_e7, HOME.alt_amsl_m)


def _land_on_a_hill(firmware: Firmware) -> tuple[MissionItem, ...]:
    """Take off 20 m, fly 100 m north at 60 m AMSL, land there on ground 30 m AMSL."""
    north = HOME.lat_e7 + 9_000
    items = (MissionItem(seq=0, frame=3, command=22, z=20.0),
             MissionItem(seq=1, frame=0, command=16, x=north, y=HOME.lon_e7, z=60.0),
             MissionItem(seq=2, frame=0, command=21, x=north, y=HOME.lon_e7, z=30.0))
    return to_vehicle_items(Mission(items, HOME, firmware))


def _take_off(firmware: Firmware) -> tuple[MissionItem, ...]:
    """Take off to 20 m above home, then hold there (LOITER_UNLIM at "here")."""
    items = (MissionItem(seq=0, frame=3, command=22, z=20.0),
             MissionItem(seq=1, frame=3, command=17, z=20.0))
    return to_vehicle_items(Mission(items, HOME, firmware))


def _start_mission(vehicle: SimVehicle, now: float) -> None:
    if vehicle.firmware is Firmware.ARDUPILOT:
        steps = ((176, (1, GUIDED)), (400, (1,)), (176, (1, AUTO)), (300, ()))
    else:
        steps = ((176, (1, 4, 4)), (400, (1,)))
    for command, params in steps:
        assert _command(vehicle, now, command, *params)[0] == ACCEPTED, command


@pytest.mark.parametrize("profile", [ARDUPILOT, PX4], ids=["ardupilot", "px4"])
def test_arming_moves_home_to_where_the_vehicle_arms_and_relative_items_follow(profile):
    vehicle, now = _ready(profile, items=_land_on_a_hill(profile.firmware), speedup=40.0)
    _start_mission(vehicle, now)
    _, now = run_ticks(vehicle, now, now + 5.0, until=lambda v: not v.armed)
    assert not vehicle.armed and vehicle.flight.alt == pytest.approx(30.0)
    assert vehicle.home == HOME  # disarming leaves it; the next arming moves it
    lb = Loopback(vehicle)
    lb.now = now
    assert lb.run(UploadMachine(_take_off(profile.firmware), VEHICLE)).result().acked
    _, _, out = _command(vehicle, lb.now, 176, *((1, GUIDED) if profile is ARDUPILOT
                                                 else (1, 4, 4)))
    result, _, out = _command(vehicle, lb.now, 400, 1)
    assert result == ACCEPTED
    hill = (HOME.lat_e7 + 9_000, HOME.lon_e7, 30_000)
    assert [(m.latitude, m.longitude, m.altitude) for m in of_type(out, "HOME_POSITION")] == [hill]
    if profile is ARDUPILOT:
        assert vehicle.mission[0].x == hill[0] and vehicle.mission[0].z == 30.0
        for command, params in ((176, (1, AUTO)), (300, ())):
            assert _command(vehicle, lb.now, command, *params)[0] == ACCEPTED
    run_ticks(vehicle, lb.now, lb.now + 3.0)
    assert vehicle.flight.alt == pytest.approx(50.0)  # 20 m above the new home, not 20 AMSL
    assert _command(vehicle, lb.now + 3.0, 176, *((1, 6) if profile is ARDUPILOT
                                                  else (1, 4, 5)))[0] == ACCEPTED  # RTL
    run_ticks(vehicle, lb.now + 3.0, lb.now + 8.0, until=lambda v: not v.armed)
    assert (round(vehicle.flight.lat * 1e7), vehicle.flight.alt) == (hill[0], 30.0)


def test_generic_vehicle_keeps_its_first_home_when_armed_elsewhere():
    vehicle, now = _ready(GENERIC, items=_land_on_a_hill(Firmware.GENERIC), speedup=40.0)
    assert _command(vehicle, now, 400, 1)[0] == ACCEPTED
    assert _command(vehicle, now, 300, 0, 0)[0] == ACCEPTED
    _, now = run_ticks(vehicle, now, now + 5.0, until=lambda v: not v.armed)
    result, _, out = _command(vehicle, now, 400, 1)
    assert result == ACCEPTED and of_type(out, "HOME_POSITION") == [] and vehicle.home == HOME


def test_home_on_terrain_boots_on_the_ground_of_the_dem():
    class Slope:
        def height(self, lat, lon):
            return 1000.0 + 100.0 * (lat - 46.0)

        def height_at(self, lat, lon):
            return float(self.height(lat, lon))

    config = SimConfig(home=HOME, terrain=Slope(), home_on_terrain=True)
    assert config.home.alt_amsl_m == pytest.approx(1000.0 + 100.0 * (HOME.lat_deg - 46.0))
    assert (config.home.lat_e7, config.home.lon_e7) == (HOME.lat_e7, HOME.lon_e7)
    vehicle = SimVehicle(config)
    assert vehicle.flight.alt == config.home.alt_amsl_m  # it stands on that ground
    with pytest.raises(ValueError, match="home_on_terrain needs terrain"):
        SimConfig(home_on_terrain=True)
    with pytest.raises(ValueError, match="no ground height at home"):
        class Void(Slope):
            def height_at(self, lat, lon):
                return float("nan")
        SimConfig(terrain=Void(), home_on_terrain=True)
