"""Another ground station takes a flight over on purpose: ``mode rtl`` from ArduCopter SITL's
SERIAL2 while our ``fly`` flies a mission on SERIAL0 exits 0, the vehicle's next HEARTBEAT,
heard by an independent connection, says RTL, and the first ``fly`` ends naming the mode
change instead of waiting on. (That a second ground station is refused what would change the
flight, while the demo flies, is in test_sitl_terrain.py: one demo flight for both.)"""

from __future__ import annotations

import pytest

from gcs_planner.app import PlannerService
from gcs_planner.link.mav import mavutil
from gcs_planner.request import parse_request
from gcs_planner.testing import BackgroundCall, gcs_cli, wait_reached

pytestmark = pytest.mark.sitl

START, GOAL = (46.117, -29.93373), (46.11256, -29.91541)  # the 1.5 km valley floor


def test_mode_rtl_from_another_port_is_verified_by_the_next_heartbeat(tmp_path, sitl_factory,
                                                                      flight_recorder):
    service = PlannerService()
    result = service.plan(parse_request({
        "route": {"start": {"lat": START[0], "lon": START[1], "alt_m": 40},
                  "goal": {"lat": GOAL[0], "lon": GOAL[1], "alt_m": 40}},
        "planner": {"iterations": 150, "seed": 2},
        "mission": {"speed_m_s": 4, "takeoff_alt_m": 40}}))
    assert result.feasible, result.reason
    home = result.mission.home
    sitl = sitl_factory(home=home)
    recorder = flight_recorder(sitl.monitor)
    flight = BackgroundCall(lambda: service.fly(result, sitl.connection, timeout_s=15.0))
    flight.start()
    wait_reached(recorder, 3, flight=flight)
    done = gcs_cli("mode", "rtl", "--connect", sitl.third_port, "--gcs-sysid", "254",
                   cwd=tmp_path)
    # an independent listener on the port the command used (SERIAL1 is the recorder's)
    watch = mavutil.mavlink_connection(sitl.third_port, source_system=246)
    try:
        hb = watch.recv_match(type="HEARTBEAT", blocking=True, timeout=10)
        while hb is not None and hb.get_srcSystem() != 1:
            hb = watch.recv_match(type="HEARTBEAT", blocking=True, timeout=10)
    finally:
        watch.close()
    flight.join(120)
    assert done.returncode == 0, done.stderr
    assert "-> RTL (verified by HEARTBEAT)" in done.stdout
    assert hb is not None and hb.custom_mode == 6  # ArduCopter RTL
    # the first ``fly`` saw its mission mode left and said so, instead of waiting on
    assert flight.error is not None and "mode" in str(flight.error).lower()
