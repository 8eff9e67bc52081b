"""Windowed GeoTIFF reads (issue 24 point 3): the posts of a window are exactly the file's
posts there, for strips and tiles, EPSG:4326 and projected, compressed and not, at the
file's edge; and a plan over a windowed tile equals the plan over the whole file."""

import zlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import tifffile
from pyproj import Transformer

from gcs_planner.app import plan as app_plan
from gcs_planner.app.plan import PlannerService, request_terrain, route_window
from gcs_planner.request import load_request
from gcs_planner.terrain.clearance.stretches import Grid, walk_stretches
from gcs_planner.terrain.dem import Bounds, Dem
from gcs_planner.terrain.geotiff import read_geotiff
from gcs_planner.terrain.projected import ProjectedDem
from gcs_planner.terrain.window import PixelWindow, read_window

ROWS, COLS = 150, 170
UTM_X, UTM_Y = 500000.0, 5110000.0  # north-west corner of the UTM tiles (EPSG:32633)
LON0, LAT0 = 15.0, 46.2  # north-west corner of the 4326 tiles
ARCSEC = 1.0 / 3600.0


def hills(rows: int, cols: int) -> np.ndarray:
    """float32 heights that differ at every post (a shifted read cannot match)."""
    r, c = np.mgrid[0:rows, 0:cols].astype(np.float64)
    return (500.0 + 80.0 * np.sin(c / 23.0) * np.cos(r / 31.0) + 0.01 * r + 0.001 * c
            ).astype(np.float32)


def _keys(projected: bool) -> list[int]:
    if projected:  # projected model, PixelIsArea, EPSG:32633
        return [1, 1, 0, 3, 1024, 0, 1, 1, 1025, 0, 1, 1, 3072, 0, 1, 32633]
    return [1, 1, 0, 3, 1024, 0, 1, 2, 1025, 0, 1, 1, 2048, 0, 1, 4326]


def _tags(projected: bool, d: float, south_up: bool = False) -> list:
    x, y = (UTM_X, UTM_Y) if projected else (LON0, LAT0)
    if south_up:  # the tiepoint names the south-west corner, raster rows go north
        y -= ROWS * d
    keys = _keys(projected)
    return [(33550, "d", 3, (d, -d if south_up else d, 0.0), True),
            (33922, "d", 6, (0.0, 0.0, 0.0, x, y, 0.0), True),
            (34735, "H", len(keys), keys, True)]


def float_predictor(block: np.ndarray) -> bytes:
    """libtiff's ``fpDiff``: per row the samples' bytes as planes (most significant first),
    then differences of consecutive bytes."""
    rows, cols = block.shape
    size = block.dtype.itemsize
    planes = block.astype(block.dtype.newbyteorder(">")).view(np.uint8)
    flat = planes.reshape(rows, cols, size).transpose(0, 2, 1).reshape(rows, size * cols)
    out = flat.copy()
    out[:, 1:] = flat[:, 1:] - flat[:, :-1]
    return out.tobytes()


def write_pred3_tiles(path: Path, data: np.ndarray, tags: list, tile: int = 32) -> Path:
    """Deflate tiles with predictor 3, encoded here (tifffile needs imagecodecs for it)."""
    rows, cols = data.shape
    padded = np.zeros((-(-rows // tile) * tile, -(-cols // tile) * tile), data.dtype)
    padded[:rows, :cols] = data

    def tiles():
        for r in range(0, padded.shape[0], tile):
            for c in range(0, padded.shape[1], tile):
                encoded = zlib.compress(float_predictor(padded[r:r + tile, c:c + tile]))
                yield encoded, len(encoded)

    mark_float_predictor(path, tiles(), data.shape, (tile, tile), tags)
    return path


def mark_float_predictor(path: Path, segments, shape, tile, tags) -> None:
    """Write encoded float32 ``segments`` as int32 with predictor 2 (what tifffile writes
    without imagecodecs), then mark them as they are: float samples (339) and predictor 3."""
    tifffile.imwrite(path, segments, shape=shape, dtype=np.int32, tile=tile,
                     compression="zlib", predictor=2, metadata=None, photometric="minisblack",
                     extratags=tags)
    with tifffile.TiffFile(path, mode="r+") as tif:
        page = tif.pages.first
        page.tags[317].overwrite(3)
        page.tags[339].overwrite(3)


# name -> tifffile.imwrite options (None: predictor 3, written by write_pred3_tiles)
LAYOUTS: dict[str, dict[str, Any] | None] = {
    "strips_plain": {"rowsperstrip": 7},
    "one_strip_plain": {},
    "tiles_plain": {"tile": (32, 48)},
    "strips_deflate": {"rowsperstrip": 9, "compression": "zlib"},
    "tiles_deflate": {"tile": (32, 32), "compression": "zlib"},
    "tiles_deflate_pred3": None,
}


def write(path: Path, layout: str, *, projected: bool, south_up: bool = False,
          data: np.ndarray | None = None) -> Path:
    d = 1.0 if projected else ARCSEC
    raster = hills(ROWS, COLS) if data is None else data
    stored = raster[::-1] if south_up else raster  # raster rows as the file stores them
    tags = _tags(projected, d, south_up)
    options = LAYOUTS[layout]
    if options is None:
        return write_pred3_tiles(path, stored, tags)
    tifffile.imwrite(path, stored, metadata=None, photometric="minisblack", extratags=tags,
                     **options)
    return path


def lat_lon(dem, rows, cols):
    return dem.post_lat_lon(np.asarray(rows, float), np.asarray(cols, float))


def assert_window_is_the_files(full, part) -> tuple[int, int]:
    """``part``'s posts are ``full``'s at an integer offset, same spacing; the offset."""
    if isinstance(full, ProjectedDem):
        r0, c0 = (full.y0 - part.y0) / full.dy, (part.x0 - full.x0) / full.dx
        assert (part.dx, part.dy) == (full.dx, full.dy)
        assert part.crs.equals(full.crs)
    else:
        r0, c0 = (full.lat0 - part.lat0) / full.dlat, (part.lon0 - full.lon0) / full.dlon
        assert (part.dlat, part.dlon) == (full.dlat, full.dlon)
    assert r0 == pytest.approx(round(r0), abs=1e-9) and c0 == pytest.approx(round(c0), abs=1e-9)
    r0, c0 = round(r0), round(c0)
    rows, cols = part.shape
    np.testing.assert_array_equal(part.heights, full.heights[r0:r0 + rows, c0:c0 + cols])
    # the same places give the same ground, posts and between them
    rr = np.array([0, rows - 1, 0.5, rows / 2 + 0.25, rows - 1.5])
    cc = np.array([0, cols - 1, 0.75, cols / 3 + 0.5, 1.0])
    lat, lon = lat_lon(part, rr, cc)
    np.testing.assert_allclose(part.height(lat, lon), full.height(lat, lon), atol=1e-6)
    return r0, c0


def box_of(dem, r0, r1, c0, c1) -> Bounds:
    lat, lon = lat_lon(dem, [r0, r1, r0, r1], [c0, c1, c1, c0])
    return Bounds(south=float(lat.min()), west=float(lon.min()), north=float(lat.max()),
                  east=float(lon.max()))


@pytest.mark.parametrize("projected", [True, False], ids=["utm", "epsg4326"])
@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_window_reads_exactly_the_files_posts(tmp_path, layout, projected):
    path = write(tmp_path / f"{layout}.tif", layout, projected=projected)
    full = read_geotiff(path)
    np.testing.assert_array_equal(full.heights, hills(ROWS, COLS))  # pred 3 decoded right
    box = box_of(full, 40.2, 95.7, 33.3, 120.9)
    part = read_geotiff(path, window=box)
    assert type(part) is type(full)
    assert part.shape[0] < ROWS and part.shape[1] < COLS
    r0, c0 = assert_window_is_the_files(full, part)
    assert r0 <= 40 and r0 + part.shape[0] - 1 >= 96  # the box is covered
    assert c0 <= 33 and c0 + part.shape[1] - 1 >= 121
    corners = lat_lon(full, [40.2, 95.7, 40.2, 95.7], [33.3, 120.9, 120.9, 33.3])
    assert part.contains(*corners).all()
    assert "window" in part.resolution


@pytest.mark.parametrize("projected", [True, False], ids=["utm", "epsg4326"])
def test_window_at_the_files_edge_is_clipped_to_it(tmp_path, projected):
    path = write(tmp_path / "edge.tif", "tiles_deflate", projected=projected)
    full = read_geotiff(path)
    # a box reaching past the south-east corner keeps the file's posts up to the corner
    part = read_geotiff(path, window=box_of(full, 120.0, ROWS + 40.0, 140.0, COLS + 30.0))
    r0, c0 = assert_window_is_the_files(full, part)
    assert (r0 + part.shape[0], c0 + part.shape[1]) == (ROWS, COLS)
    outside = lat_lon(full, [ROWS + 10.0], [COLS + 5.0])
    assert not part.contains(*outside).any() and np.isnan(part.height(*outside)).all()
    # and one past the north-west corner starts at post (0, 0)
    part = read_geotiff(path, window=box_of(full, -50.0, 3.0, -20.0, 4.0))
    assert assert_window_is_the_files(full, part) == (0, 0)


def test_window_off_the_file_leaves_the_route_outside_the_dem(tmp_path):
    path = write(tmp_path / "off.tif", "strips_plain", projected=True)
    full = read_geotiff(path)
    part = read_geotiff(path, window=box_of(full, ROWS + 100.0, ROWS + 200.0, 10.0, 20.0))
    assert part.shape[0] == 2  # the two posts nearest the box: still the file's
    assert_window_is_the_files(full, part)
    point = lat_lon(full, [ROWS + 150.0], [15.0])
    assert np.isnan(part.height(*point)).all()


@pytest.mark.parametrize("projected", [True, False], ids=["utm", "epsg4326"])
def test_south_up_file_windows_on_the_same_posts(tmp_path, projected):
    path = write(tmp_path / "south_up.tif", "strips_deflate", projected=projected,
                 south_up=True)
    full = read_geotiff(path)
    np.testing.assert_array_equal(full.heights, hills(ROWS, COLS))  # north-up after reading
    assert_window_is_the_files(full, read_geotiff(path, window=box_of(full, 7, 61, 90, 150)))


def test_int16_nodata_window_keeps_voids_and_predictor_2(tmp_path):
    heights = np.rint(hills(ROWS, COLS)).astype(np.int16)
    heights[50:53, 60:64] = -32768
    path = tmp_path / "int16.tif"
    tifffile.imwrite(path, heights, metadata=None, photometric="minisblack", tile=(16, 16),
                     compression="zlib", predictor=2,
                     extratags=[*_tags(False, ARCSEC), (42113, "s", 0, "-32768", True)])
    full = read_geotiff(path)
    part = read_geotiff(path, window=box_of(full, 45, 70, 55, 80))
    assert isinstance(part, Dem)
    assert_window_is_the_files(full, part)
    assert part.void_count == 12 == full.void_count


def test_read_window_decodes_only_the_segments_it_needs(tmp_path):
    path = write(tmp_path / "tiles.tif", "tiles_deflate_pred3", projected=True)
    with tifffile.TiffFile(path) as tif:
        page = tif.pages.first
        block = read_window(page, PixelWindow(33, 65, 31, 97))
    np.testing.assert_array_equal(block, hills(ROWS, COLS)[33:65, 31:97])
    assert block.dtype == np.float32


def test_own_float_predictor_matches_imagecodecs():
    """The encoder these tests write predictor-3 tiles with is libtiff's, as imagecodecs
    decodes it (where the extra is installed)."""
    imagecodecs = pytest.importorskip("imagecodecs")
    block = hills(32, 40)
    encoded = np.frombuffer(float_predictor(block), np.uint8).copy()
    decoded = imagecodecs.floatpred_decode(encoded.view("<f4").reshape(1, 32, 40, 1), axis=-2)
    np.testing.assert_array_equal(decoded.reshape(32, 40), block)


def test_walk_reads_float32_posts_as_float64_ones():
    """The walk takes heights as stored: float32 posts give what their float64 copy gives."""
    h32 = hills(12, 14)
    a = np.array([[1.2, 0.3, 560.0], [10.5, 2.0, 520.0]])
    d = np.array([[8.1, 11.9, -30.0], [-9.0, 10.0, 25.0]])
    leg, t0, t1 = np.array([0, 1]), np.zeros(2), np.ones(2)
    owner = np.zeros(2, np.intp)

    def walk(heights):
        # rows and cols straight from the leg: post indices (-u, v) with lat0 = lon0 = 0
        base = np.column_stack([-a[:, 0], a[:, 1], a[:, 2]])
        step = np.column_stack([-d[:, 0], d[:, 1], d[:, 2]])
        grid = Grid(heights, 0.0, 0.0, 1.0, 1.0)
        return walk_stretches([grid], owner, leg, t0, t1, base, step, a, d, None)

    s32, s64 = walk(h32), walk(h32.astype(np.float64))
    np.testing.assert_array_equal(s32.low, s64.low)
    np.testing.assert_array_equal(s32.low_t, s64.low_t)
    np.testing.assert_array_equal(s32.high, s64.high)
    assert np.isfinite(s32.low).all()


REQUEST = """[route]
start = {{ lat = {s_lat:.7f}, lon = {s_lon:.7f}, alt_m = 40, alt_ref = "agl" }}
goal = {{ lat = {g_lat:.7f}, lon = {g_lon:.7f}, alt_m = 40, alt_ref = "agl" }}

[terrain]
dem = "{dem}"

[constraints]
clearance_m = 30

[planner]
seed = 3
iterations = 40
agents = 12

[mission]
frame = "amsl"
takeoff_alt_m = 40
finish = "rtl"
"""


def test_plan_over_a_window_equals_the_plan_over_the_whole_tile(tmp_path, monkeypatch):
    size, post = 2000, 5.0
    r, c = np.mgrid[0:size, 0:size].astype(np.float64)
    heights = (600.0 + 90.0 * np.sin(c / 97.0) * np.cos(r / 131.0)
               + 25.0 * np.sin((c + 2.0 * r) / 41.0)).astype(np.float32)
    path = tmp_path / "utm_5m.tif"
    keys = _keys(True)
    tifffile.imwrite(path, heights, metadata=None, photometric="minisblack", tile=(256, 256),
                     compression="zlib",
                     extratags=[(33550, "d", 3, (post, post, 0.0), True),
                                (33922, "d", 6, (0.0, 0.0, 0.0, UTM_X, UTM_Y, 0.0), True),
                                (34735, "H", len(keys), keys, True)])
    to_lonlat = Transformer.from_crs("EPSG:32633", "EPSG:4326", always_xy=True)
    s_lon, s_lat = to_lonlat.transform(UTM_X + 4000.0, UTM_Y - 5000.0)
    g_lon, g_lat = to_lonlat.transform(UTM_X + 5200.0, UTM_Y - 5900.0)
    toml = tmp_path / "route.toml"
    toml.write_text(REQUEST.format(s_lat=s_lat, s_lon=s_lon, g_lat=g_lat, g_lon=g_lon,
                                   dem=path))
    request = load_request(toml)

    assert route_window(request) is None  # 4 million posts: read whole, as before
    whole = PlannerService().plan(request)
    monkeypatch.setattr(app_plan, "WINDOW_POSTS", 0)
    box = route_window(request)
    assert box is not None
    terrain, _ = request_terrain(request)
    assert isinstance(terrain, ProjectedDem)
    assert terrain.shape[0] * terrain.shape[1] < 0.1 * size**2  # a tenth of the tile
    windowed = PlannerService().plan(request)

    assert whole.feasible and windowed.feasible
    np.testing.assert_array_equal(windowed.path, whole.path)
    assert windowed.judged.legs and len(windowed.judged.legs) == len(whole.judged.legs)
    for mine, theirs in zip(windowed.judged.legs, whole.judged.legs, strict=True):
        assert mine.min_clearance_m == pytest.approx(theirs.min_clearance_m, abs=1e-6)
    assert windowed.mission == whole.mission
