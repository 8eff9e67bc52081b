"""Plan and fly a plane over rising terrain against the real ArduPlane SITL.

``PlannerService.fly`` against ArduPlane SITL booted at the route's start, pointing along the
plan's takeoff heading (an operator lines the plane up so), our DEM served to its terrain
requests: MANUAL -> arm -> AUTO, NAV_TAKEOFF climbs out along the heading, a climbing circle
first where the terrain rises faster than the plane can climb, every waypoint, the loiter
over the goal. A second connection (SITL's SERIAL1) records positions and STATUSTEXT on its
own: no "Hit ground" after arming, the flown track keeps the clearance less 10 m over our
DEM away from the takeoff and the goal, and it ends circling within 250 m of the goal.
"""

from __future__ import annotations

import dataclasses
import math
import re
import time
from pathlib import Path
from typing import Any

import pytest

from gcs_planner.app import PlannerService
from gcs_planner.mission.builder import Finish
from gcs_planner.request import parse_request
from gcs_planner.terrain.dem import flat_distance_m
from gcs_planner.testing import TrackRecorder, assert_flew_above, sitl_home

pytestmark = pytest.mark.sitl

CLEARANCE_M = 30.0
DRAIN_S = 3.0  # wall seconds the watcher goes on after fly returns (30 s simulated)
TOLERANCE_M = 10.0  # issue 22: the flown track within clearance - 10 m of our DEM
SAMPLES = Path(__file__).resolve().parents[3] / "shared" / "terrain-samples"

ROUTES = {
    # default tile: a valley floor rising to its head, and a climb across the east ridges
    "valley": (None, (46.117, -29.93373), (46.11256, -29.91541)),
    "east ridges": (None, (46.12, -29.88), (46.155, -29.84)),
    # a real tile: up the flank of the Presidential Range (N44W072, SRTM)
    "presidential": ("N44W072.hgt", (44.25, -71.34), (44.28, -71.30)),
}


class _Watcher(TrackRecorder):
    """The recorder, also keeping every STATUSTEXT the vehicle sends."""

    def __init__(self, connection: str) -> None:
        super().__init__(connection)
        self.texts: list[str] = []
        self.heard: list[float] = []  # when each text came (time.monotonic())

    def on_message(self, msg: Any, now: float) -> None:
        if msg.get_type() == "STATUSTEXT":
            self.texts.append(msg.text)
            self.heard.append(now)
        super().on_message(msg, now)


def _fly_watched(service: PlannerService, result, sitl) -> tuple[Any, _Watcher]:
    """``service.fly`` on ``sitl``, watched by a second connection on its monitor port."""
    watcher = _Watcher(sitl.monitor)
    watcher.start()
    try:
        flown = service.fly(result, sitl.connection, timeout_s=15.0)
        time.sleep(DRAIN_S)  # a loaded machine's recorder may be behind: let it catch up
        return flown, watcher
    finally:
        watcher.close()


def _hits(texts: list[str]) -> list[str]:
    """"SIM Hit ground" after arming, except the plane settling on its wheels as its ground
    run begins (under 1 m/s, before it leaves the ground): SITL's ground there follows the
    served terrain grid, a few centimetres from the home altitude it booted at."""
    hits, rolling = [], False
    for text in texts:
        rolling = rolling or text.startswith("Triggered AUTO")
        if text.startswith("Takeoff complete"):
            rolling = False
        if "Hit ground" in text:
            speed = float(re.search(r"at ([0-9.]+) m/s", text).group(1))  # type: ignore[union-attr]
            if not (rolling and speed < 1.0):
                hits.append(text)
    return hits


def _touchdown(points, watcher: _Watcher):
    """(where the wheels met the ground, where the plane came to rest): the position when
    SITL said "SIM Hit ground" after the NAV_LAND began, or, when it touched too gently to
    say so, the first position after that within 0.7 m of the height it rests at (a plane
    floating in its flare stays 1-2 m up; it rolls on from there; the firmware's "Distance
    from LAND point" is to where it rests)."""
    rest = points[-1]
    landing = next(i for i, t in enumerate(watcher.texts) if t.endswith(" Land"))
    hits = [watcher.heard[i] for i in range(landing, len(watcher.texts))
            if "Hit ground" in watcher.texts[i]]
    if hits:
        return min(points, key=lambda p: abs(p.t_s - hits[0])), rest
    after = [p for p in points if p.t_s >= watcher.heard[landing]]
    return next(p for p in after if p.alt_amsl_m <= rest.alt_amsl_m + 0.7), rest


def _request(dem: str | None, start, goal):
    data: dict[str, Any] = {
        "route": {"start": {"lat": start[0], "lon": start[1], "alt_m": 40},
                  "goal": {"lat": goal[0], "lon": goal[1], "alt_m": 60}},
        "constraints": {"clearance_m": CLEARANCE_M},
        "planner": {"seed": 1},
        "mission": {"vehicle": "plane", "frame": "amsl"}}
    if dem is not None:
        if not (SAMPLES / dem).is_file():
            pytest.skip(f"{SAMPLES / dem} is absent (../shared is outside the repository)")
        data["terrain"] = {"dem": str(SAMPLES / dem)}
    return parse_request(data)


@pytest.mark.parametrize("route", sorted(ROUTES))
def test_a_plane_flies_over_rising_terrain_and_circles_at_the_goal(route, plane_factory):
    dem_name, start, goal = ROUTES[route]
    service = PlannerService()
    result = service.plan(_request(dem_name, start, goal))
    assert result.feasible, result.reason
    mission = result.mission
    assert mission.takeoff_heading_deg is not None
    sitl = plane_factory(home=sitl_home(mission.home, mission.takeoff_heading_deg))
    flown, watcher = _fly_watched(service, result, sitl)
    assert flown.upload.verified
    assert not _hits(watcher.texts), watcher.texts

    terrain = result.terrain
    points = [p for p in watcher.track.points if abs(p.lat_deg) > 1 or abs(p.lon_deg) > 1]
    home = mission.home
    run = 600.0  # the climb-out and its circle (takeoff run + WP_LOITER_RAD + sway)
    en_route = [p for p in points
                if flat_distance_m(home.lat_deg, home.lon_deg, p.lat_deg, p.lon_deg) > run
                and flat_distance_m(goal[0], goal[1], p.lat_deg, p.lon_deg) > 250.0]
    assert len(en_route) > 20
    low = assert_flew_above([(p.lat_deg, p.lon_deg, p.alt_amsl_m) for p in en_route], terrain,
                            CLEARANCE_M - TOLERANCE_M)
    print(f"{route}: lowest en-route {low:.1f} m above our DEM, {len(en_route)} points")
    # it ends circling the goal
    last = points[-20:]
    assert max(flat_distance_m(goal[0], goal[1], p.lat_deg, p.lon_deg) for p in last) < 250.0
    assert flown.flight.min_agl_m >= CLEARANCE_M - TOLERANCE_M or math.isnan(
        flown.flight.min_agl_m)


def test_a_plane_whose_parameters_climb_slower_is_refused_before_anything_is_sent(
        plane_factory):
    from gcs_planner.errors import InputError
    from gcs_planner.link import VehicleLink
    from gcs_planner.link.param_ops import set_param
    from gcs_planner.link.transaction import download_items

    dem_name, start, goal = ROUTES["valley"]
    service = PlannerService()
    result = service.plan(_request(dem_name, start, goal))
    assert result.feasible, result.reason
    mission = result.mission
    sitl = plane_factory(home=sitl_home(mission.home, mission.takeoff_heading_deg))
    with VehicleLink.open(sitl.connection) as link:
        link.wait_vehicle(5.0)
        set_param(link, "TECS_CLMB_MAX", 1.0)  # the operator's own change
    with pytest.raises(InputError) as err:
        service.fly(result, sitl.connection, timeout_s=15.0)
    assert "TECS_CLMB_MAX 1" in str(err.value) and "nothing was sent" in str(err.value)
    with VehicleLink.open(sitl.connection) as link:
        link.wait_vehicle(5.0)
        held = download_items(link)
    assert len(held) <= 1  # ArduPlane's home row only: no item of ours reached it


LANDINGS = {
    # N44W072 (SRTM): across the valleys west of the Presidential Range to a flat floor.
    "presidential": ("N44W072.hgt", (44.30, -71.70), (44.24, -71.62)),
    # The default tile: from a rough slope (the vehicle's terrain grid 4.2 m above our DEM at
    # home, so SITL's ground is 4.2 m below ours at the shelf) down to a flat shelf. Aiming
    # at our DEM's height it touched down 34 m and rested 54 m past the point; aiming at the
    # ground as the vehicle's terrain puts it, 2 m and 23 m.
    "shelf": (None, (46.13, -29.80), (46.12, -29.775)),
}


@pytest.mark.parametrize("route", sorted(LANDINGS))
def test_a_plane_lands_within_50_m_of_its_landing_point(route, plane_factory):
    from gcs_planner.link import VehicleLink
    from gcs_planner.link.param_ops import set_param

    dem_name, start, goal = LANDINGS[route]
    request = _request(dem_name, start, goal)
    request = dataclasses.replace(request, mission=dataclasses.replace(
        request.mission, finish=Finish.LAND))
    service = PlannerService()
    result = service.plan(request)
    assert result.feasible, result.reason
    mission = result.mission
    land = mission.items[-1]
    assert land.command == 21 and mission.items[-3].command == 189  # DO_LAND_START first
    sitl = plane_factory(home=sitl_home(mission.home, mission.takeoff_heading_deg))
    with VehicleLink.open(sitl.connection) as link:
        link.wait_vehicle(5.0)
        set_param(link, "RTL_AUTOLAND", 2)  # the operator's: DO_LAND_START needs it to arm
    flown, watcher = _fly_watched(service, result, sitl)
    assert flown.flight.landed
    points = [p for p in watcher.track.points if abs(p.lat_deg) > 1 or abs(p.lon_deg) > 1]
    touchdown, rest = _touchdown(points, watcher)
    down = flat_distance_m(land.lat_deg, land.lon_deg, touchdown.lat_deg, touchdown.lon_deg)
    off = flat_distance_m(land.lat_deg, land.lon_deg, rest.lat_deg, rest.lon_deg)
    print(f"{route}: touched down {down:.1f} m and came to rest {off:.1f} m from the landing "
          f"point; {[t for t in watcher.texts if 'Hit' in t or 'Land' in t]}")
    # where it came to rest, by the track (not the firmware's word); the touchdown is only
    # reported: without SITL's "Hit ground" its place is not known to better than the float
    assert off <= 50.0
    landing = next(i for i, t in enumerate(watcher.texts) if t.endswith(" Land"))
    assert not _hits(watcher.texts[:landing]), watcher.texts  # no contact before the glide
    en_route = [p for p in points
                if flat_distance_m(mission.home.lat_deg, mission.home.lon_deg, p.lat_deg,
                                   p.lon_deg) > 600.0
                and flat_distance_m(land.lat_deg, land.lon_deg, p.lat_deg, p.lon_deg) > 1000.0]
    assert_flew_above([(p.lat_deg, p.lon_deg, p.alt_amsl_m) for p in en_route],
                      result.terrain, CLEARANCE_M - TOLERANCE_M)
