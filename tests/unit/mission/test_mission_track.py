"""Flight track: AMSL per vertex, takeoff over home, land approach, RTL; leg clearance."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from mission_samples import (
    HOME,
    NODES,
    RIDGE_HOME,
    RIDGE_LON,
    FlatGround,
    ridge_dem,
    ridge_mission,
    sample_mission,
)
from shared_data import MAVLINK_EXAMPLES as EXAMPLES

from gcs_planner.errors import InputError
from gcs_planner.mission import AltitudeFrame, BuildOptions, Firmware, build_mission
from gcs_planner.mission.files import load_mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.track import flight_track, mission_clearance, track_array


def test_track_climbs_over_home_then_follows_the_nodes_and_approaches_land_level():
    track = flight_track(sample_mission())
    assert (track[0].lat_deg, track[0].lon_deg, track[0].alt_amsl_m) == (
        HOME.lat_deg, HOME.lon_deg, 442.0)
    assert [p.alt_amsl_m for p in track[1:5]] == list(NODES[:, 2])
    assert track[-1].command == 21 and track[-1].alt_amsl_m == NODES[-1, 2]


def test_relative_and_amsl_missions_fly_the_same_track():
    a = track_array(flight_track(sample_mission()))
    b = track_array(flight_track(sample_mission(frame=AltitudeFrame.RELATIVE)))
    assert a == pytest.approx(b, abs=1e-9)


def test_rtl_returns_home_at_the_current_altitude():
    track = flight_track(ridge_mission())
    assert track[-1].command == 20
    assert (track[-1].lat_deg, track[-1].lon_deg, track[-1].alt_amsl_m) == (46.5, 6.5, 500.0)


def test_relative_altitude_without_home_is_an_input_error():
    path = EXAMPLES / "example.waypoints"
    if not path.exists():
        pytest.skip(f"shared example missing: {path}")
    mission = dataclasses.replace(load_mission(path), home=None)
    with pytest.raises(InputError, match="relative to home but the mission has no home"):
        flight_track(mission)


def test_terrain_frame_without_ground_data_is_unknown_altitude():
    base = ridge_mission()
    items = tuple(dataclasses.replace(i, frame=10, z=100.0) if i.command == 16 else i
                  for i in base.items)
    mission = dataclasses.replace(base, items=items)
    assert math.isnan(flight_track(mission)[1].alt_amsl_m)
    assert flight_track(mission, ridge_dem())[1].alt_amsl_m == pytest.approx(500.0, abs=0.01)
    with pytest.raises(InputError, match="no ground height"):
        track_array(flight_track(mission))


@pytest.mark.parametrize(("firmware", "wire"), [(Firmware.ARDUPILOT, 1), (Firmware.PX4, 0)])
def test_track_errors_name_the_item_by_wire_seq(firmware, wire):
    relative = sample_mission(firmware, frame=AltitudeFrame.RELATIVE)
    with pytest.raises(InputError, match=rf"^field .home.: item {wire} is relative to home"):
        flight_track(dataclasses.replace(relative, home=None))
    assert [p.wire_seq - p.seq for p in flight_track(relative)] == [wire] * 6


def test_unknown_altitude_error_names_the_wire_seq():
    base = ridge_mission()
    items = tuple(dataclasses.replace(i, frame=10, z=100.0) if i.command == 16 else i
                  for i in base.items)
    track = flight_track(dataclasses.replace(base, items=items))
    with pytest.raises(InputError, match=r"^field 'terrain': item 3 NAV_WAYPOINT: altitude"):
        track_array(track)


def test_terrain_frame_items_look_up_one_point_each_through_height_at():
    base = ridge_mission()
    items = tuple(dataclasses.replace(i, frame=10, z=100.0) if i.command == 16 else i
                  for i in base.items)
    ground = FlatGround(380.0)
    track = flight_track(dataclasses.replace(base, items=items), ground)
    assert [p.alt_amsl_m for p in track[1:3]] == [480.0, 480.0]
    assert ground.point_queries == [(p.lat_deg, p.lon_deg) for p in track[1:3]]


def test_clearance_catches_a_leg_through_a_ridge_with_safe_end_points():
    legs, clearance = mission_clearance(ridge_mission(), ridge_dem())
    crossing = [i for i, leg in enumerate(legs)
                if leg.end.command == 16 and leg.end.lon_deg == 6.56]
    assert len(crossing) == 1
    leg = clearance.leg(crossing[0])
    assert leg.min_clearance_m == pytest.approx(-150.0, abs=1e-6)  # exact: the crest
    assert leg.min_lon == pytest.approx(RIDGE_LON, abs=0.001)
    assert clearance.violations(10.0)[crossing[0]]
    _, high = mission_clearance(ridge_mission(700.0), ridge_dem())
    assert not high.violations(10.0).any()


def test_a_do_jump_back_is_a_flown_leg_and_is_judged():
    # Up over the ridge at 700 m, down to 500 m beyond it, then DO_JUMP back to the first
    # waypoint: that leg crosses the 650 m crest at 500 m (review finding: ``check`` used to
    # call such a mission safe, as it never looked at the jump).
    nodes = np.array([[46.50, 6.50, 500.0], [46.50, RIDGE_LON, 700.0], [46.50, 6.56, 500.0]])
    base = build_mission(nodes, RIDGE_HOME, BuildOptions(takeoff_alt_m=100.0))
    *body, land = base.items
    jump = MissionItem(seq=len(body), frame=2, command=177, param1=2.0, param2=3.0)
    mission = dataclasses.replace(base, items=(*body, jump,
                                               dataclasses.replace(land, seq=len(body) + 1)))
    legs, clearance = mission_clearance(mission, ridge_dem())
    jumps = [i for i, leg in enumerate(legs) if leg.jump]
    assert len(jumps) == 1 and (legs[jumps[0]].start.seq, legs[jumps[0]].end.seq) == (4, 2)
    assert not clearance.terminal[jumps[0]]
    bad = clearance.violations(10.0)
    assert bad[jumps[0]] and clearance.min_clearance_m[jumps[0]] < -100.0
    assert not bad[[i for i in range(len(legs)) if i != jumps[0]]].any()
    never = dataclasses.replace(mission, items=tuple(
        dataclasses.replace(i, param2=0.0) if i.command == 177 else i for i in mission.items))
    assert not any(leg.jump for leg in mission_clearance(never, ridge_dem())[0])
