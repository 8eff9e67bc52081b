"""A fixed wing on ArduPilot simulates ArduPlane, on a fake clock.

Facts measured on ArduPlane SITL (../shared/sitl, May 2025 build, plane.parm): HEARTBEAT
MAV_TYPE 1 in MANUAL (base_mode 81), "Throttle armed" in MANUAL, "Arm: RTL mode not
armable", no disarm on the ground, AUTO takes off at once along the heading (about 5 m/s
climb), "Reached waypoint #N", "Mission complete, changing mode to RTL" and RTL circling home
at RTL_ALTITUDE, a glide to NAV_LAND without MISSION_ITEM_REACHED, "Auto disarmed"
LAND_DISARMDELAY after it, AUTO without a mission ending in RTL at once.
"""

from __future__ import annotations

import math

from sim_messages import command_ack, of_type, run_ticks, send_to

from gcs_planner.link import Peer, UploadMachine
from gcs_planner.link.loopback import Loopback
from gcs_planner.link.mav import mavlink
from gcs_planner.link.sim import ARDUPILOT, SimConfig, SimVehicle, airframe_type
from gcs_planner.mission import Firmware, Mission, to_vehicle_items
from gcs_planner.mission.items import MissionItem

VEHICLE = Peer(1, 1)
HOME = SimConfig().home
ACCEPTED, FAILED = 0, 4
MANUAL, AUTO, RTL, LOITER = 0, 10, 11, 12
ARM, SET_MODE, START = 400, 176, 300
_M_PER_DEG = 111_319.49


def _texts(msgs) -> list[str]:
    return [m.text for m in msgs if m.get_type() == "STATUSTEXT"]


def _mission(*, land: bool) -> tuple[MissionItem, ...]:
    """Takeoff to 40 m, a waypoint 1 km north at 60 m, and a landing 1 km further north."""
    north = HOME.lat_e7 + 90_000
    items = [MissionItem(0, 3, 22, z=40.0),
             MissionItem(1, 3, 16, x=north, y=HOME.lon_e7, z=60.0)]
    if land:
        items.append(MissionItem(2, 0, 21, x=north + 90_000, y=HOME.lon_e7,
                                 z=HOME.alt_amsl_m))
    return to_vehicle_items(Mission(tuple(items), HOME, Firmware.ARDUPILOT, vehicle_type=1))


def _ready(items=()) -> tuple[SimVehicle, float]:
    vehicle = SimVehicle(SimConfig(profile=ARDUPILOT, mav_type=airframe_type("fixed_wing"),
                                   prearm_s=0.5, speedup=10.0))
    vehicle.on_tick(0.0)
    lb = Loopback(vehicle)
    lb.advance(0.51)
    if items:
        assert lb.run(UploadMachine(items, VEHICLE)).result().acked
    return vehicle, lb.now



def _from_home_m(vehicle: SimVehicle) -> tuple[float, float]:
    """(north, east) metres of the vehicle from its boot point."""
    f = vehicle.flight
    return ((f.lat - HOME.lat_deg) * _M_PER_DEG,
            (f.lon - HOME.lon_deg) * _M_PER_DEG * math.cos(math.radians(f.lat)))


def test_a_fixed_wing_on_ardupilot_is_arduplane():
    vehicle = SimVehicle(SimConfig(mav_type=airframe_type("fixed_wing")))
    out = vehicle.on_tick(0.0) + vehicle.on_tick(0.5)
    assert vehicle.facts.label == "ArduPlane" and "ArduPilot Ready" in _texts(out)
    beat = of_type(out, "HEARTBEAT")[-1]
    assert (beat.type, beat.custom_mode, beat.base_mode) == (1, MANUAL, 81)  # as SITL
    assert SimVehicle(SimConfig(mav_type=airframe_type("hexarotor"))).facts.label == \
        "ArduCopter"


def test_arduplane_refuses_to_arm_in_rtl_arms_in_manual_and_stays_armed_on_the_ground():
    vehicle, now = _ready()
    assert command_ack(vehicle, now, SET_MODE, 1, RTL)[0] == ACCEPTED  # disarmed: any mode
    result, out = command_ack(vehicle, now, ARM, 1)
    assert result == FAILED and _texts(out) == ["Arm: RTL mode not armable"]
    command_ack(vehicle, now, SET_MODE, 1, MANUAL)
    result, out = command_ack(vehicle, now, ARM, 1)
    assert result == ACCEPTED and "Throttle armed" in _texts(out)
    run_ticks(vehicle, now, now + 6.0, step=0.05)  # 60 simulated seconds: no DISARM_DELAY
    assert vehicle.armed


def test_arduplane_auto_without_a_mission_ends_it_in_rtl():
    vehicle, now = _ready()
    result, out = command_ack(vehicle, now, SET_MODE, 1, AUTO)
    assert result == ACCEPTED and "Mission complete, changing mode to RTL" in _texts(out)
    assert vehicle.mode == RTL


def test_arduplane_takes_off_along_its_heading_as_soon_as_it_is_in_auto():
    vehicle, now = _ready(_mission(land=True))
    command_ack(vehicle, now, ARM, 1)
    assert command_ack(vehicle, now, SET_MODE, 1, AUTO)[0] == ACCEPTED  # no MISSION_START
    out, now = run_ticks(vehicle, now, now + 0.4)  # 4 simulated seconds
    north, east = _from_home_m(vehicle)
    climb = vehicle.flight.alt - HOME.alt_amsl_m
    assert vehicle.landed_state == mavlink.MAV_LANDED_STATE_TAKEOFF
    # ArduPlane SITL (plane.parm, flat ground), 4 s after its ground run began: 8.7 m up,
    # 62 m north (a short run, then about 20 deg up); its heading north
    assert 5.0 < climb < 15.0 and abs(east) < 1.0
    assert 30.0 < north < 80.0  # ours: 42 m (it lifts off after 14 m, SITL at 486 m AMSL)
    out, now = run_ticks(vehicle, now, now + 1.0, until=lambda v: 1 in v.reached)
    assert vehicle.reached == [1]


def test_arduplane_glides_to_its_landing_and_disarms_land_disarmdelay_later():
    vehicle, now = _ready(_mission(land=True))
    command_ack(vehicle, now, ARM, 1)
    command_ack(vehicle, now, SET_MODE, 1, AUTO)
    out, now = run_ticks(vehicle, now, now + 20.0, until=lambda v: v.flight.on_ground)
    assert vehicle.armed and vehicle.reached == [1, 2]  # none for the NAV_LAND
    assert "Reached waypoint #2 dist 0m" in _texts(out)
    assert math.isclose(_from_home_m(vehicle)[0], 2 * 90_000e-7 * _M_PER_DEG, abs_tol=1.0)
    assert vehicle.mode == AUTO
    landed = now
    out, now = run_ticks(vehicle, now, now + 5.0, until=lambda v: not v.armed)
    assert 19.0 <= (now - landed) * 10.0 <= 21.0  # LAND_DISARMDELAY 20 s
    assert _texts(out)[-2:] == ["Throttle disarmed", "Auto disarmed"]


def test_arduplane_ends_a_mission_in_rtl_and_circles_home_at_rtl_altitude():
    vehicle, now = _ready(_mission(land=False))
    command_ack(vehicle, now, ARM, 1)
    command_ack(vehicle, now, SET_MODE, 1, AUTO)
    out, now = run_ticks(vehicle, now, now + 10.0, until=lambda v: v.mode == RTL)
    assert "Mission complete, changing mode to RTL" in _texts(out)
    out, now = run_ticks(vehicle, now, now + 15.0)
    current = of_type(out, "MISSION_CURRENT")[-1]
    assert (current.mission_state, current.mission_mode) == (
        mavlink.MISSION_STATE_COMPLETE, 0)  # as SITL, in RTL
    assert math.isclose(vehicle.flight.alt - vehicle.home.alt_amsl_m, 100.0)  # RTL_ALTITUDE
    distances = []
    for _ in range(20):
        _, now = run_ticks(vehicle, now, now + 0.1)
        distances.append(math.hypot(*_from_home_m(vehicle)))
    assert all(math.isclose(d, 80.0, abs_tol=1.0) for d in distances)  # WP_LOITER_RAD
    speed = math.hypot(*vehicle.flight.velocity_ned[:2])
    assert math.isclose(speed, 22.0, rel_tol=0.05)  # it never hovers


def test_arduplane_loiter_circles_where_it_was_at_its_altitude():
    vehicle, now = _ready(_mission(land=False))
    command_ack(vehicle, now, ARM, 1)
    command_ack(vehicle, now, SET_MODE, 1, AUTO)
    _, now = run_ticks(vehicle, now, now + 3.0, until=lambda v: 1 in v.reached)
    _, now = run_ticks(vehicle, now, now + 0.5)
    assert command_ack(vehicle, now, SET_MODE, 1, LOITER)[0] == ACCEPTED
    centre, alt = _from_home_m(vehicle), vehicle.flight.alt
    seen = []
    for _ in range(30):
        _, now = run_ticks(vehicle, now, now + 0.1)
        north, east = _from_home_m(vehicle)
        seen.append(math.hypot(north - centre[0], east - centre[1]))
        assert vehicle.flight.alt == alt
    assert max(seen) <= 80.01 and math.isclose(seen[-1], 80.0, abs_tol=0.01)


def test_arduplane_parameters_and_banner():
    vehicle, now = _ready()
    out = send_to(vehicle, mavlink.MAVLink_param_request_list_message(1, 1), now)
    assert _texts(out)[0] == "ArduPlane V4.7.0-dev (90700977)"
    out = send_to(vehicle, mavlink.MAVLink_param_request_read_message(
        1, 1, b"RTL_ALTITUDE", -1), now)
    assert [(m.param_id, m.param_value) for m in of_type(out, "PARAM_VALUE")] == [
        ("RTL_ALTITUDE", 100.0)]
    assert "DISARM_DELAY" not in vehicle.params and "AIRSPEED_CRUISE" in vehicle.params
