"""A second ground station on the vehicle's other port cannot take a flight over by accident.

ArduCopter SITL from ``../shared/sitl`` flies a mission from our ``fly`` on SERIAL0 while
``gcs-planner`` processes on SERIAL2 try ``fly``, ``upload`` and ``clear``: each exits 2 with
one line (our GCS id already on the link; with another id, the vehicle is armed), and the
first flight goes on to its end. ``status --json`` there says armed, with mode, position
and battery; ``mode rtl`` there exits 0 and the vehicle's next HEARTBEAT, heard by an independent
connection, says RTL.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from gcs_planner.geo import ceil_cm
from gcs_planner.mission import save_mission
from gcs_planner.mission.commands import NAV_WAYPOINT
from gcs_planner.request import parse_request
from gcs_planner.service import PlannerService
from gcs_planner.terrain.dem import local_radii_m

pytest_plugins = ("sitl",)
pytestmark = pytest.mark.sitl

ROOT = Path(__file__).resolve().parents[1]
START, GOAL = (46.117, -29.93373), (46.11256, -29.91541)  # the 1.5 km valley floor


def _request():
    return parse_request({
        "route": {"start": {"lat": START[0], "lon": START[1], "alt_m": 40},
                  "goal": {"lat": GOAL[0], "lon": GOAL[1], "alt_m": 40}},
        "planner": {"iterations": 150, "seed": 2},
        "mission": {"speed_m_s": 4, "takeoff_alt_m": 40}})


def _cli(*args: str, tmp: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "gcs_planner", *args], cwd=tmp,
                          capture_output=True, text=True, timeout=120,
                          env={"XDG_STATE_HOME": str(tmp / "state"), "PATH": "/usr/bin:/bin",
                               "HOME": str(tmp)})


def _second_port(sitl) -> str:
    return f"tcp:127.0.0.1:{sitl.port + 3}"  # SERIAL2


class _Flight(threading.Thread):
    """``PlannerService.fly`` on SERIAL0 in the background; its result or its error."""

    def __init__(self, service, result, connection):
        super().__init__(daemon=True)
        self.service, self.result, self.connection = service, result, connection
        self.flown = self.error = None

    def run(self):
        try:
            self.flown = self.service.fly(self.result, self.connection, timeout_s=15.0)
        except Exception as err:  # noqa: BLE001 - handed to the test thread
            self.error = err


def _wait_airborne(recorder, flight, seq: int, timeout_s: float = 120.0) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and flight.is_alive():
        if any(kind == "reached" and value >= seq for kind, value in recorder.events):
            return
        time.sleep(0.2)
    raise AssertionError(f"item {seq} not reached: {flight.error}")


def _planned():
    """The service, the valley route's plan, and a SITL (not started) homed at its start."""
    from sitl import arducopter

    service = PlannerService()
    result = service.plan(_request())
    assert result.feasible, result.reason
    home = result.mission.home
    sitl = arducopter(home=(home.lat_deg, home.lon_deg, ceil_cm(home.alt_amsl_m), 0))
    return service, result, sitl


def test_a_second_ground_station_is_refused_while_the_first_flies_to_the_goal(tmp_path):
    from sitl import recording

    service, result, running = _planned()
    request = tmp_path / "valley.toml"
    request.write_text(
        f'[route]\nstart = {{ lat = {START[0]}, lon = {START[1]}, alt_m = 40 }}\n'
        f'goal = {{ lat = {GOAL[0]}, lon = {GOAL[1]}, alt_m = 40 }}\n'
        '[planner]\niterations = 150\nseed = 2\n[mission]\nspeed_m_s = 4\n')
    mission = tmp_path / "m.waypoints"
    save_mission(result.mission, mission)
    with running as sitl, recording(sitl.monitor) as recorder:
        flight = _Flight(service, result, sitl.connection)
        flight.start()
        _wait_airborne(recorder, flight, 3)
        other = _second_port(sitl)
        same_id = _cli("fly", str(request), "--connect", other, "-q", tmp=tmp_path)
        refused = {name: _cli(*args, "--connect", other, "--gcs-sysid", "254", "-q",
                              tmp=tmp_path)
                   for name, args in (("fly", ("fly", str(request))),
                                      ("upload", ("upload", str(mission))),
                                      ("clear", ("clear",)))}
        status = _cli("status", "--connect", other, "--gcs-sysid", "254", "--json",
                      tmp=tmp_path)
        flight.join(300)
    assert flight.error is None, flight.error
    assert same_id.returncode == 2, same_id.stderr
    line = same_id.stderr.strip().splitlines()[-1]
    assert "'gcs id'" in line and "system id 255" in line
    for name, done in refused.items():
        assert done.returncode == 2, (name, done.stderr)
        last = done.stderr.strip().splitlines()[-1]
        assert "'armed'" in last and "ARMED in AUTO" in last and "nothing was sent" in last, \
            (name, last)
    state = json.loads(status.stdout)
    assert status.returncode == 0 and state["armed"] is True and state["mode"] == "AUTO"
    assert state["lat_deg"] is not None and state["alt_amsl_m"] > 0
    assert state["battery_pct"] is not None
    assert 255 in state["other_gcs"]
    # the first flight was not disturbed: every item flown, landed at the goal
    flown = flight.flown
    assert flown.upload.verified and flown.flight.landed
    end = flown.flight.positions[-1]
    north, east = local_radii_m(GOAL[0])
    away = math.hypot(math.radians(end.lat_deg - GOAL[0]) * north,
                      math.radians(end.lon_deg - GOAL[1]) * east)
    assert away < 10.0
    waypoints = [i.seq + 1 for i in result.mission.items if i.command == NAV_WAYPOINT]
    assert recorder.between(waypoints[0], waypoints[-1])


def test_mode_rtl_from_another_port_is_verified_by_the_next_heartbeat(tmp_path):
    from sitl import recording

    from gcs_planner.link.mav import mavutil

    service, result, running = _planned()
    with running as sitl, recording(sitl.monitor) as recorder:
        flight = _Flight(service, result, sitl.connection)
        flight.start()
        _wait_airborne(recorder, flight, 3)
        done = _cli("mode", "rtl", "--connect", _second_port(sitl), "--gcs-sysid", "254",
                    tmp=tmp_path)
        # an independent listener on the port the command used (SERIAL1 is the recorder's)
        watch = mavutil.mavlink_connection(_second_port(sitl), source_system=246)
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
