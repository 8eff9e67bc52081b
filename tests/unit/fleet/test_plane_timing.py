"""A plane's flight in time: it takes off along its heading, flies its legs at one ground
speed, climbs on its circles at the banked rate and holds on a circle for good, which the
fleet's separation sees whole; a copter's flight is timed as before.

Hand-built missions on flat ground at 0 m (the DEM of ``tests/unit/mission/
test_plane_track.py``), every expected figure worked out here from the geometry."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gcs_planner.fleet.plane_kinematics import (
    CIRCLE_VZ_SHARE,
    CLIMB_OUT_DEG,
    LIFT_OFF_M,
    LIFT_OFF_S,
)
from gcs_planner.fleet.request import Separation
from gcs_planner.fleet.schedule import schedule_fleet
from gcs_planner.fleet.timing import fleet_frame, flight_profile, home_frame
from gcs_planner.mission import Home, Mission
from gcs_planner.mission.items import MissionItem, lat_to_e7, lon_to_e7
from gcs_planner.terrain.dem import Dem
from gcs_planner.vehicles.flight_limits import radius_factor, tas_factor

DEM = Dem(np.zeros((1201, 1201)), 0.05, 0.0, 0.00005, 0.00005)
HOME = (0.005, 0.015)
R = 80.0  # WP_LOITER_RAD, and every circle's commanded radius here


def V(alt_m: float) -> float:  # noqa: N802 - the speed, as in the formulas
    """AIRSPEED_CRUISE 22 m/s over the ground at ``alt_m`` AMSL, as SITL flew it."""
    return 22.0 * tas_factor(alt_m)


def RF(alt_m: float) -> float:  # noqa: N802
    """The radius an 80 m circle is flown at, at ``alt_m`` AMSL (92 m near sea level)."""
    return R * radius_factor(alt_m)


V50 = V(50.0)
CIRCLE_VZ = CIRCLE_VZ_SHARE * 5.0  # TECS_CLMB_MAX / TECS_SINK_MAX 5 m/s, banked: 3.4 m/s
SEP = Separation(horizontal_m=100, vertical_m=30, time_margin_s=10, time_margin_pct=0,
                 max_delay_s=30, delay_step_s=1)


def _item(seq, command, lat=0.0, lon=HOME[1], z=0.0, **kw) -> MissionItem:
    return MissionItem(seq=seq, frame=0, command=command, x=lat_to_e7(lat) if lat else 0,
                       y=lon_to_e7(lon) if lat else 0, z=z, **kw)


def _plane(*items: MissionItem, home=HOME, vehicle_type=1) -> Mission:
    """Takeoff to 50 m AMSL (home at 0 m) heading north, then ``items``."""
    takeoff = MissionItem(seq=0, frame=0, command=22, param1=10.0, z=50.0)
    renumbered = tuple(dataclasses.replace(it, seq=i + 1) for i, it in enumerate(items))
    return Mission((takeoff, *renumbered), Home(lat_to_e7(home[0]), lon_to_e7(home[1]), 0.0),
                   vehicle_type=vehicle_type, takeoff_heading_deg=0.0)


def _enu(mission: Mission, lat: float, lon: float = HOME[1], alt: float = 50.0):
    return home_frame(mission).to_enu(np.array([(lat, lon, alt)]))[0]


CLIMB_OUT_M = 50.0 / math.tan(math.radians(CLIMB_OUT_DEG))  # 141.2 m to 50 m
TOP_S = LIFT_OFF_S + CLIMB_OUT_M / V50  # 2.5 s run, then the climb at the ground speed


def test_the_takeoff_runs_and_climbs_along_the_heading_at_the_ground_speed():
    mission = _plane(_item(1, 16, 0.01, z=50.0), _item(2, 17, 0.01, z=50.0, param3=R))
    air = flight_profile("p", mission, DEM, home_frame(mission)).air
    assert air.t[1] == pytest.approx(LIFT_OFF_S)
    np.testing.assert_allclose(air.positions[1], (0.0, LIFT_OFF_M, 0.0), atol=1e-9)
    # (the frame's up is the tangent plane's: 50 m AMSL 155 m north is 0.002 m lower)
    assert air.t[2] == pytest.approx(TOP_S, abs=5e-3)  # 8.9 s
    np.testing.assert_allclose(air.positions[2], (0.0, LIFT_OFF_M + CLIMB_OUT_M, 50.0),
                               atol=0.05)
    wp = _enu(mission, 0.01)  # 552.9 m north: level on from the top at the ground speed
    assert air.t[3] == pytest.approx(TOP_S + (wp[1] - LIFT_OFF_M - CLIMB_OUT_M) / V50,
                                     abs=1e-3)
    np.testing.assert_allclose(air.positions[3], wp, atol=1e-6)


def _climbing_circle():
    """Up to waypoint 1, circle it climbing 100 m (NAV_LOITER_TO_ALT), then north to a
    circle for good (NAV_LOITER_UNLIM) 2.2 km on, at the new altitude."""
    mission = _plane(_item(1, 16, 0.01, z=50.0), _item(2, 31, 0.01, z=150.0, param2=R),
                     _item(3, 17, 0.03, z=150.0, param3=R))
    return mission, flight_profile("p", mission, DEM, home_frame(mission))


def test_a_climbing_circle_lasts_its_climb_at_the_banked_rate_then_leaves_on_its_tangent():
    mission, profile = _climbing_circle()
    c, q = _enu(mission, 0.01, alt=150.0), _enu(mission, 0.03, alt=150.0)  # the centres
    at_wp = profile.air.t[3]  # at waypoint 1 (the takeoff test checks when)
    np.testing.assert_allclose(profile.air.positions[3], _enu(mission, 0.01), atol=1e-6)
    # straight out north to the circle (80 m), then clockwise; 100 m at 3.4 m/s from the
    # item's start: 29.4 s, 1.46 laps after the 3.1 s out
    climbed = at_wp + 100.0 / CIRCLE_VZ
    joined = profile.air.t[4]
    r, v = RF(150.0), V(150.0)  # the circle flown wider, at 150 m (the item's altitude)
    assert joined == pytest.approx(at_wp + r / v, abs=1e-3)  # (the centre is 9 mm off it)
    omega = v / r
    angle_up = omega * (climbed - joined)
    # it leaves where its course points at the next circle's centre: bearing -acos(r/d)
    exit_bearing = -math.acos(r / float(np.hypot(*(q[:2] - c[:2]))))
    left = joined + (angle_up + (exit_bearing - angle_up) % (2 * math.pi)) / omega
    x = c[:2] + r * np.array((math.sin(exit_bearing), math.cos(exit_bearing)))
    to_hold = math.sqrt(float(np.sum((q[:2] - x) ** 2)) - r**2)  # tangent onto the hold
    assert profile.duration_s == pytest.approx(left + to_hold / v, abs=1e-6)
    assert profile.ends_airborne
    np.testing.assert_allclose(profile.hold_centre, q, atol=1e-9)
    assert profile.hold_radius_m == pytest.approx(r + 30.0)  # and the sway it swings
    # where it leaves the climbing circle: on it, at the exit bearing, at 150 m
    leaving = profile.air.at([left])[0]
    np.testing.assert_allclose(leaving[:2], x, atol=1e-3)
    assert leaving[2] == pytest.approx(c[2], abs=1e-6)


def test_positions_on_the_circle_go_round_it_clockwise_at_its_radius():
    mission, profile = _climbing_circle()
    c = _enu(mission, 0.01, alt=150.0)  # the circle's centre (its item's place and height)
    at_wp = profile.air.t[3]
    start = profile.air.positions[3]
    joined = profile.air.t[4]  # straight out north from the waypoint onto the flown circle
    r, v = RF(150.0), V(150.0)
    assert joined == pytest.approx(at_wp + r / v, abs=1e-3)
    omega = v / r
    chord = 2 * math.pi / 24
    climbing = int((at_wp + 100.0 / CIRCLE_VZ - joined) * omega / chord)  # 0.97 laps
    assert climbing >= 20
    for k in range(1, climbing + 1):  # every 15 deg while it climbs: a vertex on the circle
        t = joined + k * chord / omega
        p = profile.air.at([t])[0]
        bearing = k * chord  # from north (where it joined), clockwise
        np.testing.assert_allclose(p[:2] - c[:2], (r * math.sin(bearing),
                                                   r * math.cos(bearing)), atol=1e-6)
        assert p[2] == pytest.approx(start[2] + CIRCLE_VZ * (t - at_wp), abs=1e-6)
        mid = profile.air.at([t + chord / omega / 2])[0]  # between vertices: on the chord
        assert r * math.cos(chord / 2) - 1e-6 <= np.hypot(*(mid[:2] - c[:2])) <= r
    quarter = profile.air.at([joined + (math.pi / 2) / omega])[0]  # a quarter lap: east
    np.testing.assert_allclose(quarter[:2] - c[:2], (r, 0.0), atol=1e-6)


def test_rtl_flies_straight_home_to_rtl_altitude_and_circles_over_home():
    mission = _plane(_item(1, 16, 0.01, z=50.0), _item(2, 20))
    profile = flight_profile("p", mission, DEM, home_frame(mission))
    wp = _enu(mission, 0.01)
    at_wp = profile.air.t[3]
    np.testing.assert_allclose(profile.air.positions[3], wp, atol=1e-6)
    r = RF(50.0)  # the RTL circle's leg is proven from the 50 m it returns at
    tangent = math.sqrt(wp[1] ** 2 - r**2)  # 545 m to the circle over home
    assert profile.duration_s == pytest.approx(at_wp + tangent / V50, abs=1e-6)
    assert profile.ends_airborne and profile.hold_radius_m == pytest.approx(r + 30.0)
    np.testing.assert_allclose(profile.hold_centre, _enu(mission, *HOME, alt=100.0),
                               atol=1e-9)  # RTL_ALTITUDE 100 m over home
    # it climbs the 50 m at the banked rate on the way: level 14.7 s after the waypoint
    level = profile.air.at([at_wp + 50.0 / CIRCLE_VZ])[0]
    assert level[2] == pytest.approx(100.0, abs=0.05)


def test_a_landing_glides_at_the_ground_speed_to_touchdown_and_ends_on_the_ground():
    mission = _plane(_item(1, 16, 0.01, z=50.0), _item(2, 16, 0.02, z=50.0),
                     _item(3, 21, 0.025, z=0.0))
    profile = flight_profile("p", mission, DEM, home_frame(mission))
    down = _enu(mission, 0.025, alt=0.0)
    # straight north all the way: 2.76 km from home, the last 553 m gliding down 50 m (at
    # the speed at the touchdown's altitude)
    wp2 = _enu(mission, 0.02)
    glide = float(np.hypot(*(down[:2] - wp2[:2])))
    assert profile.duration_s == pytest.approx(
        TOP_S + (wp2[1] - LIFT_OFF_M - CLIMB_OUT_M) / V50 + glide / V(0.0), abs=1e-3)
    assert not profile.ends_airborne and profile.hold_radius_m == 0.0
    np.testing.assert_allclose(profile.air.positions[-1], down, atol=1e-6)
    np.testing.assert_allclose(profile.air.positions[-2], wp2, atol=1e-6)  # from waypoint 2
    gliding = profile.air.t[-1] - profile.air.t[-2]
    assert gliding == pytest.approx(glide / V(0.0), rel=1e-9)


def test_a_copter_flying_the_same_items_is_timed_as_before():
    # the figures flight_profile gave this mission before planes were timed
    items = (MissionItem(seq=0, frame=0, command=22, param1=10.0, z=50.0),
             *(MissionItem(seq=i, frame=0, command=c, x=lat_to_e7(lat), y=lon_to_e7(0.015),
                           z=60.0, param3=80.0)
               for i, (c, lat) in enumerate(((16, 0.01), (16, 0.04), (17, 0.04)), start=1)))
    copter = Mission(items, Home(lat_to_e7(0.005), lon_to_e7(0.015), 0.0), vehicle_type=2,
                     cruise_speed_m_s=12.0)
    profile = flight_profile("c", copter, DEM, home_frame(copter))
    np.testing.assert_allclose(profile.air.t, [0.0, 22.700000000466733, 72.42325462774262,
                                               352.511542768125], rtol=1e-12)
    assert profile.ends_airborne and profile.hold_radius_m == 0.0
    assert profile.hold_centre is None  # it hovers at its last point
    np.testing.assert_allclose(profile.air.positions[1][:2], 0.0, atol=1e-9)  # climbs in place


def _holding_pair(apart_m: float):
    """Two planes from homes 1.1 km apart, each circling for good at 100 m AMSL, their
    centres ``apart_m`` apart east-west."""
    east = apart_m / (111_319.49 * math.cos(math.radians(0.015)))
    a = _plane(_item(1, 17, 0.015, 0.0140, z=100.0, param3=R), home=(0.005, 0.010))
    b = _plane(_item(1, 17, 0.015, 0.0140 + east, z=100.0, param3=R), home=(0.005, 0.020))
    frame = fleet_frame([a, b])
    return [flight_profile("a", a, DEM, frame), flight_profile("b", b, DEM, frame)], frame


def test_two_planes_whose_holding_circles_come_within_the_minimum_are_in_conflict():
    # centres 250 m apart, well beyond the 100 m minimum: but the circles (80 m, flown at
    # 92 m at 100 m AMSL) come within 66 m, and the model holds them to 92 m + 30 m sway
    profiles, frame = _holding_pair(250.0)
    centres = [p.hold_centre for p in profiles]
    assert float(np.hypot(*(centres[1][:2] - centres[0][:2]))) == pytest.approx(250.0,
                                                                                 abs=0.5)
    schedule = schedule_fleet(profiles, SEP, frame)
    assert not schedule.feasible  # both hold for good: no departure hold can part them
    assert schedule.reason.startswith("b cannot be separated from a")
    pair, = schedule.pairs
    hold = RF(100.0) + 30.0
    assert pair.horizontal_m == pytest.approx(250.0 - 2 * hold, abs=0.5)
    assert not pair.separated(SEP)
    # brute force: points on the two circles (flown radius + sway) come that close
    ring = np.linspace(0, 2 * math.pi, 3601)
    pa = centres[0][:2] + hold * np.column_stack((np.sin(ring), np.cos(ring)))
    pb = centres[1][:2] + hold * np.column_stack((np.sin(ring), np.cos(ring)))
    closest = np.min(np.hypot(*(pa[:, None, :] - pb[None, :, :]).transpose(2, 0, 1)))
    assert closest == pytest.approx(pair.horizontal_m, abs=0.5)
    # the same pair held at their centres would have passed: the circle is what counts
    as_points = [dataclasses.replace(p, hold_radius_m=0.0) for p in profiles]
    assert schedule_fleet(as_points, SEP, frame).feasible


def test_holding_circles_farther_apart_than_the_minimum_need_no_hold():
    profiles, frame = _holding_pair(400.0)
    schedule = schedule_fleet(profiles, SEP, frame)
    assert schedule.feasible and schedule.delays_s == (0.0, 0.0)
    pair, = schedule.pairs
    assert pair.horizontal_m == pytest.approx(400.0 - 2 * (RF(100.0) + 30.0), abs=0.5)
    assert pair.separated(SEP)
