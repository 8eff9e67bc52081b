"""Seeded routes over high relief on every DEM tile, planned through the service end to end.

``random_routes`` draws the routes; each is planned by ``PlannerService`` and must come back
feasible (all of these do; the planner would otherwise say why). Its mission (the one
``export`` writes) must keep the requested clearance on every en-route leg, by the exact
check, and its .waypoints file must read back to exactly the same legs' minima. The real
tiles live in ../shared and skip when absent.
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from shared_data import terrain_sample

from gcs_planner.app.plan import PlannerService
from gcs_planner.geo import RouteFrame
from gcs_planner.mission.files import load_mission
from gcs_planner.mission.track import mission_clearance
from gcs_planner.planning.random_routes import random_routes, route_line
from gcs_planner.planning.route import Endpoint
from gcs_planner.request import parse_request
from gcs_planner.terrain.clearance import sample_legs
from gcs_planner.terrain.default_tile import DEFAULT_TILE_NAME, default_dem
from gcs_planner.terrain.dem import Dem, Terrain, local_radii_m
from gcs_planner.terrain.io import load_dem

TILES = (DEFAULT_TILE_NAME, "N44W072.hgt", "N43E006.hgt", "N43E006.tiff",
         "Copernicus_DSM_10_N45_00_E005_00_DEM.tif")
ROUTES_PER_TILE = 3
CLEARANCE_M = 30.0


@cache
def _tile(name: str) -> tuple[Path | None, Terrain]:
    if name == DEFAULT_TILE_NAME:
        return None, default_dem()
    path = terrain_sample(name)
    return path, load_dem(path)


@cache
def _routes(name: str) -> tuple[tuple[Endpoint, Endpoint], ...]:
    _, terrain = _tile(name)
    rng = np.random.default_rng([2026, TILES.index(name)])
    return tuple(random_routes(terrain, rng, ROUTES_PER_TILE))


def _request(start: Endpoint, goal: Endpoint, dem: Path | None, seed: int):
    data = {"route": {"start": {"lat": start.lat, "lon": start.lon},
                      "goal": {"lat": goal.lat, "lon": goal.lon}},
            "constraints": {"clearance_m": CLEARANCE_M}, "planner": {"seed": seed}}
    if dem is not None:
        data["terrain"] = {"dem": str(dem)}
    return parse_request(data)


@pytest.mark.slow
@pytest.mark.parametrize("k", range(ROUTES_PER_TILE))
@pytest.mark.parametrize("tile", TILES)
def test_route_is_feasible_with_exact_clearance_or_refused_with_reason(tile, k, tmp_path):
    dem, terrain = _tile(tile)  # skips when a shared tile is absent
    start, goal = _routes(tile)[k]
    service = PlannerService()
    # these seeded routes all plan (measured); a refusal would at least have to say why
    result = service.plan(_request(start, goal, dem, seed=k))
    assert result.feasible, result.reason
    _, clear = mission_clearance(result.mission, result.terrain)
    legs = clear.min_clearance_m
    bad = clear.violations(CLEARANCE_M)
    assert (~clear.terminal).sum() >= 2 and clear.terminal[0]  # the takeoff climb
    assert not bad.any(), (f"{tile} route {k}: legs {np.flatnonzero(bad).tolist()} below "
                           f"{CLEARANCE_M} m: {legs[bad].tolist()}")
    assert clear.min_clearance >= CLEARANCE_M
    assert result.min_clearance_m == clear.min_clearance

    out = tmp_path / "x.waypoints"
    exported = service.export(result, {"waypoints": out})
    assert exported.files == (out,)
    _, again = mission_clearance(load_mission(out), result.terrain)
    np.testing.assert_array_equal(again.min_clearance_m, legs)  # the file holds what was checked
    assert not again.violations(CLEARANCE_M).any()


# --- random_routes itself -------------------------------------------------------------------

def _draw(terrain: Terrain, seed: int, count: int = 8, **options):
    return list(random_routes(terrain, np.random.default_rng(seed), count, **options))


def test_same_seed_same_routes_other_seed_other_routes():
    dem = default_dem()
    assert _draw(dem, 7) == _draw(dem, 7)
    assert _draw(dem, 7) != _draw(dem, 8)
    first = _draw(dem, 7, count=3)
    assert _draw(dem, 7, count=8)[:3] == first  # a longer draw starts with the same routes


@pytest.mark.parametrize("tile", TILES)
def test_routes_have_the_length_edge_data_and_relief_asked_for(tile):
    _, dem = _tile(tile)
    b = dem.bounds
    routes = _draw(dem, 3, count=10, min_m=2500.0, max_m=6000.0, edge_m=2000.0,
                   min_relief_m=200.0)
    assert len(routes) == 10
    for start, goal in routes:
        length = RouteFrame.from_endpoints(start.lat, start.lon, goal.lat, goal.lon).length_m
        assert 2500.0 - 1e-3 <= length <= 6000.0 + 1e-3
        for p in (start, goal):
            meridian, parallel = local_radii_m(p.lat)
            to_edge = min(math.radians(p.lat - b.south) * meridian,
                          math.radians(b.north - p.lat) * meridian,
                          math.radians(p.lon - b.west) * parallel,
                          math.radians(b.east - p.lon) * parallel)
            assert to_edge >= 2000.0 - 1e-6
            assert (p.alt_m, p.alt_ref) == (50.0, "agl")
        # Independently of route_line: the clearance module's sampler, half the DEM spacing.
        s = sample_legs([[start.lat, start.lon, 0.0], [goal.lat, goal.lon, 0.0]],
                        step_m=0.5 * dem.min_spacing_m)
        ground = dem.height(s.lat, s.lon)
        assert not np.isnan(ground).any()
        assert np.ptp(ground) >= 200.0 - 1.0
        assert route_line(dem, start, goal).relief_m >= 200.0


def test_more_draws_pick_higher_relief():
    dem = default_dem()
    one = [route_line(dem, *r).relief_m for r in _draw(dem, 5, count=10, draws=1)]
    best = [route_line(dem, *r).relief_m for r in _draw(dem, 5, count=10, draws=6)]
    assert np.median(best) > np.median(one)


def _plain(voids: tuple[slice, slice] | None = None) -> Dem:
    """0.2 x 0.2 degrees at 1 arc-minute-ish posts (~185 m): a slope rising 1 m per post."""
    step = 1.0 / 600.0
    n = 121
    heights = np.tile(np.arange(n, dtype=float) * 1.0, (n, 1)) + 100.0
    if voids is not None:
        heights[voids] = np.nan
    return Dem(heights, 10.2, 20.0, step, step, source="plain.npz")


def test_lines_avoid_voids():
    dem = _plain((slice(None), slice(58, 63)))  # a north-south void stripe mid-tile
    routes = _draw(dem, 11, count=10, min_relief_m=0.0)
    assert len(routes) == 10
    for start, goal in routes:
        assert route_line(dem, start, goal).has_data
        assert (start.lon < 20.0 + 58 / 600) == (goal.lon < 20.0 + 58 / 600)


def test_terrain_without_such_routes_raises():
    dem = _plain()
    with pytest.raises(ValueError, match="relief"):
        _draw(dem, 1, count=1, min_relief_m=500.0)  # at most ~120 m of slope on the tile
    with pytest.raises(ValueError, match="no room"):
        random_routes(dem, np.random.default_rng(0), 1, edge_m=11000.0)
    with pytest.raises(ValueError):
        random_routes(dem, np.random.default_rng(0), 1, min_m=5000.0, max_m=4000.0)
