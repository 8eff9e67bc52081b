"""The transit from where the vehicle is to the mission's first item, judged exactly."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.app.plan import PlannerService
from gcs_planner.mission import Home
from gcs_planner.mission.transit import judge_transit
from gcs_planner.mission.wire import to_vehicle_items
from gcs_planner.request import parse_request
from gcs_planner.terrain.clearance import leg_clearance
from gcs_planner.terrain.default_tile import default_dem

DEM = default_dem()


@pytest.fixture(scope="module")
def demo():
    request = parse_request({
        "route": {"start": {"lat": 46.06, "lon": -29.94, "alt_m": 40},
                  "goal": {"lat": 46.1, "lon": -29.9, "alt_m": 40}},
        "planner": {"iterations": 60, "seed": 1},
        "mission": {"takeoff_alt_m": 40}})
    result = PlannerService().plan(request)
    assert result.feasible, result.reason
    return result


def _ground(lat: float, lon: float) -> float:
    return float(DEM.height_at(lat, lon))


def test_a_vehicle_at_the_start_climbs_where_it_stands_and_is_safe(demo):
    items = to_vehicle_items(demo.mission)
    home = demo.mission.home
    t = judge_transit(items, (home.lat_deg, home.lon_deg, home.alt_amsl_m), home, DEM,
                      in_air=False, required_m=30.0)
    assert t.safe
    assert all(leg.kind == "climb" for leg in t.legs)
    assert t.legs[0].min_clearance_m == pytest.approx(40.0, abs=0.01)


def test_a_transit_through_a_hill_is_unsafe_with_its_exact_lowest_clearance(demo):
    items = to_vehicle_items(demo.mission)
    first = next(i for i in items if i.seq > 1 and i.command == 16)
    # stand 6.7 km north, beyond the mountains, on the ground: climb to the takeoff's
    # absolute altitude, then fly straight to the first waypoint through the range
    lat, lon = 46.12, -29.94
    here = (lat, lon, _ground(lat, lon))
    t = judge_transit(items, here, Home.from_deg(lat, lon, here[2]), DEM, in_air=False,
                      required_m=30.0)
    leg = t.lowest
    assert leg is not None and leg.kind == "transit" and leg.to_seq == first.seq
    # an independent check of the same straight leg: the planner's exact leg clearance, and a
    # dense sample of the DEM (never below the exact minimum, within a few cm of it)
    start, end = t.ends(leg)
    exact = leg_clearance(np.array([start, end]), DEM).min_clearance_m[0]
    assert leg.min_clearance_m == pytest.approx(exact, abs=1e-6)
    s = np.linspace(0, 1, 20001)
    pts = np.array(start) + s[:, None] * (np.array(end) - np.array(start))
    sampled = (pts[:, 2] - DEM.height(pts[:, 0], pts[:, 1])).min()
    assert exact <= sampled + 1e-6 and sampled - exact < 0.5
    assert exact < -900 and not t.safe
    assert t.verdict.offending == (leg,)  # the one verdict: the climb stays above ground
    assert f"{exact:.1f} m" in t.text() and "item" in t.text()


def test_a_relative_mission_flown_from_a_wrong_home_shifts_every_altitude():
    request = parse_request({
        "route": {"start": {"lat": 46.06, "lon": -29.94, "alt_m": 40},
                  "goal": {"lat": 46.1, "lon": -29.9, "alt_m": 40}},
        "planner": {"iterations": 60, "seed": 1},
        "mission": {"frame": "relative", "takeoff_alt_m": 40}})
    result = PlannerService().plan(request)
    items = to_vehicle_items(result.mission)
    home = result.mission.home
    right = judge_transit(items, (home.lat_deg, home.lon_deg, home.alt_amsl_m), home, DEM,
                          in_air=False, required_m=30.0)
    assert right.safe
    wrong = Home.from_deg(home.lat_deg, home.lon_deg, home.alt_amsl_m - 1364.0)
    t = judge_transit(items, (home.lat_deg, home.lon_deg, home.alt_amsl_m), wrong, DEM,
                      in_air=False, required_m=30.0)
    assert not t.safe
    assert "below ground" in t.text()


def test_in_the_air_it_flies_straight_from_where_it_is(demo):
    items = to_vehicle_items(demo.mission)
    target = [i for i in items if i.command == 16][5]
    lat, lon = 46.07, -29.95
    alt = _ground(lat, lon) + 300.0
    t = judge_transit(items, (lat, lon, alt), demo.mission.home, DEM, in_air=True,
                      required_m=30.0, start_item=target.seq)
    assert [leg.kind for leg in t.legs] == ["transit"]
    assert t.legs[0].to_seq == target.seq and t.ends(t.legs[0])[0] == (lat, lon, alt)
    assert t.legs[0].from_seq is None  # from where the vehicle is, not from an item


def test_off_the_dem_is_never_safe(demo):
    items = to_vehicle_items(demo.mission)
    t = judge_transit(items, (10.0, 10.0, 500.0), Home.from_deg(10.0, 10.0, 500.0), DEM,
                      in_air=True, required_m=30.0)
    assert not t.safe and "leaves our DEM" in t.text()
