from pathlib import Path

import numpy as np
import pytest
import tifffile
from shared_data import terrain_sample

from gcs_planner.errors import InputError
from gcs_planner.terrain import geotiff
from gcs_planner.terrain.dem import Dem
from gcs_planner.terrain.geotiff import read_geotiff, write_geotiff
from gcs_planner.terrain.srtm import read_hgt

COPERNICUS = "Copernicus_DSM_10_N45_00_E005_00_DEM.tif"




def geokeys(*pairs: tuple[int, int]) -> list[int]:
    out = [1, 1, 0, len(pairs)]
    for key, value in pairs:
        out += [key, 0, 1, value]
    return out


WGS84_AREA = geokeys((1024, 2), (1025, 1), (2048, 4326))
WGS84_POINT = geokeys((1024, 2), (1025, 2), (2048, 4326))


def write_tiff(path: Path, data: np.ndarray, keys: list[int] | None,
               scale=(0.25, 0.25, 0.0), tie=(0.0, 0.0, 0.0, 10.0, 50.0, 0.0),
               nodata: str | None = None, extra=()) -> Path:
    tags = list(extra)
    if scale is not None:
        tags.append((33550, "d", 3, scale, True))
    if tie is not None:
        tags.append((33922, "d", len(tie), tie, True))
    if keys is not None:
        tags.append((34735, "H", len(keys), keys, True))
    if nodata is not None:
        tags.append((42113, "s", 0, nodata, True))
    tifffile.imwrite(path, data, metadata=None, extratags=tags)
    return path


def grid() -> np.ndarray:
    r, c = np.mgrid[0:5, 0:4]
    return (100 + 10 * r + c).astype(np.int16)


def test_pixel_is_area_tiepoint_is_moved_half_a_pixel_to_the_post(tmp_path):
    dem = read_geotiff(write_tiff(tmp_path / "a.tif", grid(), WGS84_AREA))
    # The tiepoint is the outer corner of pixel (0, 0); its centre is half a pixel inside.
    assert (dem.lat0, dem.lon0) == (50.0 - 0.125, 10.0 + 0.125)
    assert (dem.dlat, dem.dlon) == (0.25, 0.25)
    assert dem.height(49.875, 10.125) == 100.0
    assert dem.height(49.875 - 4 * 0.25, 10.125 + 3 * 0.25) == 143.0
    assert np.isnan(dem.height(50.0, 10.0))


def test_pixel_is_point_tiepoint_is_the_post_itself(tmp_path):
    dem = read_geotiff(write_tiff(tmp_path / "p.tif", grid(), WGS84_POINT))
    assert (dem.lat0, dem.lon0) == (50.0, 10.0)
    assert dem.height(50.0, 10.0) == 100.0
    assert dem.height(49.0, 10.75) == 143.0


def test_tiepoint_at_another_pixel_and_raster_type_default_to_area(tmp_path):
    keys = geokeys((1024, 2), (2048, 4326))  # no GTRasterTypeGeoKey: PixelIsArea by spec
    tie = (2.0, 1.0, 0.0, 10.5, 49.75, 0.0)  # pixel corner (2, 1) at (10.5 E, 49.75 N)
    dem = read_geotiff(write_tiff(tmp_path / "t.tif", grid(), keys, tie=tie))
    assert (dem.lat0, dem.lon0) == (50.0 - 0.125, 10.0 + 0.125)


def test_negative_y_scale_is_flipped_to_rows_north_to_south(tmp_path):
    path = write_tiff(tmp_path / "s.tif", grid()[::-1], WGS84_POINT,
                      scale=(0.25, -0.25, 0.0), tie=(0.0, 0.0, 0.0, 10.0, 49.0, 0.0))
    dem = read_geotiff(path)
    assert dem.lat0 == 50.0
    np.testing.assert_array_equal(dem.heights, grid())


def test_gdal_nodata_and_nan_become_voids(tmp_path):
    data = grid()
    data[2, 1] = -32767
    dem = read_geotiff(write_tiff(tmp_path / "n.tif", data, WGS84_POINT, nodata="-32767"))
    assert dem.void_count == 1 and np.isnan(dem.heights[2, 1])
    floats = grid().astype(np.float32)
    floats[0, 0] = np.nan
    dem = read_geotiff(write_tiff(tmp_path / "f.tif", floats, WGS84_POINT, nodata="nan"))
    assert dem.void_count == 1 and dem.heights[0, 1] == 101.0


@pytest.mark.parametrize("point", [False, True])
def test_writer_round_trips_heights_georeference_and_voids(tmp_path, point):
    h = grid().astype(float)
    h[1, 1] = np.nan
    dem = Dem(h, lat0=45.5, lon0=-71.25, dlat=0.25, dlon=0.5)
    back = read_geotiff(write_geotiff(dem, tmp_path / "w.tif", pixel_is_point=point,
                                      vertical_epsg=5773))
    np.testing.assert_array_equal(back.heights, dem.heights)
    assert (back.lat0, back.lon0, back.dlat, back.dlon) == (45.5, -71.25, 0.25, 0.5)
    assert back.vertical_datum == "EGM96 geoid (EPSG:5773)"
    with tifffile.TiffFile(tmp_path / "w.tif") as tif:
        tie = tif.geotiff_metadata["ModelTiepoint"]
        assert tif.pages.first.compression == tifffile.COMPRESSION.ADOBE_DEFLATE
    assert tie[3] == (-71.25 if point else -71.5)


def test_a_projected_geotiff_is_read_on_its_own_grid_naming_its_crs(tmp_path):
    from gcs_planner.terrain.projected import ProjectedDem

    keys = geokeys((1024, 1), (1025, 1), (3072, 32632))
    path = write_tiff(tmp_path / "utm.tif", grid(), keys)
    dem = read_geotiff(path)
    assert isinstance(dem, ProjectedDem)
    assert dem.describe_crs() == "EPSG:32632 WGS 84 / UTM zone 32N"


def test_other_geographic_crs_is_refused(tmp_path):
    path = write_tiff(tmp_path / "nad83.tif", grid(), geokeys((1024, 2), (2048, 4269)))
    with pytest.raises(InputError, match="nad83.tif: geographic CRS must be EPSG:4326.*4269"):
        read_geotiff(path)


def test_tiff_without_georeference_is_refused(tmp_path):
    path = write_tiff(tmp_path / "plain.tif", grid(), None, scale=None, tie=None)
    with pytest.raises(InputError, match="plain.tif: no georeference"):
        read_geotiff(path)


def test_rotated_raster_is_refused(tmp_path):
    matrix = (0.25, 0.01, 0, 10, 0.01, -0.25, 0, 50, 0, 0, 0, 0, 0, 0, 0, 1)
    path = write_tiff(tmp_path / "rot.tif", grid(), WGS84_AREA, scale=None, tie=None,
                      extra=[(34264, "d", 16, matrix, True)])
    with pytest.raises(InputError, match="rot.tif: rotated/sheared raster"):
        read_geotiff(path)


def test_not_a_tiff_and_multiband_are_refused(tmp_path):
    junk = tmp_path / "junk.tif"
    junk.write_bytes(b"hello, not a tiff")
    with pytest.raises(InputError, match="junk.tif: not a TIFF file"):
        read_geotiff(junk)
    rgb = np.zeros((5, 4, 3), dtype=np.uint8)
    path = write_tiff(tmp_path / "rgb.tif", rgb, WGS84_AREA)
    with pytest.raises(InputError, match="rgb.tif: expected one band"):
        read_geotiff(path)


DEFAULT_TILE = Path(__file__).resolve().parents[3] / "terrain" / "default_N46W030.tif"


@pytest.mark.parametrize("size", [5000, 20000, 300000])
def test_truncated_deflate_tiff_is_an_input_error_naming_the_file(tmp_path, size):
    cut = tmp_path / "cut.tif"
    cut.write_bytes(DEFAULT_TILE.read_bytes()[:size])
    with pytest.raises(InputError, match=r"cut\.tif: truncated or corrupt") as info:
        read_geotiff(cut)
    assert "\n" not in str(info.value)


def test_truncated_uncompressed_tiff_is_an_input_error_naming_the_file(tmp_path):
    rng = np.random.default_rng(3)
    dem = Dem(rng.uniform(0, 900, (200, 200)), lat0=46.0, lon0=7.0, dlat=1e-3, dlon=1e-3)
    data = geotiff.geotiff_bytes(dem, compress=False)
    cut = tmp_path / "half.tif"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match=r"half\.tif: truncated or corrupt"):
        read_geotiff(cut)


def test_lzw_without_imagecodecs_gives_one_clear_line(tmp_path, monkeypatch):
    path = write_tiff(tmp_path / "lzw.tif", grid(), WGS84_AREA)
    with tifffile.TiffFile(path) as tif:
        offset = tif.pages.first.tags["Compression"].valueoffset
    data = bytearray(path.read_bytes())
    data[offset:offset + 2] = (5).to_bytes(2, "little")  # mark the strips as LZW
    path.write_bytes(bytes(data))
    monkeypatch.setattr(geotiff, "_have_imagecodecs", lambda: False)
    with pytest.raises(InputError) as info:
        read_geotiff(path)
    message = str(info.value)
    assert message.startswith(str(path)) and "\n" not in message
    assert "LZW-compressed GeoTIFF needs imagecodecs" in message
    assert "gcs-planner[compression]" in message


def test_real_n43e006_hgt_and_tiff_agree_everywhere():
    hgt = read_hgt(terrain_sample("N43E006.hgt"))
    tif = read_geotiff(terrain_sample("N43E006.tiff"))
    np.testing.assert_array_equal(tif.heights, hgt.heights)
    # Tiepoints in the file are rounded to 9 decimals: positions agree to ~1e-9 degree.
    for a, b in [(tif.lat0, hgt.lat0), (tif.lon0, hgt.lon0), (tif.dlat, hgt.dlat)]:
        assert a == pytest.approx(b, abs=1e-8)
    rng = np.random.default_rng(3)
    lat = np.concatenate([43 + rng.random(20000), [43.0, 44.0, 43.0, 44.0]])
    lon = np.concatenate([6 + rng.random(20000), [6.0, 6.0, 7.0, 7.0]])
    np.testing.assert_allclose(tif.height(lat, lon), hgt.height(lat, lon), rtol=0, atol=1e-3)
    rows, cols = np.mgrid[0:1201:40, 0:1201:40]
    np.testing.assert_allclose(tif.height(*hgt.post_lat_lon(rows, cols)), hgt.heights[rows, cols],
                               rtol=0, atol=1e-3)


def test_real_copernicus_point_tile_has_its_peak_at_the_stated_place():
    dem = read_geotiff(terrain_sample(COPERNICUS))
    assert dem.shape == (500, 500) and dem.void_count == 0
    assert "EGM2008" in dem.vertical_datum
    row, col = np.unravel_index(np.argmax(dem.heights), dem.shape)
    lat, lon = dem.post_lat_lon(row, col)
    assert dem.heights[row, col] == 2854.0
    assert (float(lat), float(lon)) == pytest.approx((45.16691, 5.98714), abs=6e-6)
    assert dem.height(lat, lon) == 2854.0
    assert (dem.bounds.south, dem.bounds.west) == pytest.approx((45.000861, 5.000861), abs=1e-6)


def _small_tiff(compress: bool) -> bytes:
    dem = Dem(np.arange(20.0).reshape(4, 5), lat0=1.0, lon0=1.0, dlat=0.5, dlon=0.5)
    return geotiff.geotiff_bytes(dem, compress=compress)


def test_an_8_byte_tif_is_not_a_geotiff_naming_the_file(tmp_path):
    path = tmp_path / "tiny.tif"
    path.write_bytes(b"II*\x00\x08\x00\x00\x00")
    with pytest.raises(InputError) as info:
        read_geotiff(path)
    assert str(info.value) == f"{path}: not a GeoTIFF: file too short (8 bytes)"


def test_a_header_pointing_past_the_end_has_no_image(tmp_path):
    path = tmp_path / "empty.tif"
    path.write_bytes(b"II*\x00" + (4096).to_bytes(4, "little") + b"\x00" * 40)
    with pytest.raises(InputError, match=r"empty.tif: not a GeoTIFF: no image in the file"):
        read_geotiff(path)


@pytest.mark.parametrize("compress", [True, False])
def test_truncated_at_every_offset_only_input_errors_escape(tmp_path, compress):
    data = _small_tiff(compress)
    path = tmp_path / "cut.tif"
    assert read_geotiff(_write(path, data)).heights.shape == (4, 5)
    for n in range(len(data)):
        with pytest.raises(InputError) as info:
            read_geotiff(_write(path, data[:n]))
        assert str(info.value).startswith(f"{path}: ") and "\n" not in str(info.value), n


@pytest.mark.slow
def test_random_byte_damage_gives_a_dem_or_an_input_error(tmp_path):
    rng = np.random.default_rng(14)
    data = _small_tiff(True)
    path = tmp_path / "damaged.tif"
    outcomes = {"dem": 0, "input": 0}
    for _ in range(300):
        damaged = bytearray(data)
        for i in rng.integers(0, len(data), size=rng.integers(1, 4)):
            damaged[i] = int(rng.integers(0, 256))
        try:
            read_geotiff(_write(path, bytes(damaged)))
            outcomes["dem"] += 1
        except InputError as err:
            assert "\n" not in str(err)
            outcomes["input"] += 1
    assert outcomes["input"] > 0


def test_a_raster_larger_than_the_cap_is_refused_before_decoding(tmp_path, monkeypatch):
    monkeypatch.setattr(geotiff, "MAX_POSTS", 19)
    path = _write(tmp_path / "big.tif", _small_tiff(False))
    with pytest.raises(InputError, match=r"raster is 4 x 5 posts, more than the 19 this "
                       "reader loads; crop it"):
        read_geotiff(path)


def test_tifffile_warnings_about_a_damaged_file_stay_off_the_log(tmp_path, caplog):
    data = _small_tiff(False)
    with pytest.raises(InputError, match="truncated or corrupt raster") as info:
        read_geotiff(_write(tmp_path / "cut.tif", data[:250]))
    assert "\n" not in str(info.value)
    assert not [r for r in caplog.records if r.name.startswith("tifffile")]


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path
