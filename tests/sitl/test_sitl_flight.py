"""Plan and fly against the real ArduPilot: ArduCopter SITL from ``../shared/sitl``.

``PlannerService.fly`` against SITL homed at the route's start: our DEM served to its terrain
requests, telemetry requested, ARM retried until the EKF is ready, GUIDED -> arm -> AUTO ->
MISSION_START, every item reached, the LAND ends in a disarm. A second connection (SITL's
SERIAL1, the plugin's ``flight_recorder``) records GLOBAL_POSITION_INT on its own, and the
flown track must keep the requested clearance above our DEM, less a tracking tolerance. In
the terrain frame the vehicle flies above its own terrain database, filled from our DEM:
``fly`` starts only once TERRAIN_CHECK finds it loaded, and the plan was judged on the
profile the vehicle flies over it.

The route is a 1.5 km valley floor on the default tile (the whole demo, which ends 780 m
below its start, is flown in test_sitl_terrain.py).
"""

from __future__ import annotations

import pytest

from gcs_planner.app import PlannerService
from gcs_planner.request import parse_request
from gcs_planner.terrain.default_tile import default_dem
from gcs_planner.testing import TRACKING_TOLERANCE_M, assert_flew_above

pytestmark = pytest.mark.sitl

CLEARANCE_M = 30.0
START, GOAL = (46.117, -29.93373), (46.11256, -29.91541)


def _request(frame: str):
    return parse_request({
        "route": {"start": {"lat": START[0], "lon": START[1], "alt_m": 40},
                  "goal": {"lat": GOAL[0], "lon": GOAL[1], "alt_m": 40}},
        "constraints": {"clearance_m": CLEARANCE_M},
        "planner": {"iterations": 150, "seed": 2},
        "mission": {"frame": frame, "speed_m_s": 12, "takeoff_alt_m": 40}})


@pytest.mark.parametrize("frame", ["amsl", "relative", "terrain"])
def test_plan_and_fly_lands_at_the_goal_above_the_clearance(frame, sitl_factory,
                                                           flight_recorder):
    service = PlannerService()
    result = service.plan(_request(frame))
    assert result.feasible, result.reason
    home = result.mission.home
    dem = default_dem()
    sitl = sitl_factory(home=home)
    recorder = flight_recorder(sitl.monitor)
    flown = service.fly(result, sitl.connection, timeout_s=15.0)
    flight = flown.flight
    assert flown.upload.verified
    # every item up to the LAND, which ArduPilot ends by disarming (no ITEM_REACHED for it)
    assert flight.reached[-1] >= len(result.mission.items) - 1
    assert flight.landed
    assert flight.min_agl_m >= CLEARANCE_M - TRACKING_TOLERANCE_M

    # the independent record: positions between the first and the last waypoint
    waypoints = [i.seq + 1 for i in result.mission.items if i.command == 16]
    en_route = recorder.track.between(waypoints[0], waypoints[-1])
    assert len(en_route) > 20
    assert_flew_above(en_route, dem, CLEARANCE_M - TRACKING_TOLERANCE_M)
