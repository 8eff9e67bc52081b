"""The flown profile of terrain-frame legs: exact minimum against a brute-force sampler.

ArduPilot flies a frame-10 leg at its own terrain (bilinear on its posts) plus a height
linear along the leg (``terrain.terrain_follow``). The exact minimum of that profile over our
DEM (cut at the post lines of both grids) must never lie above a fine sampler of the same
model beyond round-off, and must lie within the sampler's discretization of it; on random
DEMs and vehicle grids, legs along post rows and columns of either grid, through posts,
zero length, mixed with straight legs, across grid blocks whose shared posts disagree. Then
a mission over a ridge the vehicle's 100 m grid smooths away is judged unsafe, though its
altitudes read as AMSL would pass.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from gcs_planner.app.files import check
from gcs_planner.mission.builder import AltitudeFrame, BuildOptions, build_mission
from gcs_planner.mission.commands import FRAME_GLOBAL, FRAME_TERRAIN
from gcs_planner.mission.files import save_mission
from gcs_planner.mission.model import Home
from gcs_planner.mission.track import mission_clearance, terrain_frame_note
from gcs_planner.terrain.ardupilot_grid import terrain_height
from gcs_planner.terrain.clearance import sample_legs, segment_clearance
from gcs_planner.terrain.dem import Dem, local_radii_m
from gcs_planner.terrain.npz import write_npz
from gcs_planner.terrain.terrain_follow import (
    FollowedLegs,
    ServedTerrain,
    served_terrain,
    vehicle_height,
)

STEP_M = 0.05
ROUND_OFF_M = 1e-6


@dataclass(frozen=True)
class LatLonPosts:
    """A test vehicle grid: posts every ``dlat``/``dlon`` degrees from the degree corner, in
    blocks of ``block_posts`` whose copies of a shared post differ by ``jump_m`` per block
    (so the surface steps at block edges, as two independently placed blocks may)."""

    heights: np.ndarray  # (X, Y) global posts of cell (45, 7)
    dlat: float
    dlon: float
    block_posts: tuple[int, int] = (6, 7)
    jump_m: float = 0.5
    spacing_m: int = 100

    def post_index(self, lat, lon, lat_deg, lon_deg):
        return (lat - lat_deg) / self.dlat, (lon - lon_deg) / self.dlon

    def post_heights(self, lat_deg, lon_deg, block, x0, y0, nx, ny):
        assert (lat_deg, lon_deg) == (45, 7)
        out = np.full((nx, ny), np.nan)
        rows, cols = self.heights.shape
        r0, r1, c0, c1 = max(x0, 0), min(x0 + nx, rows), max(y0, 0), min(y0 + ny, cols)
        out[r0 - x0:r1 - x0, c0 - y0:c1 - y0] = self.heights[r0:r1, c0:c1]
        return out + self.jump_m * (block[0] + 2 * block[1])


def _random_case(rng: np.random.Generator, case: int):
    rows, cols = rng.integers(3, 10, 2)
    dem = Dem(rng.uniform(500.0, 700.0, (rows, cols)), lat0=45.012, lon0=7.0, dlat=0.001,
              dlon=0.0013)
    own = LatLonPosts(np.rint(rng.uniform(480.0, 720.0, (30, 20))), dlat=0.0007, dlon=0.0011)
    b = dem.bounds
    lat, lon = rng.uniform(b.south, b.north, 6), rng.uniform(b.west, b.east, 6)
    if case % 5 == 1:  # along a DEM post row and column
        lat[1] = lat[2] = dem.post_lat_lon(rng.integers(rows), 0)[0]
        lon[3] = lon[4] = dem.post_lat_lon(0, rng.integers(cols))[1]
    if case % 5 == 2:  # along a vehicle post row and column
        x = np.ceil((b.south - 45.0) / own.dlat) + rng.integers(0, 3)
        lat[1] = lat[2] = 45.0 + x * own.dlat
        y = np.ceil((b.west - 7.0) / own.dlon) + rng.integers(0, 3)
        lon[3] = lon[4] = 7.0 + y * own.dlon
    if case % 5 == 3:  # through posts of both grids
        la, lo = dem.post_lat_lon(rng.integers(rows, size=2), rng.integers(cols, size=2))
        lat[1:3], lon[1:3] = la, lo
        x = np.ceil((b.south - 45.0) / own.dlat)
        y = np.ceil((b.west - 7.0) / own.dlon)
        lat[4], lon[4] = 45.0 + x * own.dlat, 7.0 + y * own.dlon
    if case % 5 == 4:  # a zero-length leg
        lat[3], lon[3] = lat[2], lon[2]
    points = np.column_stack([lat, lon, rng.uniform(480.0, 700.0, 6)])
    agl = rng.uniform(20.0, 120.0, (5, 2))
    agl[rng.integers(5)] = np.nan  # one straight (AMSL) leg among them
    return dem, own, points, agl


def _brute(points, dem, vehicle, agl, offset):
    """Lowest and highest clearance per leg of the flown model, sampled every STEP_M."""
    s = sample_legs(points, step_m=STEP_M)
    lo = agl[s.leg, 0] + s.fraction * (agl[s.leg, 1] - agl[s.leg, 0])
    flown = lo + offset + vehicle_height(vehicle, s.lat, s.lon)
    alt = np.where(np.isnan(agl[s.leg, 0]), s.alt_amsl_m, flown)
    clear = alt - dem.height(s.lat, s.lon)
    return np.minimum.reduceat(clear, s.starts), np.maximum.reduceat(clear, s.starts)


def _slope_bound(dem: Dem, vehicle, points, agl) -> np.ndarray:
    """(L,) bound of |d clearance / d s| along each leg, metres per metre."""
    north, east = dem.spacing_m
    h = dem.heights
    ground = np.hypot(np.abs(np.diff(h, axis=1)).max() / east,
                      np.abs(np.diff(h, axis=0)).max() / north)
    meridian, parallel = local_radii_m(45.0)
    v = vehicle.heights
    own = np.hypot(np.abs(np.diff(v, axis=1)).max() / (np.radians(vehicle.dlon) * parallel),
                   np.abs(np.diff(v, axis=0)).max() / (np.radians(vehicle.dlat) * meridian))
    d = np.diff(points, axis=0)
    horizontal = np.hypot(np.radians(d[:, 0]) * meridian, np.radians(d[:, 1]) * parallel)
    rise = np.where(np.isnan(agl[:, 0]), d[:, 2], agl[:, 1] - agl[:, 0])
    climb = np.divide(np.abs(rise), horizontal, out=np.zeros_like(rise), where=horizontal > 0)
    return climb + ground + own


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4))
def test_exact_flown_minimum_against_brute_force(seed):
    rng = np.random.default_rng(seed)
    for case in range(20):
        dem, own, points, agl = _random_case(rng, case)
        offset = float(rng.uniform(-5.0, 5.0))
        exact = segment_clearance(points[:-1], points[1:], dem,
                                  follow=FollowedLegs(own, agl, offset))
        low, high = _brute(points, dem, own, agl, offset)
        assert not exact.unknown.any()
        assert np.all(exact.min_clearance_m <= low + ROUND_OFF_M)
        assert np.all(exact.max_agl_m >= high - ROUND_OFF_M)
        # and within the sampler's reach: the nearest sample is <= STEP_M / 2 away, plus the
        # step at a block edge (jump_m per block)
        slack = _slope_bound(dem, own, points, agl) * STEP_M / 2 + 1e-3 + 3 * own.jump_m
        assert np.all(exact.min_clearance_m >= low - slack)


def test_zero_length_and_straight_legs_unchanged():
    rng = np.random.default_rng(7)
    dem, own, points, _ = _random_case(rng, 0)
    straight = np.full((5, 2), np.nan)
    with_follow = segment_clearance(points[:-1], points[1:], dem,
                                    follow=FollowedLegs(own, straight))
    plain = segment_clearance(points[:-1], points[1:], dem)
    assert np.array_equal(with_follow.min_clearance_m, plain.min_clearance_m)
    p = points[2]
    one = segment_clearance(p[None], p[None], dem, follow=FollowedLegs(own, [[40.0, 40.0]]))
    expected = 40.0 + vehicle_height(own, p[0], p[1]) - dem.height_at(p[0], p[1])
    assert one.min_clearance_m[0] == pytest.approx(float(expected), abs=1e-9)


def _smooth_dem() -> Dem:
    """A 0.05 deg square at 1 arc-second, hills up to ~300 m, near 45.3 N 7.4 E."""
    n = 181
    lat0, lon0, step = 45.33, 7.4, 1.0 / 3600
    r, c = np.mgrid[0:n, 0:n]
    h = 900.0 + 150.0 * np.sin(r / 9.0) * np.cos(c / 7.0) + 40.0 * np.sin(r * c / 300.0)
    return Dem(h, lat0=lat0, lon0=lon0, dlat=step, dlon=step)


def test_served_terrain_is_ardupilots_height_amsl():
    dem = _smooth_dem()
    served = served_terrain(dem)
    rng = np.random.default_rng(3)
    lat = rng.uniform(45.305, 45.325, 200)
    lon = rng.uniform(7.405, 7.425, 200)
    ours = vehicle_height(served, lat, lon)
    theirs = terrain_height(dem, lat, lon, 100)
    assert np.all(np.isfinite(ours))
    assert np.allclose(ours, theirs, atol=1e-6)


def test_served_terrain_exact_against_brute_force():
    """On ArduPilot's own grid (blocks, 1e-7 degree positions, int16): the vehicle's indices
    are taken linear between the ends of pieces <= MAX_PIECE_M, within a few mm of its own."""
    dem = _smooth_dem()
    served = ServedTerrain(dem, 100)
    rng = np.random.default_rng(5)
    points = np.column_stack([rng.uniform(45.305, 45.325, 8), rng.uniform(7.405, 7.425, 8),
                              rng.uniform(900.0, 1100.0, 8)])
    points[-1, 1] = 7.4295  # the last leg crosses a grid block's east edge (lon ~7.4283)
    agl = rng.uniform(30.0, 80.0, (7, 2))
    exact = segment_clearance(points[:-1], points[1:], dem,
                              follow=FollowedLegs(served, agl, 1.5))
    low, _ = _brute(points, dem, served, agl, 1.5)
    assert not exact.unknown.any()
    assert np.all(exact.min_clearance_m <= low + 0.01)
    assert np.all(exact.min_clearance_m >= low - 0.5)


def _ridge_dem() -> tuple[Dem, float]:
    """Flat 500 m with a sharp east-west ridge (100 m high, 40 m to each side) whose crest
    lies midway between two post rows of the vehicle's 100 m grid; returns the crest lat."""
    lat0, lon0, step = 45.08, 7.0, 1.0 / 3600
    served = served_terrain(Dem(np.zeros((2, 2)), lat0=lat0, lon0=lon0, dlat=1, dlon=1))
    x, _ = served.post_index(np.array([45.06]), np.array([7.05]), np.array([45]),
                             np.array([7]))
    crest = 45.0 + (np.floor(x[0]) + 0.5) * 100.0 / 111_318.845  # ArduPilot's m per degree
    n = 289
    lat = lat0 - np.arange(n) * step
    meridian, _ = local_radii_m(45.06)
    north = np.abs(np.radians(lat - crest) * meridian)
    profile = 500.0 + np.maximum(0.0, 100.0 * (1.0 - north / 40.0))
    return Dem(np.repeat(profile[:, None], n, axis=1), lat0=lat0, lon0=lon0, dlat=step,
               dlon=step), float(crest)


def test_ridge_smoothed_by_the_vehicle_grid_is_unsafe(tmp_path):
    dem, crest = _ridge_dem()
    served = served_terrain(dem)
    x, _ = served.post_index(np.array([crest]), np.array([7.05]), np.array([45]),
                             np.array([7]))
    assert 0.3 < x[0] % 1.0 < 0.7  # the crest falls between the vehicle's posts
    assert float(vehicle_height(served, crest, 7.05)) < 560.0  # its terrain misses the crest
    nodes = np.array([(crest - 0.006, 7.05, 560.0), (crest, 7.05, 660.0),
                      (crest + 0.006, 7.05, 560.0)])
    home = Home.from_deg(crest - 0.006, 7.05, 500.0)
    mission = build_mission(nodes, home, BuildOptions(frame=AltitudeFrame.TERRAIN),
                            terrain=dem)
    assert any(i.frame == FRAME_TERRAIN for i in mission.items)
    legs, flown = mission_clearance(mission, dem)
    assert flown is not None
    low = flown.lowest_leg
    assert low is not None and flown.min_clearance < 0.0  # it flies into the crest
    assert abs(flown.min_lat[low] - crest) < 0.0002
    # read as AMSL (the altitudes over our DEM, straight legs), the same mission passes
    amsl = build_mission(nodes, home, BuildOptions(frame=AltitudeFrame.AMSL), terrain=dem)
    assert all(i.frame == FRAME_GLOBAL for i in amsl.items if i.positional)
    _, straight = mission_clearance(amsl, dem)
    assert straight is not None and straight.min_clearance >= 30.0
    # and ``check`` of the file calls it unsafe, saying what it assumed
    path, dem_path = tmp_path / "ridge.waypoints", tmp_path / "ridge.npz"
    save_mission(mission, path, terrain=dem)
    write_npz(dem, dem_path)
    result = check(path, dem_path, clearance_m=30.0)
    assert result.verdict == "unsafe"
    note = terrain_frame_note(mission, served=False)
    assert note is not None and note in result.warnings
    assert terrain_frame_note(mission, served=True) is None
