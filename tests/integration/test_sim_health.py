"""The simulated vehicle reports its health as ArduPilot SITL does (SYS_STATUS, GPS_RAW_INT,
BATTERY_STATUS, EKF_STATUS_REPORT / ESTIMATOR_STATUS), takes faults (airframe, GPS fix,
battery) and hits the ground of its DEM like SITL; driven on a fake clock."""

from __future__ import annotations

import math

import pytest
from sim_messages import command_ack, of_type, send_to

from gcs_planner.link.mav import mavlink
from gcs_planner.link.sim import PX4, SimConfig, SimVehicle, airframe_type
from gcs_planner.mission import Firmware, Home, Mission, to_vehicle_items
from gcs_planner.mission.items import MissionItem
from gcs_planner.terrain.default_tile import default_dem

ACCEPTED, FAILED = 0, 4
REQUEST_MESSAGE, ARM, SET_MODE, MISSION_START = 512, 400, 176, 300
GUIDED, AUTO = 4, 3
S = mavlink
HILL_HOME = (46.06, -29.94)  # SITL's home in the default tile, 1417 m; 2 km NNW is 688 m higher








def _texts(msgs) -> list[tuple[int, str]]:
    return [(m.severity, m.text) for m in of_type(msgs, "STATUSTEXT")]


def _ask(vehicle: SimVehicle, now: float, name: str):
    """MAV_CMD_REQUEST_MESSAGE: ACCEPTED and exactly one answer."""
    result, out = command_ack(vehicle, now, REQUEST_MESSAGE, getattr(mavlink,
                                                                  "MAVLINK_MSG_ID_" + name))
    assert result == ACCEPTED
    got = of_type(out, name)
    assert len(got) == 1, out
    return got[0]


def _run(vehicle: SimVehicle, start: float, end: float, step: float = 0.02) -> tuple[list, float]:
    out, now = [], start
    while now < end:
        out += vehicle.on_tick(now)
        now = round(now + step, 9)
    return out, now


def _booted(**config) -> tuple[SimVehicle, float]:
    vehicle = SimVehicle(SimConfig(**config))
    _, now = _run(vehicle, 0.0, 2.5)  # boot 0.3 s, position after 2 s
    return vehicle, now


def test_a_healthy_vehicle_reports_sitls_values_when_asked():
    vehicle, now = _booted()
    status = _ask(vehicle, now, "SYS_STATUS")
    for bit in (S.MAV_SYS_STATUS_SENSOR_GPS, S.MAV_SYS_STATUS_AHRS,
                S.MAV_SYS_STATUS_SENSOR_BATTERY, S.MAV_SYS_STATUS_PREARM_CHECK):
        assert status.onboard_control_sensors_present & bit
        assert status.onboard_control_sensors_health & bit
    assert (status.voltage_battery, status.battery_remaining) == (12600, 100)
    gps = _ask(vehicle, now, "GPS_RAW_INT")
    home = vehicle.config.home
    assert (gps.fix_type, gps.satellites_visible, gps.eph, gps.epv) == (3, 10, 121, 200)
    assert (gps.lat, gps.lon, gps.alt) == (home.lat_e7, home.lon_e7, round(home.alt_amsl_m * 1e3))
    battery = _ask(vehicle, now, "BATTERY_STATUS")
    assert battery.voltages[:2] == [12600, 65535] and battery.battery_remaining == 100
    assert battery.charge_state == S.MAV_BATTERY_CHARGE_STATE_OK
    ekf = _ask(vehicle, now, "EKF_STATUS_REPORT")
    assert ekf.flags == 0x33F  # as SITL: attitude, velocities, positions, predicted
    assert _ask(vehicle, now, "HOME_POSITION").latitude == home.lat_e7
    assert _ask(vehicle, now, "EXTENDED_SYS_STATE").landed_state == 1
    assert _ask(vehicle, now, "MISSION_CURRENT").total == 0


def test_gps_reports_no_receiver_while_booting_then_no_fix_then_3d():
    vehicle = SimVehicle(SimConfig())
    vehicle.on_tick(0.0)
    fixes = []
    for now in (0.1, 1.0, 2.5):
        vehicle.on_tick(now)
        fixes.append(_ask(vehicle, now, "GPS_RAW_INT").fix_type)
    assert fixes == [0, 1, 3]
    assert _ask(vehicle, 0.1, "EKF_STATUS_REPORT").flags & S.EKF_UNINITIALIZED


def test_ardupilot_fails_request_message_for_estimator_status_and_px4_for_ekf():
    vehicle, now = _booted()
    assert command_ack(vehicle, now, REQUEST_MESSAGE, 230)[0] == FAILED  # measured on SITL
    assert command_ack(vehicle, now, REQUEST_MESSAGE, 9999)[0] == FAILED
    px4, now = _booted(profile=PX4)
    assert command_ack(px4, now, REQUEST_MESSAGE, 193)[0] != ACCEPTED
    assert _ask(px4, now, "ESTIMATOR_STATUS").flags & S.ESTIMATOR_POS_HORIZ_ABS


@pytest.mark.parametrize("fix, fix_type, texts", [
    ("none", 1, [(2, "PreArm: GPS 1: Bad fix")]),
    ("2d", 2, [(2, "PreArm: GPS 1: Bad fix")]),
])
def test_without_a_3d_fix_there_is_no_position_no_home_and_no_arming(fix, fix_type, texts):
    vehicle, now = _booted(gps_fix=fix)
    _, now = _run(vehicle, now, now + 30.0, step=0.5)  # it never gets better
    gps = _ask(vehicle, now, "GPS_RAW_INT")
    assert gps.fix_type == fix_type and gps.alt == 0
    assert (gps.lat != 0) == (fix == "2d")
    ekf = _ask(vehicle, now, "EKF_STATUS_REPORT")
    assert not ekf.flags & S.EKF_POS_HORIZ_ABS and ekf.flags & S.EKF_CONST_POS_MODE
    status = _ask(vehicle, now, "SYS_STATUS")
    for bit in (S.MAV_SYS_STATUS_SENSOR_GPS, S.MAV_SYS_STATUS_AHRS,
                S.MAV_SYS_STATUS_PREARM_CHECK):
        assert not status.onboard_control_sensors_health & bit
    result, out = command_ack(vehicle, now, REQUEST_MESSAGE, 242)
    assert result == ACCEPTED and not of_type(out, "HOME_POSITION")  # SITL: no home, no answer
    result, out = command_ack(vehicle, now, ARM, 1)
    assert result == FAILED and _texts(out) == texts and not vehicle.armed


def test_px4_without_a_fix_says_gps_fix_too_low():
    vehicle, now = _booted(profile=PX4, gps_fix="none")
    result, out = command_ack(vehicle, now, ARM, 1)
    assert result == 1 and _texts(out) == [(2, "Preflight Fail: GPS fix too low")]


def test_low_battery_refuses_arming_as_batt_low_volt_does():
    vehicle, now = _booted(battery_pct=15.0)
    battery = _ask(vehicle, now, "BATTERY_STATUS")
    assert battery.battery_remaining == 15 and battery.voltages[0] < 10500  # BATT_LOW_VOLT
    assert battery.charge_state == S.MAV_BATTERY_CHARGE_STATE_LOW
    status = _ask(vehicle, now, "SYS_STATUS")
    assert not status.onboard_control_sensors_health & S.MAV_SYS_STATUS_SENSOR_BATTERY
    assert command_ack(vehicle, now, SET_MODE, 1, GUIDED)[0] == ACCEPTED
    result, out = command_ack(vehicle, now, ARM, 1)
    assert result == FAILED and _texts(out) == [(2, "PreArm: Battery 1 low voltage failsafe")]
    healthy, now = _booted(battery_pct=30.0)
    assert command_ack(healthy, now, SET_MODE, 1, GUIDED)[0] == ACCEPTED
    assert command_ack(healthy, now, ARM, 1)[0] == ACCEPTED


def test_battery_drains_only_while_armed_at_the_set_rate():
    vehicle, now = _booted(battery_pct=80.0, speedup=60.0, disarm_delay_s=0.0)
    _, now = _run(vehicle, now, now + 10.0, step=0.1)  # 10 simulated minutes disarmed
    assert vehicle.battery.pct == 80.0
    for command, params in ((SET_MODE, (1, GUIDED)), (ARM, (1,))):
        assert command_ack(vehicle, now, command, *params)[0] == ACCEPTED
    _, now = _run(vehicle, now, now + 10.0, step=0.1)  # 10 simulated minutes armed
    assert vehicle.battery.pct == pytest.approx(77.0, abs=0.01)  # 0.3 % per minute
    status = _ask(vehicle, now, "SYS_STATUS")
    assert status.battery_remaining == 76 and status.current_battery > 0  # whole %, rounded down


def test_extended_status_stream_carries_sys_status_gps_and_mission_current():
    vehicle, now = _booted()
    send_to(vehicle, mavlink.MAVLink_request_data_stream_message(
        1, 1, S.MAV_DATA_STREAM_EXTENDED_STATUS, 4, 1), now)
    out, now = _run(vehicle, now, now + 2.0)
    assert 7 <= len(of_type(out, "SYS_STATUS")) <= 9 and 7 <= len(of_type(out, "GPS_RAW_INT")) <= 9
    assert 7 <= len(of_type(out, "MISSION_CURRENT")) <= 9  # 4 Hz instead of 1 Hz
    assert not of_type(out, "BATTERY_STATUS") and not of_type(out, "EKF_STATUS_REPORT")
    send_to(vehicle, mavlink.MAVLink_request_data_stream_message(
        1, 1, S.MAV_DATA_STREAM_EXTRA3, 2, 1), now)
    out, now = _run(vehicle, now, now + 2.0)
    assert 3 <= len(of_type(out, "BATTERY_STATUS")) <= 5
    assert 3 <= len(of_type(out, "EKF_STATUS_REPORT")) <= 5
    send_to(vehicle, mavlink.MAVLink_request_data_stream_message(1, 1, 0, 0, 0), now)  # stop
    out, _ = _run(vehicle, now, now + 3.0)
    assert not of_type(out, "SYS_STATUS") and not of_type(out, "BATTERY_STATUS")
    assert 2 <= len(of_type(out, "MISSION_CURRENT")) <= 4  # the simulator's 1 Hz again


def test_set_message_interval_streams_sys_status():
    vehicle, now = _booted()
    assert command_ack(vehicle, now, 511, 1, 500_000)[0] == ACCEPTED
    out, _ = _run(vehicle, now, now + 2.0)
    assert 3 <= len(of_type(out, "SYS_STATUS")) <= 5


def test_px4_streams_its_state_messages_by_default():
    vehicle = SimVehicle(SimConfig(profile=PX4))
    out, _ = _run(vehicle, 0.0, 6.0)
    for name, low in (("SYS_STATUS", 5), ("GPS_RAW_INT", 5), ("BATTERY_STATUS", 2),
                      ("ESTIMATOR_STATUS", 2), ("HOME_POSITION", 1)):
        assert len(of_type(out, name)) >= low, name
    assert not of_type(out, "EKF_STATUS_REPORT")


def test_the_airframe_is_the_heartbeats_mav_type():
    vehicle = SimVehicle(SimConfig(mav_type=airframe_type("hexarotor")))
    out, _ = _run(vehicle, 0.0, 1.1)
    assert {m.type for m in of_type(out, "HEARTBEAT")} == {S.MAV_TYPE_HEXAROTOR}
    assert airframe_type("fixed_wing") == S.MAV_TYPE_FIXED_WING
    with pytest.raises(ValueError, match="unknown airframe 'blimpish'.*quadrotor"):
        airframe_type("blimpish")


@pytest.mark.parametrize("field, value, message", [
    ("gps_fix", "1d", "gps_fix must be one of none, 2d, 3d, got '1d'"),
    ("battery_pct", 101.0, "battery_pct must be in 0..100, got 101.0"),
    ("battery_pct", math.nan, "battery_pct must be in 0..100"),
    ("battery_drain_pct_per_min", -1.0, "battery_drain_pct_per_min must be >= 0"),
    ("mav_type", 300, "mav_type must be a MAV_TYPE in 0..255, got 300"),
])
def test_bad_faults_are_refused_saying_what_is_allowed(field, value, message):
    with pytest.raises(ValueError, match=message):
        SimConfig(**{field: value})


def test_a_home_far_below_the_dem_still_boots_on_its_own_ground_and_arms():
    dem = default_dem()
    lat, lon = HILL_HOME
    low = dem.height_at(lat, lon) - 1364.0
    vehicle, now = _booted(home=Home.from_deg(lat, lon, low), terrain=dem)
    assert _ask(vehicle, now, "GLOBAL_POSITION_INT").alt == round(low * 1000)
    assert command_ack(vehicle, now, SET_MODE, 1, GUIDED)[0] == ACCEPTED
    assert command_ack(vehicle, now, ARM, 1)[0] == ACCEPTED
    assert _ask(vehicle, now, "HOME_POSITION").altitude == round(low * 1000)


def _hill_mission(home: Home, alt_m: float) -> tuple[MissionItem, ...]:
    """Take off to ``alt_m`` over home, fly 2 km NNW at that height (into the slope at 20 m),
    land on the DEM's ground there."""
    north = math.radians(345.0)
    lat = home.lat_deg + 2000 * math.cos(north) / 111_319.49
    lon = home.lon_deg + 2000 * math.sin(north) / (111_319.49 * math.cos(math.radians(
        home.lat_deg)))
    x, y = round(lat * 1e7), round(lon * 1e7)
    items = (MissionItem(seq=0, frame=3, command=22, z=alt_m),
             MissionItem(seq=1, frame=3, command=16, x=x, y=y, z=alt_m),
             MissionItem(seq=2, frame=0, command=21, x=x, y=y,
                         z=default_dem().height_at(x / 1e7, y / 1e7)))
    return to_vehicle_items(Mission(items, home, Firmware.ARDUPILOT))


def test_a_leg_into_a_hill_stops_at_the_ground_armed_in_auto_and_silent():
    dem = default_dem()
    vehicle, now = _booted(home=Home.from_deg(*HILL_HOME, 0.0), terrain=dem,
                           home_on_terrain=True, speedup=50.0, terrain_following=False)
    vehicle.server.mission[:] = list(_hill_mission(vehicle.config.home, 20.0))
    for command, params in ((SET_MODE, (1, GUIDED)), (ARM, (1,)), (MISSION_START, ())):
        assert command_ack(vehicle, now, command, *params)[0] == ACCEPTED
    out, now = _run(vehicle, now, now + 20.0)  # 1000 simulated s: the leg takes ~200
    hits = [(sev, text) for sev, text in _texts(out) if text.startswith("SIM Hit ground")]
    assert len(hits) == 1 and hits[0][0] == 6  # MAV_SEVERITY_INFO, as SITL
    assert hits[0][1].endswith(" m/s") and float(hits[0][1].split()[4]) >= 0.0
    f = vehicle.flight
    ground = dem.height_at(f.lat, f.lon)
    assert f.alt == pytest.approx(ground, abs=1e-6)
    assert ground > vehicle.config.home.alt_amsl_m + 20.0  # it was on the slope, not at home
    assert [m.seq for m in of_type(out, "MISSION_ITEM_REACHED")] == [1]  # the takeoff, no more
    assert vehicle.armed and vehicle.mode == AUTO
    pos = _ask(vehicle, now, "GLOBAL_POSITION_INT")
    assert (pos.vx, pos.vy, pos.vz) == (0, 0, 0)  # ground speed 0
    assert _ask(vehicle, now, "GPS_RAW_INT").vel == 0
    later, _ = _run(vehicle, now, now + 10.0)
    assert not of_type(later, "MISSION_ITEM_REACHED") and vehicle.armed
    assert of_type(later, "MISSION_CURRENT")[-1].mission_state == S.MISSION_STATE_ACTIVE
    assert not [t for _, t in _texts(later) if t.startswith("SIM Hit ground")]


def test_the_same_leg_high_enough_lands_at_its_end():
    dem = default_dem()
    vehicle, now = _booted(home=Home.from_deg(*HILL_HOME, 0.0), terrain=dem,
                           home_on_terrain=True, speedup=50.0, terrain_following=False)
    vehicle.server.mission[:] = list(_hill_mission(vehicle.config.home, 800.0))
    for command, params in ((SET_MODE, (1, GUIDED)), (ARM, (1,)), (MISSION_START, ())):
        assert command_ack(vehicle, now, command, *params)[0] == ACCEPTED
    out, _ = _run(vehicle, now, now + 30.0)
    assert not [t for _, t in _texts(out) if t.startswith("SIM Hit ground")]
    assert not vehicle.armed  # landed on the ground at the end, and disarmed
    assert vehicle.flight.alt == pytest.approx(dem.height_at(vehicle.flight.lat,
                                                             vehicle.flight.lon), abs=0.01)
