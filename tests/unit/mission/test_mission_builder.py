"""Builder: planned path -> takeoff, speed, waypoints, finish, in the chosen altitude frame."""

from __future__ import annotations

import math

import numpy as np
import pytest
from mission_samples import HOME, NODES, FlatGround, sample_mission

from gcs_planner.errors import InputError
from gcs_planner.mission import AltitudeFrame, BuildOptions, Finish, Firmware, build_mission


def test_default_mission_is_takeoff_speed_waypoints_land_in_amsl():
    mission = sample_mission()
    commands = [i.command for i in mission.items]
    assert commands == [22, 178, 16, 16, 16, 16, 21]
    takeoff, speed, *wps, land = mission.items
    assert (takeoff.frame, takeoff.x, takeoff.y, takeoff.z) == (0, 0, 0, 442.0)
    assert (speed.frame, speed.param1, speed.param2, speed.param3) == (2, 1.0, 8.5, -1.0)
    assert [w.z for w in wps] == list(NODES[:, 2])
    assert [w.x for w in wps] == [round(v * 1e7) for v in NODES[:, 0]]
    assert all(w.param2 == 2.0 and math.isnan(w.param4) and w.frame == 0 for w in wps)
    assert (land.x, land.y) == (wps[-1].x, wps[-1].y)
    assert [i.seq for i in mission.items] == list(range(7))
    assert mission.home == HOME


def test_altitudes_are_whole_centimetres_rounded_up_in_every_frame():
    nodes = NODES.copy()
    nodes[:, 2] = [450.001, 470.0, 480.07, 455.0000001]
    for frame in AltitudeFrame:
        mission = build_mission(nodes, HOME, BuildOptions(frame=frame, takeoff_alt_m=30.004),
                                terrain=FlatGround(400.0))
        offset = {AltitudeFrame.AMSL: 0.0, AltitudeFrame.RELATIVE: HOME.alt_amsl_m,
                  AltitudeFrame.TERRAIN: 400.0}[frame]
        wps = [i.z for i in mission.items if i.command == 16]
        assert all(z * 100 == pytest.approx(round(z * 100), abs=1e-6) for z in wps)
        assert all(0 <= z - (n - offset) < 0.01 for z, n in zip(wps, nodes[:, 2], strict=True))
        takeoff = mission.items[0].z - (HOME.alt_amsl_m if frame is AltitudeFrame.AMSL else 0)
        assert 30.004 <= takeoff + 1e-9 and takeoff < 30.004 + 0.01


def test_relative_frame_subtracts_home_altitude():
    mission = sample_mission(frame=AltitudeFrame.RELATIVE)
    wps = [i for i in mission.items if i.command == 16]
    assert [w.z for w in wps] == pytest.approx(list(NODES[:, 2] - 412.0), abs=1e-9)
    assert mission.items[0].z == 30.0 and mission.items[-1].z == 0.0


def test_terrain_frame_subtracts_the_ground_and_is_ardupilot_only():
    mission = build_mission(NODES, HOME, BuildOptions(frame=AltitudeFrame.TERRAIN),
                            terrain=FlatGround(400.0))
    wps = [i for i in mission.items if i.command == 16]
    assert [w.frame for w in wps] == [10] * 4
    assert [w.z for w in wps] == pytest.approx(list(NODES[:, 2] - 400.0))
    with pytest.raises(InputError, match="ArduPilot-only"):
        BuildOptions(frame=AltitudeFrame.TERRAIN, firmware=Firmware.PX4)
    with pytest.raises(InputError, match="needs ground heights"):
        build_mission(NODES, HOME, BuildOptions(frame=AltitudeFrame.TERRAIN))
    with pytest.raises(InputError, match="no ground height under path node 2"):
        build_mission(NODES, HOME, BuildOptions(frame=AltitudeFrame.TERRAIN),
                      terrain=FlatGround(400.0, void_north_of=46.52))


def test_px4_takeoff_carries_the_launch_position():
    takeoff = sample_mission(Firmware.PX4).items[0]
    assert (takeoff.x, takeoff.y) == (HOME.lat_e7, HOME.lon_e7)


def test_finish_choices():
    assert sample_mission(finish=Finish.RTL).items[-1].command == 20
    loiter = sample_mission(finish=Finish.LOITER).items[-1]
    assert (loiter.command, loiter.z, loiter.param4) == (17, NODES[-1, 2], 0.0)
    land = build_mission(NODES, HOME, BuildOptions(), terrain=FlatGround(401.5)).items[-1]
    assert land.z == 401.5


def test_land_ground_is_one_point_lookup_through_height_at():
    ground = FlatGround(401.5)
    build_mission(NODES, HOME, BuildOptions(), terrain=ground)
    assert ground.point_queries == [(NODES[-1, 0], NODES[-1, 1])]
    assert all(type(v) is float for v in ground.point_queries[0])


def test_bad_nodes_and_options_are_input_errors():
    with pytest.raises(InputError, match=r"\(n >= 2, 3\)"):
        build_mission(NODES[:1], HOME)
    with pytest.raises(InputError, match="latitude 95"):
        build_mission(np.array([[95.0, 6.0, 400.0], [46.0, 6.0, 400.0]]), HOME)
    with pytest.raises(InputError, match="takeoff_alt_m"):
        BuildOptions(takeoff_alt_m=0.0)
    with pytest.raises(InputError, match="must be finite"):
        build_mission(np.array([[46.0, 6.0, np.nan], [46.0, 6.0, 400.0]]), HOME)


def test_builder_does_not_modify_the_callers_nodes():
    nodes = NODES.copy()
    build_mission(nodes, HOME, BuildOptions(frame=AltitudeFrame.RELATIVE))
    assert np.array_equal(nodes, NODES)
