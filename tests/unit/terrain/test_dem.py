import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_planner.terrain.dem import (
    Dem,
    TileSet,
    datum_is_amsl,
    local_radii_m,
    tile_key,
    tile_name,
)


def plane_dem(lat_sw: float = 44.0, lon_sw: float = -72.0, n: int = 11,
              base: float = 100.0) -> Dem:
    """Heights base + row + 2*col on an n x n lattice spanning one degree (exactly bilinear)."""
    r, c = np.mgrid[0:n, 0:n]
    return Dem(base + r + 2.0 * c, lat0=lat_sw + 1.0, lon0=lon_sw, dlat=1 / (n - 1),
               dlon=1 / (n - 1), source=f"plane{lat_sw},{lon_sw}")


def test_height_at_posts_is_the_post_value_and_row_zero_is_north():
    dem = plane_dem()
    assert dem.height(45.0, -72.0) == 100.0  # north-west post
    assert dem.height(44.0, -72.0) == 110.0  # south-west post: last row
    assert dem.height(44.0, -71.0) == 130.0  # south-east post
    lat, lon = dem.post_lat_lon(3, 7)
    assert dem.height(lat, lon) == pytest.approx(100 + 3 + 14)


def test_height_between_posts_is_bilinear_and_vectorized():
    dem = plane_dem()
    lat = np.array([[44.95, 44.55], [44.01, 44.5]])
    lon = np.array([[-71.95, -71.5], [-71.01, -72.0]])
    expected = 100 + (45.0 - lat) * 10 + 2 * (lon + 72.0) * 10
    out = dem.height(lat, lon)
    assert out.shape == (2, 2)
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-9)


def test_scalar_query_broadcasts_against_array():
    dem = plane_dem()
    out = dem.height(44.5, np.array([-72.0, -71.5]))
    np.testing.assert_allclose(out, [105.0, 115.0])


def test_outside_the_posts_is_nan_and_not_contained():
    dem = plane_dem()
    lat = np.array([45.001, 43.999, 44.5, 44.5])
    lon = np.array([-71.5, -71.5, -72.001, -70.999])
    assert np.all(np.isnan(dem.height(lat, lon)))
    assert not dem.contains(lat, lon).any()
    assert dem.contains(44.0, -71.0)


def test_void_post_poisons_every_cell_that_touches_it():
    h = plane_dem().heights.copy()
    h[5, 5] = np.nan
    dem = Dem(h, lat0=45.0, lon0=-72.0, dlat=0.1, dlon=0.1)
    around = dem.height(np.array([44.55, 44.45, 44.55, 44.45]),
                       np.array([-71.55, -71.55, -71.45, -71.45]))
    assert np.all(np.isnan(around))
    assert dem.height(44.5, -71.5) != dem.height(44.5, -71.5)  # the void post itself
    assert dem.height(44.65, -71.65) == pytest.approx(100 + 3.5 + 2 * 3.5)
    assert dem.void_count == 1


def test_heights_are_a_read_only_copy():
    src = np.zeros((3, 3))
    dem = Dem(src, lat0=1.0, lon0=1.0, dlat=0.5, dlon=0.5)
    src[0, 0] = 99.0
    assert dem.heights[0, 0] == 0.0
    with pytest.raises(ValueError):
        dem.heights[0, 0] = 1.0


@pytest.mark.parametrize(
    ("heights", "spacing", "match"),
    [(np.zeros(4), 0.1, "2-D"), (np.zeros((1, 5)), 0.1, "2x2"), (np.zeros((3, 3)), 0.0, "> 0")],
)
def test_invalid_grids_are_refused(heights, spacing, match):
    with pytest.raises(ValueError, match=match):
        Dem(heights, lat0=0.0, lon0=0.0, dlat=spacing, dlon=0.1)


def test_bounds_and_spacing_in_metres_at_tile_centre():
    dem = plane_dem(n=1201)
    b = dem.bounds
    assert (b.south, b.west, b.north, b.east) == pytest.approx((44.0, -72.0, 45.0, -71.0))
    ns, ew = dem.spacing_m
    # 3" at 44.5 N: WGS84 meridian arc ~92.6 m, parallel ~66.2 m.
    assert ns == pytest.approx(92.60, abs=0.05)
    assert ew == pytest.approx(66.18, abs=0.1)
    assert dem.min_spacing_m == ew
    meridian, parallel = local_radii_m(0.0)
    assert parallel == pytest.approx(6378137.0)
    assert meridian == pytest.approx(6335439.3, abs=1)


def test_tile_key_floors_and_names_follow_srtm():
    lat, lon = tile_key(np.array([44.999, -0.5]), np.array([-71.2, 6.0]))
    assert lat.tolist() == [44, -1] and lon.tolist() == [-72, 6]
    assert tile_name(44, -72) == "N44W072"
    assert tile_name(-14, -77) == "S14W077"
    assert tile_name(0, 6) == "N00E006"


def two_tiles_disagreeing_on_the_seam() -> tuple[Dem, Dem]:
    south = plane_dem(44.0, -72.0, base=100.0)  # its north row (lat 45) starts at 100
    north = plane_dem(45.0, -72.0, base=500.0)  # its south row (lat 45) starts at 510
    return south, north


def test_tileset_picks_the_tile_by_floor_and_never_averages_a_seam():
    south, north = two_tiles_disagreeing_on_the_seam()
    tiles = TileSet((south, north))
    # On the shared edge lat 45.0, floor(45.0) = 45 -> the north tile's south row.
    assert tiles.height(45.0, -72.0) == 510.0
    assert tiles.height(44.9999999, -72.0) == pytest.approx(100.0, abs=1e-3)
    lat = np.array([44.5, 45.5, 45.0, 46.0, 43.5])
    out = tiles.height(lat, np.full(5, -71.5))
    np.testing.assert_allclose(out[:4], [south.height(44.5, -71.5), north.height(45.5, -71.5),
                                         north.height(45.0, -71.5), north.height(46.0, -71.5)])
    assert math.isnan(out[4])


def test_tileset_outer_edge_falls_back_to_the_tile_that_reaches_it():
    south = plane_dem(44.0, -72.0)
    tiles = TileSet([south])
    # floor(45.0) = 45 has no tile, but the N44 tile's north row lies exactly on 45.0.
    assert tiles.height(45.0, -71.0) == south.height(45.0, -71.0)
    assert tiles.owner(np.array([45.0, 45.1]), np.array([-71.0, -71.0])).tolist() == [0, -1]
    assert tiles.contains(45.0, -71.0) and not tiles.contains(45.1, -71.0)


def test_height_at_is_a_python_float_and_nan_for_void_or_outside():
    dem = plane_dem()
    h = dem.heights.copy()
    h[5, 5] = np.nan
    voided = Dem(h, lat0=45.0, lon0=-72.0, dlat=0.1, dlon=0.1)
    south, north = two_tiles_disagreeing_on_the_seam()
    tiles = TileSet((south, north))
    for terrain in (dem, tiles):
        value = terrain.height_at(44.5, -71.5)
        assert type(value) is float and value == float(terrain.height(44.5, -71.5))
        assert math.isnan(terrain.height_at(43.5, -71.5))
    assert tiles.height_at(45.0, -72.0) == 510.0
    assert math.isnan(voided.height_at(44.5, -71.5))


@pytest.mark.parametrize(("label", "amsl"), [
    ("EGM96 geoid (EPSG:5773)", True), ("EGM2008 geoid (EPSG:3855)", True),
    ("MSL height (EPSG:5714)", True), ("EGM96 geoid (SRTM)", True),
    ("EGM96 geoid (DTED E96)", True), ("synthetic (metres AMSL)", True),
    ("unknown (assumed AMSL)", False), ("EPSG:4979", False), ("EPSG:9999", False), ("", False),
])
def test_datum_is_amsl_only_for_geoid_or_msl_labels(label, amsl):
    assert datum_is_amsl(label) is amsl


def test_tileset_bounds_spacing_and_duplicate_cells():
    south, north = two_tiles_disagreeing_on_the_seam()
    tiles = TileSet([south, north])
    b = tiles.bounds
    assert (b.south, b.north) == pytest.approx((44.0, 46.0))
    assert tiles.keys == ((44, -72), (45, -72))
    assert tiles.min_spacing_m == pytest.approx(min(south.min_spacing_m, north.min_spacing_m))
    with pytest.raises(ValueError, match="both cover N44W072"):
        TileSet([south, plane_dem(44.0, -72.0)])
    with pytest.raises(ValueError, match="at least one"):
        TileSet([])


@settings(max_examples=200, deadline=None)
@given(st.floats(44.0, 45.0), st.floats(-72.0, -71.0), st.integers(0, 2**32 - 1))
def test_bilinear_height_never_leaves_its_cell_corner_range(lat, lon, seed):
    heights = np.random.default_rng(seed).uniform(-50, 3000, (6, 6))
    dem = Dem(heights, lat0=45.0, lon0=-72.0, dlat=0.2, dlon=0.2)
    r = min(int((45.0 - lat) / 0.2), 4)
    c = min(int((lon + 72.0) / 0.2), 4)
    corners = heights[r:r + 2, c:c + 2]
    h = float(dem.height(lat, lon))
    assert corners.min() - 1e-9 <= h <= corners.max() + 1e-9
