"""The flown path of a plane is what is proven: a ridge beside a leg, inside the width its
turns swing, makes the leg low although the line itself is clear; a copter's line is not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.mission import Home, Mission
from gcs_planner.mission.items import MissionItem, lat_to_e7, lon_to_e7
from gcs_planner.mission.legs import LegKind
from gcs_planner.mission.plane_track import plane_legs, plane_path
from gcs_planner.mission.track import mission_legs
from gcs_planner.terrain.dem import Dem, local_radii_m
from gcs_planner.vehicles.flight_limits import PlaneFlight

FLIGHT = PlaneFlight(airspeed_m_s=22.0, climb_m_s=5.0, sink_m_s=5.0, loiter_radius_m=80.0,
                     rtl_alt_m=100.0)
LAT0, LON0 = 0.05, 0.0  # the DEM's north-west post
STEP = 0.00005  # about 5.6 m


def _dem(ridge_east_m: float | None) -> Dem:
    """Flat ground at 0 m; a 100 m high north-south wall of one post column at
    ``ridge_east_m`` east of the leg (None: none)."""
    heights = np.zeros((1201, 1201))
    if ridge_east_m is not None:
        _, east = local_radii_m(0.02)
        col = round((0.015 + math.degrees(ridge_east_m / east) - LON0) / STEP)
        heights[400:800, col] = 100.0  # lat 0.03 to 0.01
    return Dem(heights, LAT0, LON0, STEP, STEP)


def _mission(vehicle_type: int) -> Mission:
    """Takeoff to 50 m, then north along lon 0.015 at 60 m, then circle."""
    def wp(seq, cmd, lat, z, **kw):
        return MissionItem(seq=seq, frame=0, command=cmd, x=lat_to_e7(lat),
                           y=lon_to_e7(0.015), z=z, **kw)
    items = (MissionItem(seq=0, frame=0, command=22, param1=10.0, z=50.0),
             wp(1, 16, 0.01, 60.0), wp(2, 16, 0.04, 60.0), wp(3, 17, 0.04, 60.0, param3=80.0))
    return Mission(items, Home(lat_to_e7(0.005), lon_to_e7(0.015), 0.0),
                   vehicle_type=vehicle_type, takeoff_heading_deg=0.0)


@pytest.mark.parametrize("east_m, low", [(6.0, True), (60.0, False)])
def test_a_ridge_within_the_sway_makes_the_plane_leg_low(east_m, low):
    dem = _dem(east_m)
    legs = plane_legs(_mission(1), dem, FLIGHT)
    route = [leg for leg in legs if leg.from_seq == 2]  # waypoint 1 -> waypoint 2 (wire)
    assert len(route) == 1
    # the leg is flown at 60 m less the lag of the climb to it (from the takeoff's 50 m)
    lowest = route[0].min_clearance_m
    if low:  # the 100 m wall lies within the leg's 10 m sway and 1 m extension... of 25 m
        assert lowest < -40.0
    else:
        assert 50.0 < lowest < 60.0


def test_a_copter_flying_the_same_line_does_not_see_the_ridge_beside_it():
    dem = _dem(6.0)
    copter = mission_legs(_mission(2), dem)
    assert min(leg.min_clearance_m for leg in copter if not leg.terminal) > 45.0


def test_the_plane_path_climbs_out_along_its_heading_and_circles():
    legs = plane_path(_mission(1), _dem(None), FLIGHT)
    assert legs[0].kind is LegKind.TAKEOFF
    north, _ = local_radii_m(0.005)
    run = math.radians(legs[0].end[0] - 0.005) * north
    assert run == pytest.approx(FLIGHT.takeoff_run_m(50.0), rel=1e-6)
    assert legs[-1].kind is LegKind.LOITER and len(legs[-1].pieces) == 24


def test_a_climbing_leg_is_proven_below_its_line_by_the_climb_lag():
    dem = _dem(None)
    items = list(_mission(1).items)
    items[2] = MissionItem(seq=2, frame=0, command=16, x=items[2].x, y=items[2].y, z=300.0)
    mission = Mission(tuple(items), _mission(1).home, vehicle_type=1, takeoff_heading_deg=0.0)
    leg = next(leg for leg in plane_legs(mission, dem, FLIGHT) if leg.from_seq == 2)
    # 240 m over about 3.3 km: 1.9 m/s at 26.2 m/s over the ground, lag 4 s -> 7.3 m low
    rate = 240.0 / leg.horizontal_m * FLIGHT.ground_speed_m_s
    assert 50.0 < leg.min_clearance_m < 60.0  # lowest at the start: the lag carried in
    ends = plane_path(mission, dem, FLIGHT)
    route = next(p for p in ends if p.from_seq == 2)
    assert route.pieces[-1][1][2] == pytest.approx(300.0 - FLIGHT.lag_s * rate, abs=1e-6)


@pytest.mark.parametrize("drop, low_at_start", [(10.0, True), (40.0, False)])
def test_a_small_descent_is_proven_at_its_lower_end_from_the_start(drop, low_at_start):
    """ArduPlane targets a descent of less than ALT_SLOPE_MIN at once: over 3.3 km from
    60 m to 50 m it is at 50 m long before the line gets there, so the whole leg is
    proven at 50 m; a larger descent is sloped along the leg, and proven on that line."""
    dem = _dem(None)
    items = list(_mission(1).items)
    items[1] = MissionItem(seq=1, frame=0, command=16, x=items[1].x, y=items[1].y,
                           z=50.0 + drop)
    items[2] = MissionItem(seq=2, frame=0, command=16, x=items[2].x, y=items[2].y, z=50.0)
    mission = Mission(tuple(items), _mission(1).home, vehicle_type=1, takeoff_heading_deg=0.0)
    route = next(p for p in plane_path(mission, dem, FLIGHT) if p.from_seq == 2)
    start_alt = route.pieces[0][0][2]
    end_alt = route.pieces[-1][1][2]
    assert end_alt <= 50.0 + 1e-6
    if low_at_start:  # the flown altitude sinks towards 50 m from the start
        assert start_alt <= 50.0 + 1e-6
    else:  # sloped: the bound starts near its upper end
        assert start_alt > 50.0 + drop / 2.0
