"""Our DEM served to the real ArduPilot (ArduCopter SITL from ``../shared/sitl``).

ArduCopter asks the ground station for terrain (TERRAIN_ENABLE 1, TERRAIN_SPACING 100 by
default) once it has a position and its terrain folder lacks the area, and SITL's simulated
ground follows that database (``SIM_Aircraft::ground_height_difference``, SIM_TERRAIN 1 by
default): without it the ground is flat at the home altitude and ``missions/demo.toml``,
which ends 780 m below its start, stalls mid-route. Served, SITL lands at the goal.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gcs_planner.app import PlannerService
from gcs_planner.app.vehicle import Connection, open_vehicle
from gcs_planner.link.vehicle_terrain import require_vehicle_terrain
from gcs_planner.mission import save_mission
from gcs_planner.mission.commands import FRAME_TERRAIN, NAV_WAYPOINT
from gcs_planner.mission.items import MissionItem
from gcs_planner.request import load_request
from gcs_planner.terrain.default_tile import default_dem
from gcs_planner.testing import (
    TRACKING_TOLERANCE_M,
    BackgroundCall,
    arducopter,
    assert_ended_near,
    assert_flew_above,
    gcs_cli,
    recording,
    wait_reached,
)

pytestmark = pytest.mark.sitl

DEMO = Path(__file__).resolve().parents[2] / "missions" / "demo.toml"


def test_served_default_tile_leaves_nothing_pending(sitl):
    dem = default_dem()
    # terrain-frame points over the tile, 3 km apart (no upload needed for TERRAIN_CHECK)
    items = tuple(MissionItem(seq=k, frame=FRAME_TERRAIN, command=NAV_WAYPOINT,
                              x=460_600_000 + 130_000 * k, y=-299_400_000 + 100_000 * k,
                              z=40.0) for k in range(1, 4))
    serving: list = []
    with open_vehicle(Connection(sitl.connection), terrain=dem,
                      on_terrain=serving.append) as link:
        check = require_vehicle_terrain(link, items, timeout_s=60.0)
        stats = serving[0].stats()
    assert check.points >= 3 and check.pending == 0 and check.loaded >= 56
    # (the vehicle goes on asking for the grids around it, so its later reports may show
    # new blocks pending: the gate above is what was asked)
    assert stats.requests >= 1 and stats.blocks >= 56 and stats.unavailable == 0


def test_fly_demo_lands_at_the_goal_above_the_clearance(sitl_demo):
    result, flown, track, _ = sitl_demo
    flight = flown.flight
    assert flown.upload.verified
    assert flight.landed
    assert flight.reached[-1] >= len(result.mission.items) - 1
    goal = result.request.goal
    end = flight.positions[-1]
    assert_ended_near([(end.lat_deg, end.lon_deg, end.alt_amsl_m)], goal.lat, goal.lon, 10.0)
    assert end.alt_amsl_m < 700.0  # on the ground at the goal, 780 m below the start

    clearance = result.request.limits.clearance_m
    assert flight.min_agl_m >= clearance - TRACKING_TOLERANCE_M
    assert len(track) > 20
    assert_flew_above(track, default_dem(), clearance - TRACKING_TOLERANCE_M)


@pytest.fixture(scope="module")
def sitl_demo(tmp_path_factory, sitl_dir):
    """The demo flown by ``PlannerService.fly`` on SERIAL0, recorded on SERIAL1; while it
    flies, another ground station on SERIAL2 tries ``fly`` (our GCS id, then another),
    ``upload`` and ``clear``, and reads ``status --json``: what each returned."""
    service = PlannerService()
    result = service.plan(load_request(DEMO))
    assert result.feasible, result.reason
    home = result.mission.home
    tmp = tmp_path_factory.mktemp("second-gcs")
    request = tmp / "demo.toml"
    request.write_text(DEMO.read_text())
    mission = tmp / "demo.waypoints"
    save_mission(result.mission, mission)
    with arducopter(home, sitl_dir=sitl_dir) as s, recording(s.monitor) as recorder:
        flight = BackgroundCall(lambda: service.fly(result, s.connection, timeout_s=15.0))
        flight.start()
        wait_reached(recorder, 3, flight=flight)
        other = ["--connect", s.third_port, "-q"]
        tries = {"fly, our id": gcs_cli("fly", str(request), *other, cwd=tmp)}
        for name, args in (("fly", ("fly", str(request))), ("upload", ("upload", str(mission))),
                           ("clear", ("clear",)), ("status", ("status", "--json"))):
            tries[name] = gcs_cli(*args, *other, "--gcs-sysid", "254", cwd=tmp)
        flight.join(600)
    assert flight.error is None, flight.error
    waypoints = [i.seq + 1 for i in result.mission.items if i.command == NAV_WAYPOINT]
    yield result, flight.result, recorder.track.between(waypoints[0], waypoints[-1]), tries


def test_a_second_ground_station_is_refused_while_the_demo_flies(sitl_demo):
    *_, tries = sitl_demo
    same_id = tries.pop("fly, our id")
    line = same_id.stderr.strip().splitlines()[-1]
    assert same_id.returncode == 2 and "'gcs id'" in line and "system id 255" in line, line
    status = tries.pop("status")
    state = json.loads(status.stdout)
    assert status.returncode == 0 and state["armed"] is True and state["mode"] == "AUTO"
    assert state["lat_deg"] is not None and state["alt_amsl_m"] > 0
    assert state["battery_pct"] is not None and 255 in state["other_gcs"]
    for name, done in tries.items():
        last = done.stderr.strip().splitlines()[-1]
        assert done.returncode == 2, (name, done.stderr)
        assert "'armed'" in last and "ARMED in AUTO" in last and "nothing was sent" in last, \
            (name, last)
