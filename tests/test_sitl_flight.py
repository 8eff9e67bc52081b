"""Plan and fly against the real ArduPilot: ArduCopter SITL from ``../shared/sitl``.

``PlannerService.fly`` against SITL homed at the route's start: telemetry requested, ARM
retried until the EKF is ready, GUIDED -> arm -> AUTO -> MISSION_START, every item reached,
the LAND ends in a disarm. A second connection (SITL's SERIAL1) records GLOBAL_POSITION_INT
on its own, and the flown track must keep the requested clearance above our DEM, less a
tracking tolerance.

SITL's own ground is flat at the home altitude, so the route is one whose planned path stays
above the launch point (a valley floor on the default tile, 1.5 km): a mission that descends
below its launch height (``missions/demo.toml`` ends 780 m lower) leaves SITL's copter on its
flat ground, short of the waypoint, for good (measured: stuck at seq 22 of 26).
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

from gcs_planner.geo import ceil_cm
from gcs_planner.link.mav import mavutil
from gcs_planner.request import parse_request
from gcs_planner.service import PlannerService
from gcs_planner.terrain.default_tile import default_dem

pytest_plugins = ("sitl",)
pytestmark = pytest.mark.sitl

CLEARANCE_M = 30.0
TRACKING_TOLERANCE_M = 5.0  # ArduCopter's altitude tracking in SITL, climbing and turning
START, GOAL = (46.117, -29.93373), (46.11256, -29.91541)


def _request(frame: str):
    return parse_request({
        "route": {"start": {"lat": START[0], "lon": START[1], "alt_m": 40},
                  "goal": {"lat": GOAL[0], "lon": GOAL[1], "alt_m": 40}},
        "constraints": {"clearance_m": CLEARANCE_M},
        "planner": {"iterations": 150, "seed": 2},
        "mission": {"frame": frame, "speed_m_s": 12, "takeoff_alt_m": 40}})


class _Recorder(threading.Thread):
    """GLOBAL_POSITION_INT and MISSION_ITEM_REACHED from a second connection to the vehicle."""

    def __init__(self, connection: str) -> None:
        super().__init__(daemon=True)
        self.conn = mavutil.mavlink_connection(connection, source_system=245)
        self.stop = threading.Event()
        self.events: list[tuple[str, object]] = []

    def run(self) -> None:
        asked = False
        while not self.stop.is_set():
            msg = self.conn.recv_match(blocking=True, timeout=0.2)
            if msg is None:
                continue
            kind = msg.get_type()
            if kind == "HEARTBEAT" and not asked:
                self.conn.mav.request_data_stream_send(msg.get_srcSystem(),
                                                       msg.get_srcComponent(), 6, 5, 1)
                asked = True
            elif kind == "GLOBAL_POSITION_INT":
                self.events.append(("pos", (msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000)))
            elif kind == "MISSION_ITEM_REACHED":
                self.events.append(("reached", msg.seq))
        self.conn.close()


@pytest.mark.parametrize("frame", ["amsl", "relative"])
def test_plan_and_fly_lands_at_the_goal_above_the_clearance(frame):
    from sitl import arducopter

    service = PlannerService()
    result = service.plan(_request(frame))
    assert result.feasible, result.reason
    home = result.mission.home
    dem = default_dem()
    with arducopter(home=(home.lat_deg, home.lon_deg, ceil_cm(home.alt_amsl_m), 0)) as sitl:
        recorder = _Recorder(sitl.monitor)
        recorder.start()
        try:
            flown = service.fly(result, sitl.connection, timeout_s=15.0)
        finally:
            recorder.stop.set()
            recorder.join(5.0)
    flight = flown.flight
    assert flown.upload.verified
    # every item up to the LAND, which ArduPilot ends by disarming (no ITEM_REACHED for it)
    assert flight.reached[-1] >= len(result.mission.items) - 1
    assert flight.landed
    assert flight.min_agl_m >= CLEARANCE_M - TRACKING_TOLERANCE_M

    # the independent record: positions between the first and the last waypoint
    waypoints = [i.seq + 1 for i in result.mission.items if i.command == 16]
    en_route, flying = [], False
    for kind, value in recorder.events:
        if kind == "reached":
            if value == waypoints[-1]:
                break
            flying = flying or value == waypoints[0]
        elif flying:
            en_route.append(value)
    assert len(en_route) > 20
    p = np.array(en_route)
    agl = p[:, 2] - dem.height(p[:, 0], p[:, 1])
    assert agl.min() >= CLEARANCE_M - TRACKING_TOLERANCE_M, agl.min()
