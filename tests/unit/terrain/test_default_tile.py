import numpy as np
import pytest

from gcs_planner.terrain.default_tile import (
    DEFAULT_TILE_PATH,
    build_default_dem,
    default_dem,
    write_default_tile,
)
from gcs_planner.terrain.io import load_dem


@pytest.fixture(scope="module")
def built():
    return build_default_dem()


def test_committed_tile_equals_a_fresh_regeneration(built):
    assert DEFAULT_TILE_PATH.is_file(), "terrain/default_N46W030.tif is missing from the checkout"
    committed = load_dem(DEFAULT_TILE_PATH)
    np.testing.assert_array_equal(committed.heights, built.heights)
    for name in ("lat0", "lon0", "dlat", "dlon"):
        assert getattr(committed, name) == pytest.approx(getattr(built, name), abs=1e-12)
    assert committed.vertical_datum == built.vertical_datum == "EGM96 geoid (EPSG:5773)"


@pytest.mark.slow
def test_writing_twice_gives_identical_bytes(tmp_path):
    a = write_default_tile(tmp_path / "a.tif").read_bytes()
    b = write_default_tile(tmp_path / "b.tif").read_bytes()
    assert a == b and len(a) < 3_000_000


def test_tile_sits_at_its_stated_place_with_mountain_relief(built):
    b = built.bounds
    assert (b.south, b.west, b.north, b.east) == pytest.approx((46.0, -30.0, 46.25, -29.75))
    assert built.shape == (901, 901) and built.dlat == pytest.approx(1 / 3600)
    assert built.void_count == 0
    h = built.heights
    assert 300 <= h.min() and h.max() <= 2600 and h.max() - h.min() > 1500
    assert np.array_equal(h, np.rint(h))
    slope = np.degrees(np.arctan(np.hypot(*np.gradient(h, *built.spacing_m))))
    assert 10 < np.median(slope) < 30  # mountainous, not a cliff field


def test_default_dem_is_the_committed_tile(built):
    np.testing.assert_array_equal(default_dem().heights, built.heights)
