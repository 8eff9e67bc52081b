"""A scripted flight test, as a gcs-planner user writes one.

Plan a 1.5 km route along a valley of the default tile (30 m clearance), fly it on our
simulator and on real ArduCopter SITL, record the flown track on a second connection to the
vehicle, and check the track against the DEM: never lower than the clearance (less what the
autopilot gives away while climbing and turning) between the first and the last waypoint,
and landed near the goal. Only the ``gcs_planner.testing`` plugin's fixtures and the
library are used; run it with ``pytest examples``.
"""

import pytest

from gcs_planner.app import PlannerService, PlanResult
from gcs_planner.mission.commands import NAV_WAYPOINT
from gcs_planner.request import parse_request
from gcs_planner.testing import (
    TRACKING_TOLERANCE_M,
    FlownTrack,
    TrackRecorder,
    assert_ended_near,
    assert_flew_above,
)

START, GOAL = (46.117, -29.93373), (46.11256, -29.91541)  # a valley floor of the default tile
CLEARANCE_M = 30.0
LANDED_WITHIN_M = 10.0


@pytest.fixture(scope="module")
def plan() -> PlanResult:
    """The route planned once for both flights (the default tile is the request's DEM)."""
    result = PlannerService().plan(parse_request({
        "route": {"start": {"lat": START[0], "lon": START[1], "alt_m": 40},
                  "goal": {"lat": GOAL[0], "lon": GOAL[1], "alt_m": 40}},
        "constraints": {"clearance_m": CLEARANCE_M},
        "planner": {"iterations": 150, "seed": 2},
        "mission": {"speed_m_s": 12, "takeoff_alt_m": 40}}))
    assert result.feasible, result.reason
    return result


def _en_route(track: FlownTrack, plan: PlanResult) -> FlownTrack:
    """The track from the first waypoint to the last (wire seq = item seq + 1, after home)."""
    waypoints = [item.seq + 1 for item in plan.mission.items if item.command == NAV_WAYPOINT]
    return track.between(waypoints[0], waypoints[-1])


def _check(recorder: TrackRecorder, plan: PlanResult) -> None:
    track = recorder.track
    en_route = _en_route(track, plan)
    assert len(en_route) > 20, f"only {len(en_route)} positions recorded en route"
    assert_flew_above(en_route, plan.terrain, CLEARANCE_M - TRACKING_TOLERANCE_M)
    assert_ended_near(track, GOAL[0], GOAL[1], LANDED_WITHIN_M)


def test_the_simulator_flies_the_route_above_the_terrain(plan, simulator, flight_recorder,
                                                          tmp_path):
    sim = simulator(home=plan.mission.home, terrain=plan.terrain, speedup=20)
    recorder = flight_recorder(sim.monitor)
    flown = PlannerService(backup_path=tmp_path / "backup.waypoints").fly(plan, sim.connection)
    assert flown.upload.verified and flown.flight.landed
    _check(recorder, plan)


def test_arducopter_sitl_flies_the_route_above_the_terrain(plan, sitl_factory, flight_recorder,
                                                            tmp_path):
    sitl = sitl_factory(home=plan.mission.home)  # skipped, saying why, without the binary
    recorder = flight_recorder(sitl.monitor)
    flown = PlannerService(backup_path=tmp_path / "backup.waypoints").fly(
        plan, sitl.connection, timeout_s=15.0)
    assert flown.upload.verified and flown.flight.landed
    _check(recorder, plan)
