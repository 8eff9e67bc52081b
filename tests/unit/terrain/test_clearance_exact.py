"""The exact leg clearance against an independent brute-force sampler at 0.05 m steps.

On random bilinear DEMs and random legs (along grid lines, through posts, vertical, zero
length, across a tile seam), the exact minimum is never above any sample and lies within
the sampler's own discretization error of the sampled minimum: within 1 mm on gentle relief,
and within 1 mm + G * 0.025 m in general, G bounding how fast the clearance can change per
metre along the leg (the nearest sample is at most 0.025 m from the true minimum).
"""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.terrain.clearance import leg_clearance, sample_legs
from gcs_planner.terrain.dem import Dem, TileSet, local_radii_m

STEP_M = 0.05
ROUND_OFF_M = 1e-6  # the sampler's own index snapping and float round-off


def _brute(points: np.ndarray, terrain) -> tuple[np.ndarray, np.ndarray]:
    s = sample_legs(points, step_m=STEP_M)
    clear = s.alt_amsl_m - terrain.height(s.lat, s.lon)
    return np.minimum.reduceat(clear, s.starts), np.maximum.reduceat(clear, s.starts)


def _slope_bound(dem: Dem, points: np.ndarray) -> np.ndarray:
    """(L,) bound of |d clearance / d s| along each leg, metres per metre."""
    north, east = dem.spacing_m
    h = dem.heights
    gx = np.nanmax(np.abs(np.diff(h, axis=1))) / east
    gy = np.nanmax(np.abs(np.diff(h, axis=0))) / north
    meridian, parallel = local_radii_m(float(points[0, 0]))
    d = np.diff(points, axis=0)
    horizontal = np.hypot(np.radians(d[:, 0]) * meridian, np.radians(d[:, 1]) * parallel)
    length = np.hypot(horizontal, d[:, 2])
    climb = np.divide(np.abs(d[:, 2]), length, out=np.zeros_like(length), where=length > 0)
    return climb + np.hypot(gx, gy)


def _random_dem(rng: np.random.Generator, relief_m: float, lat0: float = 45.012) -> Dem:
    rows, cols = rng.integers(3, 10, 2)
    h = rng.uniform(0.0, relief_m, (rows, cols)) + 500.0
    return Dem(h, lat0=lat0, lon0=7.0, dlat=0.001, dlon=0.0013)


def _special_points(rng: np.random.Generator, dem: Dem, case: int) -> np.ndarray:
    """Five vertices inside the DEM; some cases put legs on grid lines, posts, verticals."""
    b = dem.bounds
    lat = rng.uniform(b.south, b.north, 5)
    lon = rng.uniform(b.west, b.east, 5)
    rows, cols = dem.shape
    if case % 4 == 1:  # a leg along a post row, one along a post column
        lat[1] = lat[2] = dem.post_lat_lon(rng.integers(rows), 0)[0]
        lon[3] = lon[4] = dem.post_lat_lon(0, rng.integers(cols))[1]
    if case % 4 == 2:  # legs through posts and ending on posts
        r, c = rng.integers(rows, size=3), rng.integers(cols, size=3)
        la, lo = dem.post_lat_lon(r, c)
        lat[1:4], lon[1:4] = la, lo
    if case % 4 == 3:  # a vertical leg and a zero-length leg
        lat[2], lon[2] = lat[1], lon[1]
        lat[4], lon[4] = lat[3], lon[3]
    alt = rng.uniform(480.0, 700.0, 5)
    if case % 4 == 3:
        alt[4] = alt[3]
    return np.column_stack([lat, lon, alt])


@pytest.mark.parametrize("seed", range(6))
def test_exact_minimum_against_brute_force_on_random_dems(seed):
    rng = np.random.default_rng(seed)
    for case in range(25):
        dem = _random_dem(rng, relief_m=200.0)
        points = _special_points(rng, dem, case)
        exact = leg_clearance(points, dem)
        low, high = _brute(points, dem)
        assert not exact.unknown.any()
        assert np.all(exact.min_clearance_m <= low + ROUND_OFF_M)
        assert np.all(exact.max_agl_m >= high - ROUND_OFF_M)
        slack = 1e-3 + _slope_bound(dem, points) * 0.5 * STEP_M
        assert np.all(low - exact.min_clearance_m <= slack)
        assert np.all(exact.max_agl_m - high <= slack)
        # the reported place reproduces the reported minimum
        d = np.diff(points, axis=0)
        alt = points[:-1, 2] + exact.min_fraction * d[:, 2]
        there = alt - dem.height(exact.min_lat, exact.min_lon)
        np.testing.assert_allclose(there, exact.min_clearance_m, atol=1e-6)


@pytest.mark.parametrize("seed", range(3))
def test_exact_minimum_within_a_millimetre_on_gentle_relief(seed):
    # 2 m of relief over ~100 m posts and gentle climbs: the 0.05 m sampler itself is then
    # within ~1 mm of the truth, so the two must agree to 1 mm.
    rng = np.random.default_rng(100 + seed)
    for case in range(25):
        dem = _random_dem(rng, relief_m=2.0)
        points = _special_points(rng, dem, case)
        points[:, 2] = 600.0 + rng.uniform(0.0, 2.0, 5)
        exact = leg_clearance(points, dem).min_clearance_m
        low, _ = _brute(points, dem)
        assert np.all(exact <= low + ROUND_OFF_M)
        assert np.all(low - exact <= 1e-3)


def test_legs_across_a_tile_seam_use_each_tiles_own_heights():
    # Two tiles that disagree along their shared edge (46 N) by up to 60 m, as real
    # neighbours do: each side of the seam is answered by its own tile, never averaged.
    rng = np.random.default_rng(7)
    south_h = rng.uniform(500.0, 700.0, (11, 11))
    north_h = rng.uniform(500.0, 700.0, (11, 11))
    south = Dem(south_h, lat0=46.0, lon0=7.0, dlat=0.001, dlon=0.0013, source="S")
    north = Dem(north_h, lat0=46.01, lon0=7.0, dlat=0.001, dlon=0.0013, source="N")
    tiles = TileSet((south, north))
    for _ in range(40):
        lat = rng.uniform(45.991, 46.009, 4)
        lat[1:3] = np.where(lat[1:3] < 46.0, lat[1:3] + 0.009, lat[1:3] - 0.009)
        points = np.column_stack([lat, rng.uniform(7.0005, 7.0125, 4),
                                  rng.uniform(650.0, 800.0, 4)])
        exact = leg_clearance(points, tiles)
        low, high = _brute(points, tiles)
        assert not exact.unknown.any()
        assert np.all(exact.min_clearance_m <= low + ROUND_OFF_M)
        assert np.all(exact.max_agl_m >= high - ROUND_OFF_M)
        bound = 1e-3 + (max(_slope_bound(south, points).max(), _slope_bound(north, points).max())
                        * 0.5 * STEP_M)
        assert np.all(low - exact.min_clearance_m <= bound)


def test_a_leg_that_touches_a_void_cell_is_unknown_ground():
    h = np.full((6, 6), 500.0)
    h[2, 3] = np.nan
    dem = Dem(h, lat0=45.005, lon0=7.0, dlat=0.001, dlon=0.001)
    far = leg_clearance([(45.0045, 7.0005, 600.0), (45.0045, 7.0045, 600.0)], dem)
    assert not far.unknown[0] and far.min_clearance_m[0] == pytest.approx(100.0)
    # passes through the corner of a cell that has the void as a post
    near = leg_clearance([(45.0035, 7.0005, 600.0), (45.0025, 7.0045, 600.0)], dem)
    assert near.unknown[0] and near.violations(10.0)[0]
    off = leg_clearance([(45.0045, 7.0045, 600.0), (45.0045, 7.0100, 600.0)], dem)
    assert off.unknown[0]
