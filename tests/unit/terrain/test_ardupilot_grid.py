"""ArduPilot's terrain grid: corners, mask bits, posts, heights, voids and DEM edges.

The expected values come from ArduPilot's formulas written out below in plain Python
(``Location::offset_latlng`` and ``AP_Terrain::calculate_grid_info`` with the float32
constants of AP_Common/Location.h, the way ``AP_Terrain/tools/create_terrain.py`` writes them),
and from what the real ArduCopter SITL asked for when homed at 46.06, -29.94.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from gcs_planner.terrain.ardupilot_grid import (
    MASK_ALL,
    Block,
    block_corner_e7,
    block_heights,
    block_posts,
    distance_ne_m,
    grid_bitnum,
    grid_info,
    mask_bits,
    offset_e7,
    request_blocks,
    terrain_height,
)
from gcs_planner.terrain.default_tile import default_dem


def _f32(x: float) -> float:
    return struct.unpack("f", struct.pack("f", x))[0]


SCALE_INV = _f32(89.83204953368922)
SCALE = _f32(0.011131884502145034)


def _lon_scale(lat_e7: int) -> float:
    return max(math.cos(lat_e7 * 1e-7 * math.pi / 180), 0.01)


def _offset(lat: int, lon: int, north: float, east: float) -> tuple[int, int]:
    """Location::offset_latlng, written out."""
    dlat = int(north * SCALE_INV)
    dlng = int(east * SCALE_INV / _lon_scale(lat + int(dlat / 2)))
    return lat + dlat, lon + dlng


def _grid_corner(lat: int, lon: int, spacing: int) -> tuple[int, int]:
    """AP_Terrain::calculate_grid_info's grid_lat/grid_lon, written out."""
    ref_lat = math.floor(lat / 1e7) * 10_000_000
    ref_lon = math.floor(lon / 1e7) * 10_000_000
    north = (lat - ref_lat) * SCALE
    east = (lon - ref_lon) * SCALE * _lon_scale(int((ref_lat + lat) / 2))
    gx, gy = int(north / spacing) // 24, int(east / spacing) // 28
    return _offset(ref_lat, ref_lon, gx * 24 * float(spacing), gy * 28 * float(spacing))


class _Flat:
    """Ground at a fixed height, NaN north of ``void_north`` (a void) for block tests."""

    def __init__(self, height: float, void_north: float = 90.0) -> None:
        self.h, self.void_north = height, void_north

    def height(self, lat, lon):
        lat = np.asarray(lat, dtype=float)
        return np.where(lat > self.void_north, np.nan, np.full(lat.shape, self.h))

    def height_at(self, lat, lon):
        return float(self.height(lat, lon))


def test_grid_corners_are_the_ones_sitl_requested():
    # measured: SITL at 46.06,-29.94 sent TERRAIN_REQUEST for these SW corners (spacing 100)
    for lon, corner in ((-299_500_000, (460_646_790, -299_637_697)),
                        (-299_900_000, (460_646_790, -300_000_000)),
                        (-299_100_000, (460_646_790, -299_275_394))):
        g = grid_info(460_700_000, lon, 100)
        assert (int(g.grid_lat_e7), int(g.grid_lon_e7)) == corner


@pytest.mark.parametrize("lat, lon, spacing", [
    (460_600_000, -299_400_000, 100), (461_234_567, -298_765_432, 30),
    (-353_632_610, 1_491_652_300, 100), (10_000, -10_000, 50), (459_999_999, 5, 250)])
def test_grid_info_matches_the_written_out_formula(lat, lon, spacing):
    g = grid_info(lat, lon, spacing)
    assert (int(g.grid_lat_e7), int(g.grid_lon_e7)) == _grid_corner(lat, lon, spacing)
    assert 0 <= g.idx_x < 24 and 0 <= g.idx_y < 28
    assert 0 <= g.frac_x < 1 and 0 <= g.frac_y < 1


def test_offset_matches_the_written_out_formula_both_signs():
    for north, east in ((2400.0, 2800.0), (-150.5, 99.9), (0.0, -3000.0)):
        for lat, lon in ((460_600_000, -299_400_000), (-335_000_000, 1_510_000_000)):
            assert tuple(map(int, offset_e7(lat, lon, north, east))) == _offset(
                lat, lon, north, east)


def test_mask_bits_are_the_low_56_bits_ascending():
    assert mask_bits(0) == []
    assert mask_bits(0b101 | 1 << 55 | 1 << 56 | 1 << 63) == [0, 2, 55]
    assert mask_bits(MASK_ALL) == list(range(56))
    assert MASK_ALL == 2**56 - 1


def test_request_blocks_run_east_first_in_8_columns_of_7_rows():
    blocks = request_blocks(460_646_790, -299_637_697, 100, MASK_ALL)
    assert len(blocks) == 56
    assert [(b.north, b.east) for b in blocks[:9]] == [(0, k) for k in range(8)] + [(1, 0)]
    assert (blocks[-1].north, blocks[-1].east) == (6, 7)
    assert all(b.lat_e7 == 460_646_790 and b.spacing_m == 100 for b in blocks)


def test_block_bits_agree_with_grid_bitnum():
    for bit in range(56):
        b = Block(0, 0, 100, bit)
        assert int(grid_bitnum(4 * b.north + 3, 4 * b.east + 3)) == bit
        assert int(grid_bitnum(4 * b.north, 4 * b.east)) == bit


def test_block_corner_and_posts_follow_the_offset_arithmetic():
    b = Block(460_646_790, -299_637_697, 100, 8 * 3 + 5)  # row 3, column 5
    assert block_corner_e7(b) == _offset(b.lat_e7, b.lon_e7, 1200.0, 2000.0)
    lat, lon = block_posts(b)
    assert lat.shape == lon.shape == (4, 4)
    for x in range(4):
        for y in range(4):
            want = _offset(b.lat_e7, b.lon_e7, (12 + x) * 100.0, (20 + y) * 100.0)
            assert (round(lat[x, y] * 1e7), round(lon[x, y] * 1e7)) == want
    # posts are one spacing apart, north along x and east along y
    n, e = distance_ne_m(round(lat[0, 0] * 1e7), round(lon[0, 0] * 1e7),
                         round(lat[1, 1] * 1e7), round(lon[1, 1] * 1e7))
    assert float(n) == pytest.approx(100.0, abs=0.05)
    assert float(e) == pytest.approx(100.0, abs=0.05)


def test_spacing_and_bit_out_of_range_are_refused():
    with pytest.raises(ValueError, match="grid_spacing"):
        Block(0, 0, 0, 1)
    with pytest.raises(ValueError, match="gridbit"):
        Block(0, 0, 100, 56)
    with pytest.raises(ValueError, match="grid_spacing"):
        grid_info(0, 0, 70000)


def test_heights_are_int16_rounded_up_in_data_order():
    b = Block(460_646_790, -299_637_697, 100, 0)
    h = block_heights(_Flat(1234.2), b)
    assert h is not None and h.dtype == np.int16 and h.shape == (16,)
    assert set(h.tolist()) == {1235}
    dem = default_dem()
    lat, lon = block_posts(b)
    got = block_heights(dem, b)
    assert got is not None
    assert got.tolist() == np.ceil(dem.height(lat, lon)).astype(int).ravel().tolist()


def test_a_block_touching_a_void_is_not_served():
    b = Block(460_646_790, -299_637_697, 100, 8)  # row 1: posts 400..700 m north
    lat, _ = block_posts(b)
    assert block_heights(_Flat(500.0, void_north=float(lat[3, 0]) - 1e-7), b) is None
    assert block_heights(_Flat(500.0, void_north=float(lat[3, 0]) + 1e-7), b) is not None


def test_blocks_past_the_dem_edge_are_not_served():
    dem = default_dem()  # 46..46.25 N, 30..29.75 W
    inside = grid_info(460_200_000, -299_000_000, 100)
    block = Block(int(inside.grid_lat_e7), int(inside.grid_lon_e7), 100, 0)
    assert block_heights(dem, block) is not None
    # the grid holding the SW corner starts on 46 N, 30 W exactly: its first block is inside
    corner = grid_info(460_000_100, -299_999_900, 100)
    assert (int(corner.grid_lat_e7), int(corner.grid_lon_e7)) == (460_000_000, -300_000_000)
    assert block_heights(dem, Block(460_000_000, -300_000_000, 100, 0)) is not None
    # the grid over the north edge has rows beyond 46.25 N
    north = grid_info(462_490_000, -299_000_000, 100)
    rows = [block_heights(dem, Block(int(north.grid_lat_e7), int(north.grid_lon_e7), 100,
                                     8 * r)) for r in range(7)]
    assert rows[0] is not None and rows[-1] is None


def test_terrain_height_is_the_firmware_bilinear_of_the_posts():
    b = Block(460_646_790, -299_637_697, 100, 9)
    lat, lon = block_posts(b)
    dem = default_dem()
    posts = np.ceil(dem.height(lat, lon))
    # the vehicle indexes a position from the whole degree, we place posts from the grid
    # corner: the two agree to centimetres of position, a few cm of height on this slope
    at_post = terrain_height(dem, lat[1, 1], lon[1, 1], 100)
    assert float(at_post) == pytest.approx(posts[1, 1], abs=0.2)
    mid = terrain_height(dem, (lat[1, 1] + lat[2, 1]) / 2, (lon[1, 1] + lon[1, 2]) / 2, 100)
    assert float(mid) == pytest.approx(posts[1:3, 1:3].mean(), abs=0.2)
    assert np.isnan(terrain_height(dem, 46.3, -29.9, 100))
