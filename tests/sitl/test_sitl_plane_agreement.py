"""Our simulator's fixed wing against ArduPlane SITL on the same plane plan (issue 22 point 5).

The "valley" route of test_sitl_plane.py (default tile, clearance 30 m, seed 1) is flown by
``PlannerService.fly`` on ArduPlane SITL (booted pointing along the takeoff heading) and on
our simulator (``SimConfig.heading_deg`` the same), SITL recorded on its second port by a
``TrackRecorder`` (receive times x the speedup: simulated seconds), ours by its own track
(every physics step, in simulated time), both counted from the takeoff roll (the first
position 2 m from home). Compared: the time and altitude at each item both report reached,
and the horizontal track.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest

from gcs_planner.app import PlannerService
from gcs_planner.link.sim import ARDUPILOT, SimConfig, airframe_type
from gcs_planner.request import parse_request
from gcs_planner.terrain.dem import flat_distance_m
from gcs_planner.testing import RunningSim, TrackRecorder, recording, run_simulator, sitl_home
from gcs_planner.testing.track import FlownTrack, ItemReached, TrackEvent, TrackPoint

pytestmark = pytest.mark.sitl

SITL_SPEEDUP = 10.0
SIM_SPEEDUP = 20.0
ROLL_M = 2.0  # the takeoff roll has begun: the clocks of both flights start here

TIME_TOL_S = 10.0
"""Each item reached within 10 simulated s of SITL (measured: takeoff +0.8 s, the climbing
circle's exit and every waypoint after it +3.1..3.7 s, the goal's circle +0.9 s). Less than
half a loiter circle (26 s at 97 m, 23.4 m/s): a NAV_LOITER_TO_ALT that left a circle early
or late would fail."""
ALT_TOL_M = 5.0
"""Altitude when each item is reached within 5 m (measured 0.1-0.4 m): ArduPlane ends a
NAV_LOITER_TO_ALT once within 5 m of its altitude, so this is the figure SITL itself rounds
to."""
TRACK_TOL_M = 75.0
"""Every simulator position within 75 m of SITL's track, and every SITL position within 75 m
of ours. Measured 43 m with waypoints reached within 2 m, 55-61 m over three runs since the
waypoints are reached within WP_RADIUS (as the plane's path is proven): the worst is where a
circle is joined (we join it at the tangent, L1 cuts inside it or swings out on its first
turn); legs and circles agree within about 15 m. The run-to-run spread is about 5 m."""


class _SimClock(TrackRecorder):
    """A recorder whose receive times are simulated seconds (wall time x speedup)."""

    def __init__(self, connection: str, speedup: float, rate_hz: int) -> None:
        super().__init__(connection, rate_hz=rate_hz)
        self.speedup = speedup

    def on_message(self, msg: Any, now: float) -> None:
        super().on_message(msg, now * self.speedup)


def _request():
    return parse_request({
        "route": {"start": {"lat": 46.117, "lon": -29.93373, "alt_m": 40},
                  "goal": {"lat": 46.11256, "lon": -29.91541, "alt_m": 60}},
        "constraints": {"clearance_m": 30.0}, "planner": {"seed": 1},
        "mission": {"vehicle": "plane", "frame": "amsl"}})


def _fly(service: PlannerService, result, connection: str, monitor: str, speedup: float,
         rate_hz: int) -> FlownTrack:
    with recording(monitor, lambda c: _SimClock(c, speedup, rate_hz)) as recorder:  # type: ignore[arg-type]
        flown = service.fly(result, connection, timeout_s=15.0)
    assert flown.upload is not None and flown.upload.verified
    return recorder.track


def _from_roll(track: FlownTrack, home) -> tuple[list[TrackPoint], dict[int, float]]:
    """Positions and first reach time per seq, times from the takeoff roll."""
    points = [p for p in track.points if abs(p.lat_deg) > 1 or abs(p.lon_deg) > 1]
    t0 = next(p.t_s for p in points if flat_distance_m(
        home.lat_deg, home.lon_deg, p.lat_deg, p.lon_deg) > ROLL_M)
    moved = [TrackPoint(p.lat_deg, p.lon_deg, p.alt_amsl_m, p.t_s - t0) for p in points]
    reached: dict[int, float] = {}
    for e in track.events:
        if isinstance(e, ItemReached) and e.seq not in reached and e.t_s >= t0:
            reached[e.seq] = e.t_s - t0
    return moved, reached


def _sim_flight(sim: RunningSim, home, last_seq: int) -> tuple[list[TrackPoint],
                                                               dict[int, float]]:
    """Our vehicle's own track (every physics step, in simulated time) once it has gone past
    ``last_seq`` (SITL's last item reached), or 30 s from now; times from the takeoff roll."""
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        with sim.server.lock:
            if sim.vehicle.flight.seq > last_seq:
                break
        time.sleep(0.05)
    with sim.server.lock:
        samples = list(sim.vehicle.flight.track)
    events: list[TrackEvent] = []
    for before, sample in zip(samples, samples[1:], strict=False):
        events.append(TrackPoint(sample.lat_deg, sample.lon_deg, sample.alt_amsl_m, sample.t_s))
        events += [ItemReached(seq, sample.t_s) for seq in range(before.seq, sample.seq)]
    return _from_roll(FlownTrack(tuple(events)), home)


def _alt_at(points: list[TrackPoint], t_s: float) -> float:
    return min(points, key=lambda p: abs(p.t_s - t_s)).alt_amsl_m


def _farthest(a: list[TrackPoint], b: list[TrackPoint], home) -> float:
    """The largest horizontal distance from a position of ``a`` to the nearest of ``b``."""
    lat0, cos0 = home.lat_deg, math.cos(math.radians(home.lat_deg))

    def xy(ps: list[TrackPoint]) -> np.ndarray:
        return np.array([((p.lat_deg - lat0) * 111_319.49,
                          (p.lon_deg - home.lon_deg) * 111_319.49 * cos0) for p in ps])

    pa, pb = xy(a), xy(b)
    return float(max(np.hypot(*(pb - q).T).min() for q in pa))


def test_our_plane_flies_the_valley_route_as_arduplane_sitl(plane_factory):
    service = PlannerService()
    result = service.plan(_request())
    assert result.feasible, result.reason
    mission = result.mission
    heading = mission.takeoff_heading_deg
    assert heading is not None
    sitl = plane_factory(home=sitl_home(mission.home, heading), speedup=SITL_SPEEDUP)
    sitl_track = _fly(service, result, sitl.connection, sitl.monitor, SITL_SPEEDUP, 10)
    config = SimConfig(profile=ARDUPILOT, mav_type=airframe_type("fixed_wing"),
                       home=mission.home, heading_deg=heading, terrain=result.terrain,
                       speedup=SIM_SPEEDUP)
    home = mission.home
    sitl_points, sitl_reached = _from_roll(sitl_track, home)
    with run_simulator(config) as sim:
        assert sim.monitor is not None
        _fly(service, result, sim.connection, sim.monitor, SIM_SPEEDUP, 50)
        sim_points, sim_reached = _sim_flight(sim, home, max(sitl_reached))

    common = sorted(set(sitl_reached) & set(sim_reached))
    waypoints = [i + 1 for i, item in enumerate(mission.items) if item.command == 16]
    assert set(waypoints) <= set(common), (sitl_reached, sim_reached)
    for seq in common:
        t_sitl, t_sim = sitl_reached[seq], sim_reached[seq]
        print(f"seq {seq}: SITL {t_sitl:6.1f} s {_alt_at(sitl_points, t_sitl):6.1f} m, ours "
              f"{t_sim:6.1f} s {_alt_at(sim_points, t_sim):6.1f} m")
        assert abs(t_sim - t_sitl) <= TIME_TOL_S, seq
        assert abs(_alt_at(sim_points, t_sim) - _alt_at(sitl_points, t_sitl)) <= ALT_TOL_M, seq
    end = min(sitl_points[-1].t_s, sim_points[-1].t_s)  # both still flying
    ours = [p for p in sim_points if 0.0 <= p.t_s <= end]
    theirs = [p for p in sitl_points if 0.0 <= p.t_s <= end]
    apart = (_farthest(ours, theirs, home), _farthest(theirs, ours, home))
    print(f"track: ours to SITL's {apart[0]:.1f} m, SITL's to ours {apart[1]:.1f} m")
    assert max(apart) <= TRACK_TOL_M
