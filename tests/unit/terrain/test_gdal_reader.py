"""GDAL raster formats through the optional rasterio extra: posts at pixel centres exactly
where our GeoTIFF reader puts them, NODATA as NaN, CRS and vertical datum, COGs by our own
reader, one-line errors. Files are written here with rasterio (GDAL's own writers) or by
hand; every expected post position is computed independently (pyproj for projected grids)."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from pyproj import Transformer

pytest.importorskip("rasterio", reason="the optional 'gdal' extra (rasterio) is not installed")
import rasterio  # noqa: E402
import rasterio.shutil  # noqa: E402
from affine import Affine  # noqa: E402  (installed with rasterio)
from rasterio.io import MemoryFile  # noqa: E402

from gcs_planner.errors import InputError  # noqa: E402
from gcs_planner.terrain.dem import Dem  # noqa: E402
from gcs_planner.terrain.gdal_reader import GDAL_SUFFIXES, read_gdal, read_tiff  # noqa: E402
from gcs_planner.terrain.geotiff import read_geotiff, write_geotiff  # noqa: E402
from gcs_planner.terrain.projected import ProjectedDem  # noqa: E402
from gcs_planner.terrain.vertical import TARGET, stated_vertical  # noqa: E402

ROWS, COLS = 20, 30
NODATA = -9999
HOLE = (3, 4)  # the post written as NODATA
LON_W, LAT_N, DEG = 7.0, 46.0, 0.001  # pixel edges of the EPSG:4326 tiles
UTM_W, UTM_N, M = 350_000.0, 5_100_000.0, 5.0  # and of the UTM ones (metres)


def known_heights() -> np.ndarray:
    """Whole metres, linear in row and column: exact in int16 and float32, and bilinear
    interpolation between posts is exact too."""
    r, c = np.mgrid[0:ROWS, 0:COLS]
    return (250.0 + 2.0 * r + 3.0 * c).astype(np.float64)


def write(path: Path, driver: str, heights: np.ndarray, crs: str, transform: Affine, *,
          dtype: str = "float32", nodata: float | None = NODATA, **options: object) -> Path:
    """``heights`` as ``driver`` writes them (GDAL's CreateCopy from an in-memory GeoTIFF)."""
    with MemoryFile() as memory:
        with memory.open(driver="GTiff", width=heights.shape[1], height=heights.shape[0],
                         count=1, dtype=dtype, crs=crs, transform=transform,
                         nodata=nodata) as ds:
            ds.write(heights.astype(dtype), 1)
        with memory.open() as src:
            rasterio.shutil.copy(src, path, driver=driver, **options)
    return path


def with_hole(heights: np.ndarray) -> np.ndarray:
    out = heights.copy()
    out[HOLE] = NODATA
    return out


def away_from_hole() -> np.ndarray:
    """Posts whose height does not touch the hole: a post's bilinear cell is the one south
    and east of it (``terrain.interp``), so the three posts north and west of the hole are
    unknown ground too."""
    clear = np.ones((ROWS, COLS), dtype=bool)
    clear[HOLE[0] - 1:HOLE[0] + 1, HOLE[1] - 1:HOLE[1] + 1] = False
    return clear


def centres_4326(rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return LAT_N - (rows + 0.5) * DEG, LON_W + (cols + 0.5) * DEG


def centres_utm(rows: np.ndarray, cols: np.ndarray, epsg: int) -> tuple[np.ndarray, np.ndarray]:
    lon, lat = Transformer.from_crs(epsg, 4326, always_xy=True).transform(
        UTM_W + (cols + 0.5) * M, UTM_N - (rows + 0.5) * M)
    return np.asarray(lat), np.asarray(lon)


FORMATS = [  # driver, file name, stored type
    ("AAIGrid", "dem.asc", "float32"),
    ("HFA", "dem.img", "float32"),
    ("EHdr", "dem.bil", "int16"),
    ("EHdr", "dem.flt", "float32"),
    ("SAGA", "dem.sdat", "float32"),
    ("netCDF", "dem.nc", "float32"),
]


@pytest.mark.parametrize(("driver", "name", "dtype"), FORMATS)
def test_geographic_formats_give_known_heights_at_post_centres(tmp_path, driver, name, dtype):
    path = write(tmp_path / name, driver, with_hole(known_heights()), "EPSG:4326",
                 Affine(DEG, 0, LON_W, 0, -DEG, LAT_N), dtype=dtype)
    dem = read_gdal(path)
    assert isinstance(dem, Dem)
    rows, cols = np.mgrid[0:ROWS, 0:COLS]
    lat, lon = centres_4326(rows, cols)
    expected = known_heights()
    expected[HOLE] = np.nan
    np.testing.assert_array_equal(dem.heights, expected)
    got, clear = dem.height(lat, lon), away_from_hole()
    np.testing.assert_allclose(got[clear], expected[clear], rtol=0, atol=1e-6)
    assert dem.void_count == 1 and np.isnan(got[~clear]).all()
    # between posts: bilinear of the posts (linear here), away from the hole
    assert dem.height_at(LAT_N - 10.0 * DEG, LON_W + 20.0 * DEG) == pytest.approx(
        250 + 2 * 9.5 + 3 * 19.5, abs=1e-6)
    b = dem.bounds
    assert (b.north, b.west) == pytest.approx((LAT_N - DEG / 2, LON_W + DEG / 2), abs=1e-12)
    assert (b.south, b.east) == pytest.approx(
        (LAT_N - (ROWS - 0.5) * DEG, LON_W + (COLS - 0.5) * DEG), abs=1e-12)
    assert dem.vertical_datum == "unknown (assumed AMSL)"  # as read_geotiff says it
    assert driver in dem.resolution and dem.source == str(path)


@pytest.mark.parametrize(("driver", "name", "dtype"), FORMATS)
@pytest.mark.parametrize("epsg", [32632, 32733])  # UTM 32 north, 33 south
def test_projected_formats_stay_on_their_own_posts(tmp_path, driver, name, dtype, epsg):
    north = UTM_N if epsg == 32632 else 8_300_000.0
    path = write(tmp_path / name, driver, with_hole(known_heights()), f"EPSG:{epsg}",
                 Affine(M, 0, UTM_W, 0, -M, north), dtype=dtype)
    dem = read_gdal(path)
    assert isinstance(dem, ProjectedDem)
    assert (dem.x0, dem.y0, dem.dx, dem.dy) == (UTM_W + M / 2, north - M / 2, M, M)
    assert dem.crs.to_epsg() == epsg and f"EPSG:{epsg}" in dem.describe_crs()
    rows, cols = np.mgrid[0:ROWS, 0:COLS]
    lon, lat = Transformer.from_crs(epsg, 4326, always_xy=True).transform(
        UTM_W + (cols + 0.5) * M, north - (rows + 0.5) * M)
    expected = known_heights()
    expected[HOLE] = np.nan
    np.testing.assert_array_equal(dem.heights, expected)
    got, clear = dem.height(lat, lon), away_from_hole()
    np.testing.assert_allclose(got[clear], expected[clear], rtol=0, atol=1e-6)
    assert dem.void_count == 1 and np.isnan(got[~clear]).all()
    assert dem.vertical_datum == "unknown (assumed EGM96 AMSL)"  # as the GeoKeys reader says


def test_geotiff_and_asc_of_one_tile_give_the_same_heights(tmp_path):
    """Our GeoTIFF writer (PixelIsArea and PixelIsPoint) and GDAL's .asc of the same posts:
    read_geotiff and read_gdal agree at the posts and between them."""
    tile = Dem(known_heights(), lat0=45.5, lon0=6.25, dlat=1 / 1200, dlon=1 / 1200)
    area = write_geotiff(tile, tmp_path / "area.tif")
    point = write_geotiff(tile, tmp_path / "point.tif", pixel_is_point=True)
    asc = write(tmp_path / "same.asc", "AAIGrid", tile.heights, "EPSG:4326",
                Affine(tile.dlon, 0, tile.lon0 - tile.dlon / 2, 0, -tile.dlat,
                       tile.lat0 + tile.dlat / 2))
    rng = np.random.default_rng(7)
    r = np.concatenate([np.arange(ROWS), rng.uniform(0, ROWS - 1, 200)])
    c = np.concatenate([np.arange(ROWS) % COLS, rng.uniform(0, COLS - 1, 200)])
    lat, lon = tile.post_lat_lon(r, c)
    expected = tile.height(lat, lon)
    for dem in (read_geotiff(area), read_geotiff(point), read_gdal(asc), read_gdal(point)):
        assert isinstance(dem, Dem)
        np.testing.assert_allclose(dem.height(lat, lon), expected, rtol=1e-7, atol=0)
        assert (dem.lat0, dem.lon0) == pytest.approx((tile.lat0, tile.lon0), abs=1e-9)


def test_hand_written_asc_with_cell_centre_header(tmp_path):
    """xllcenter/yllcenter name the south-west post itself (not its pixel's corner)."""
    from pyproj import CRS

    text = ("ncols 4\nnrows 3\nxllcenter 8.5\nyllcenter 44.25\ncellsize 0.5\n"
            "NODATA_value -1\n-1 11 12 13\n20 21 22 23\n30 31 32 33\n")
    (tmp_path / "hand.asc").write_text(text)
    (tmp_path / "hand.prj").write_text(CRS.from_epsg(4326).to_wkt("WKT1_ESRI"))
    dem = read_gdal(tmp_path / "hand.asc")
    assert (dem.lat0, dem.lon0, dem.dlat, dem.dlon) == (45.25, 8.5, 0.5, 0.5)
    assert dem.height_at(44.25, 8.5) == 30.0  # south-west post
    assert dem.height_at(45.25, 10.0) == 13.0  # north-east post
    assert dem.height_at(44.5, 9.75) == pytest.approx((32 + 33 + 22 + 23) / 4)
    assert np.isnan(dem.height_at(45.25, 8.5)) and dem.void_count == 1


@pytest.mark.parametrize(("name", "level", "posts", "nodata"), [
    ("n46e007.dt0", 0, 121, None), ("n46e007.dt2", 2, 3601, -32767)])
def test_dted_one_degree_cell_posts_on_its_edges(tmp_path, name, level, posts, nodata):
    d = 1.0 / (posts - 1)
    r, c = np.mgrid[0:posts, 0:posts]
    heights = (100.0 + r % 97 + 2 * (c % 89)).astype(np.float64)
    if nodata is not None:
        heights[5, 6] = nodata
    path = write(tmp_path / name, "DTED", heights, "EPSG:4326",
                 Affine(d, 0, 7.0 - d / 2, 0, -d, 47.0 + d / 2), dtype="int16", nodata=nodata)
    dem = read_gdal(path)
    assert isinstance(dem, Dem) and dem.shape == (posts, posts)
    b = dem.bounds
    assert (b.south, b.west, b.north, b.east) == pytest.approx((46, 7, 47, 8), abs=1e-9)
    assert dem.height_at(47.0, 7.0) == 100.0 and dem.height_at(46.0, 8.0) == heights[-1, -1]
    assert dem.height_at(47.0 - 3 * d, 7.0 + 4 * d) == heights[3, 4]
    assert dem.void_count == (0 if nodata is None else 1)
    assert dem.vertical_datum == "MSL height (DTED MSL)"  # GDAL's writer states MSL
    assert stated_vertical(dem.vertical_datum).code == 5714


def test_compound_crs_gives_the_vertical_datum(tmp_path):
    path = write(tmp_path / "egm.asc", "AAIGrid", known_heights(), "EPSG:32632+5773",
                 Affine(M, 0, UTM_W, 0, -M, UTM_N))
    dem = read_gdal(path)
    assert isinstance(dem, ProjectedDem) and dem.crs.to_epsg() == 32632
    assert dem.vertical_datum == "EGM96 height (EPSG:5773)"
    assert stated_vertical(dem.vertical_datum) == TARGET


def test_south_up_raster_is_turned_north_up(tmp_path):
    path = write(tmp_path / "south_up.img", "HFA", known_heights(), "EPSG:4326",
                 Affine(DEG, 0, LON_W, 0, DEG, LAT_N))  # row 0 is the south edge
    dem = read_gdal(path)
    assert dem.lat0 == pytest.approx(LAT_N + (ROWS - 0.5) * DEG, abs=1e-12)
    assert dem.height_at(LAT_N + 0.5 * DEG, LON_W + 0.5 * DEG) == 250.0  # stored row 0
    assert dem.height_at(dem.lat0, LON_W + 0.5 * DEG) == 250.0 + 2 * (ROWS - 1)


def test_band_scale_offset_and_feet_become_metres(tmp_path):
    path = tmp_path / "feet.tif"
    with rasterio.open(path, "w", driver="GTiff", width=COLS, height=ROWS, count=1,
                       dtype="int16", crs="EPSG:32632",
                       transform=Affine(M, 0, UTM_W, 0, -M, UTM_N)) as ds:
        ds.write(known_heights().astype("int16"), 1)
        ds.scales, ds.offsets, ds.units = (0.5,), (100.0,), ("ft",)
    dem = read_gdal(path)
    np.testing.assert_allclose(dem.heights, (known_heights() * 0.5 + 100.0) * 0.3048,
                               rtol=0, atol=1e-9)
    with rasterio.open(path, "r+") as ds:
        ds.units = ("m a.s.l.",)
    np.testing.assert_allclose(read_gdal(path).heights, known_heights() * 0.5 + 100.0,
                               rtol=0, atol=1e-9)
    with rasterio.open(path, "r+") as ds:
        ds.units = ("fathom",)
    assert "band unit 'fathom' is not a length unit" in one_line_error(path)


@pytest.mark.parametrize("crs", ["EPSG:4326", "EPSG:32632"])
@pytest.mark.parametrize(("dtype", "options"), [
    ("float32", {"compress": "deflate", "predictor": 3}),
    ("int16", {"compress": "deflate", "predictor": 2}),
    ("float32", {"compress": "lzw"}),
])
def test_cog_by_our_own_reader(tmp_path, crs, dtype, options):
    """A COG (tiled 256, overviews) written by GDAL: our tifffile reader reads deflate ones
    as they are; an LZW one without imagecodecs falls back to GDAL (``read_tiff``)."""
    rows, cols = 600, 700
    r, c = np.mgrid[0:rows, 0:cols]
    heights = (250.0 + 2 * r + 3 * c % 1000).astype(np.float64)
    heights[10:12, 20:23] = NODATA
    transform = (Affine(1e-4, 0, LON_W, 0, -1e-4, LAT_N) if crs == "EPSG:4326" else
                 Affine(1.0, 0, UTM_W, 0, -1.0, UTM_N))
    path = write(tmp_path / "dem.tif", "COG", heights, crs, transform, dtype=dtype,
                 blocksize=256, overview_resampling="average", **options)
    with rasterio.open(path) as ds:
        assert ds.overviews(1) and ds.block_shapes[0] == (256, 256)
    dem = read_tiff(path)
    expected = np.where(heights == NODATA, np.nan, heights)
    np.testing.assert_array_equal(dem.heights, expected)
    gdal = read_gdal(path)
    assert type(dem) is type(gdal)
    np.testing.assert_allclose(np.ravel(dem.post_lat_lon(0, 0)),
                               np.ravel(gdal.post_lat_lon(0, 0)), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(gdal.heights, expected)
    if options["compress"] == "deflate":
        np.testing.assert_array_equal(read_geotiff(path).heights, expected)
    elif importlib.util.find_spec("imagecodecs") is None:  # so read_tiff took GDAL's way
        with pytest.raises(InputError, match="needs imagecodecs"):
            read_geotiff(path)


def test_reading_writes_nothing_beside_the_file(tmp_path):
    path = write(tmp_path / "dem.bil", "EHdr", known_heights(), "EPSG:4326",
                 Affine(DEG, 0, LON_W, 0, -DEG, LAT_N), dtype="int16")
    for aux in tmp_path.glob("*.aux.xml"):
        aux.unlink()  # the writer's statistics
    before = sorted(tmp_path.iterdir())
    read_gdal(path)
    assert sorted(tmp_path.iterdir()) == before


def one_line_error(path: Path) -> str:
    with pytest.raises(InputError) as info:
        read_gdal(path)
    text = str(info.value)
    assert "\n" not in text and text.startswith(str(path))
    return text


def test_errors_are_one_line_naming_what(tmp_path):
    from pyproj import CRS

    (tmp_path / "junk.asc").write_text("not a grid\n")
    assert "GDAL cannot read it: " in one_line_error(tmp_path / "junk.asc")
    (tmp_path / "bare.asc").write_text("ncols 2\nnrows 2\nxllcorner 7\nyllcorner 46\n"
                                       "cellsize 1\n1 2\n3 4\n")
    assert "no CRS" in one_line_error(tmp_path / "bare.asc")
    (tmp_path / "cut.asc").write_text("ncols 2\nnrows 3\nxllcorner 7\nyllcorner 46\n"
                                      "cellsize 1\n1 2\n3 4\n")
    (tmp_path / "cut.prj").write_text(CRS.from_epsg(4326).to_wkt("WKT1_ESRI"))
    assert "GDAL cannot read it" in one_line_error(tmp_path / "cut.asc")
    nad83 = write(tmp_path / "nad83.asc", "AAIGrid", known_heights(), "EPSG:4269",
                  Affine(DEG, 0, -100.0, 0, -DEG, 40.0))
    assert "must be on WGS 84" in one_line_error(nad83) and "NAD83" in one_line_error(nad83)
    rotated = write(tmp_path / "rotated.img", "HFA", known_heights(), "EPSG:32632",
                    Affine(M, 1.0, UTM_W, 1.0, -M, UTM_N))
    assert "rotated" in one_line_error(rotated)
    assert "no such file" in one_line_error(tmp_path / "absent.asc")


def test_two_bands_are_refused(tmp_path):
    path = tmp_path / "two.img"
    with rasterio.open(path, "w", driver="HFA", width=COLS, height=ROWS, count=2,
                       dtype="float32", crs="EPSG:4326",
                       transform=Affine(DEG, 0, LON_W, 0, -DEG, LAT_N)) as ds:
        ds.write(np.stack([known_heights()] * 2).astype("float32"))
    assert "expected one band of heights, got 2" in one_line_error(path)


def test_without_rasterio_the_error_names_the_extra(tmp_path, monkeypatch):
    path = write(tmp_path / "dem.asc", "AAIGrid", known_heights(), "EPSG:4326",
                 Affine(DEG, 0, LON_W, 0, -DEG, LAT_N))
    monkeypatch.setitem(sys.modules, "rasterio", None)  # import rasterio -> ImportError
    text = one_line_error(path)
    assert text == (f"{path}: reading .asc needs the optional 'gdal' extra: "
                    "pip install 'gcs-planner[gdal]'")


def test_suffixes_leave_our_own_readers_theirs():
    assert set(GDAL_SUFFIXES) >= {".asc", ".img", ".dt0", ".dt1", ".dt2", ".bil", ".flt"}
    assert not {".tif", ".tiff", ".hgt", ".vrt", ".npz"} & set(GDAL_SUFFIXES)
