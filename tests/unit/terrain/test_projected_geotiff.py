"""Projected GeoTIFFs: GeoKeys -> CRS, posts exact at their centres, NODATA, vertical datums,
errors that name what was not understood. Tiles are written here with tifffile; each one's
georeference is checked independently with pyproj's own transform of the reference EPSG CRS."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import tifffile
from pyproj import CRS, Transformer

from gcs_planner.errors import InputError
from gcs_planner.terrain.geokey_directory import encode_geokeys, parse_geokeys
from gcs_planner.terrain.geokeys import projected_crs
from gcs_planner.terrain.geotiff import read_geotiff
from gcs_planner.terrain.projected import ProjectedDem

ROWS, COLS = 40, 50
US_FT = 1200 / 3937


def write_tile(path: Path, values: dict, *, x: float, y: float, d: float,
               heights: np.ndarray | None = None, nodata: str | None = None,
               scale_y: float | None = None, extra=()) -> Path:
    """A one-band GeoTIFF whose tiepoint is raster (0, 0) at model (x, y)."""
    directory, doubles, ascii = encode_geokeys(values)
    tags = [(33550, "d", 3, (d, d if scale_y is None else scale_y, 0.0), True),
            (33922, "d", 6, (0.0, 0.0, 0.0, x, y, 0.0), True),
            (34735, "H", len(directory), directory, True), *extra]
    if doubles:
        tags.append((34736, "d", len(doubles), doubles, True))
    if ascii:
        tags.append((34737, "s", 0, ascii, True))
    if nodata is not None:
        tags.append((42113, "s", 0, nodata, True))
    tifffile.imwrite(path, known_heights() if heights is None else heights, metadata=None,
                     extratags=tags)
    return path


def known_heights() -> np.ndarray:
    """Linear in row and column, so bilinear interpolation is exact between posts too."""
    r, c = np.mgrid[0:ROWS, 0:COLS]
    return (250.0 + 1.5 * r + 0.75 * c).astype(np.float32)


MGA48_KEYS = {1024: 1, 1025: 1, 2048: 4283, 3072: 32767, 3073: "GDA94 / MGA zone 48",
              3074: 32767, 3075: 1, 3076: 9001, 3080: 105.0, 3081: 0.0, 3082: 500000.0,
              3083: 10000000.0, 3092: 0.9996}
# Lambert-93's parameters spelled out as a user-defined LCC 2SP (false origin keys).
LCC_KEYS = {1024: 1, 1025: 1, 2048: 4171, 3072: 32767, 3075: 8, 3078: 49.0, 3079: 44.0,
            3084: 3.0, 3085: 46.5, 3086: 700000.0, 3087: 6600000.0}
# NAD83 / Colorado Central (ftUS) as user-defined: false origin in US survey feet.
FTUS_KEYS = {1024: 1, 1025: 1, 2048: 4269, 3072: 32767, 3075: 8, 3076: 9003, 3078: 39.75,
             3079: 38.45, 3084: -105.5, 3085: 37.0 + 50 / 60, 3086: 3000000.0,
             3087: 1000000.0}

# name, GeoKeys, (x, y) of the tiepoint, pixel size, reference EPSG, what info names
TILES = [
    ("utm_north", {1024: 1, 1025: 1, 3072: 32633}, (500000.0, 5400000.0), 1.0, 32633,
     "EPSG:32633 WGS 84 / UTM zone 33N"),
    ("utm_south", {1024: 1, 1025: 1, 3072: 32756}, (300000.0, 6250000.0), 2.0, 32756,
     "EPSG:32756 WGS 84 / UTM zone 56S"),
    ("mga48", {1024: 1, 1025: 1, 3072: 28348}, (400000.0, 8870000.0), 5.0, 28348,
     "EPSG:28348 GDA94 / MGA zone 48"),
    ("mga48_user_defined", MGA48_KEYS, (400000.0, 8870000.0), 5.0, 28348,
     "GDA94 / MGA zone 48"),
    ("laea_europe", {1024: 1, 1025: 1, 3072: 3035}, (4321000.0, 3210000.0), 25.0, 3035,
     "EPSG:3035 ETRS89-extended / LAEA Europe"),
    ("lcc_user_defined", LCC_KEYS, (650000.0, 6862000.0), 2.0, 2154, "Lambert Conic"),
    ("us_survey_feet", {1024: 1, 1025: 1, 3072: 2232}, (3140000.0, 1700000.0), 3.0, 2232,
     "EPSG:2232 NAD83 / Colorado Central (ftUS)"),
    ("us_survey_feet_user_defined", FTUS_KEYS, (3140000.0, 1700000.0), 3.0, 2232,
     "Lambert Conic Conformal (2SP) on NAD83"),
]
POSTS = [(0, 0), (0, COLS - 1), (ROWS - 1, 0), (ROWS - 1, COLS - 1), (17, 23)]


def reference(epsg: int) -> tuple[Transformer, Transformer]:
    crs = CRS.from_epsg(epsg)
    return (Transformer.from_crs(crs.geodetic_crs, crs, always_xy=True),
            Transformer.from_crs(crs, crs.geodetic_crs, always_xy=True))


@pytest.mark.parametrize(("name", "keys", "tie", "d", "epsg", "label"), TILES,
                         ids=[t[0] for t in TILES])
def test_projected_tile_reads_on_its_own_posts(tmp_path, name, keys, tie, d, epsg, label):
    dem = read_geotiff(write_tile(tmp_path / f"{name}.tif", keys, x=tie[0], y=tie[1], d=d))
    assert isinstance(dem, ProjectedDem)
    assert label in dem.describe_crs()
    # PixelIsArea: post (0, 0) is half a pixel inside the tiepoint corner.
    assert (dem.x0, dem.y0, dem.dx, dem.dy) == (tie[0] + d / 2, tie[1] - d / 2, d, d)
    to_grid, to_geodetic = reference(epsg)
    heights = known_heights()
    for r, c in POSTS:
        x, y = dem.x0 + c * d, dem.y0 - r * d
        lon, lat = to_geodetic.transform(x, y)  # the post, by the reference CRS alone
        assert dem.height_at(lat, lon) == pytest.approx(heights[r, c], abs=0.01)
        lat_r, lon_r = dem.post_lat_lon(r, c)  # the reader's own post, mapped back by pyproj
        back = to_grid.transform(float(lon_r), float(lat_r))
        assert back == pytest.approx((x, y), abs=1e-3 / dem.unit_m)


@pytest.mark.parametrize(("name", "keys", "tie", "d", "epsg", "label"), TILES,
                         ids=[t[0] for t in TILES])
def test_between_posts_the_height_is_bilinear(tmp_path, name, keys, tie, d, epsg, label):
    dem = read_geotiff(write_tile(tmp_path / f"{name}.tif", keys, x=tie[0], y=tie[1], d=d))
    _, to_geodetic = reference(epsg)
    for r, c in [(3.5, 7.25), (20.1, 41.9), (0.5, 0.5)]:
        lon, lat = to_geodetic.transform(dem.x0 + c * d, dem.y0 - r * d)
        assert dem.height_at(lat, lon) == pytest.approx(250.0 + 1.5 * r + 0.75 * c, abs=0.01)


def test_user_defined_grid_is_the_same_crs_as_its_epsg_twin(tmp_path):
    keys = parse_geokeys(*encode_geokeys(MGA48_KEYS), Path("mga.tif"))
    assert projected_crs(keys).equals(CRS.from_epsg(28348))


def test_us_survey_feet_grid_reports_metres(tmp_path):
    dem = read_geotiff(write_tile(tmp_path / "ft.tif", FTUS_KEYS, x=3140000.0, y=1700000.0,
                                  d=3.0))
    assert dem.unit_m == pytest.approx(US_FT, rel=1e-12)
    assert dem.spacing_m == pytest.approx((3 * US_FT, 3 * US_FT), rel=1e-12)
    assert "0.9144 m" in dem.resolution
    assert "height unit not stated" in dem.vertical_datum


# Builder checks without tiles: GeoKeys of a known projection give the EPSG CRS's grid.
METHOD_CASES = [
    ("lcc_1sp_grads_paris", 27572, {2048: 4807, 2054: 9105, 3075: 9, 3081: 52.0,
                                    3080: 0.0, 3092: 0.99987742, 3082: 600000.0,
                                    3083: 2200000.0}, (2.35, 48.85)),
    ("albers", 3577, {2048: 4283, 3075: 11, 3078: -18.0, 3079: -36.0, 3081: 0.0,
                      3080: 132.0}, (133.9, -23.7)),
    ("laea", 3035, {2048: 4258, 3075: 10, 3089: 52.0, 3088: 10.0, 3082: 4321000.0,
                    3083: 3210000.0}, (8.5, 47.3)),
    ("polar_stereo_b", 3031, {2048: 4326, 3075: 15, 3081: -71.0, 3095: 0.0}, (166.7, -77.8)),
    ("polar_stereo_a", 5041, {2048: 4326, 3075: 15, 3081: 90.0, 3095: 0.0, 3092: 0.994,
                              3082: 2000000.0, 3083: 2000000.0}, (-40.0, 81.0)),
    ("hotine_a", 3168, {2048: 4751, 3075: 3, 3089: 4.0, 3088: 102.25, 3094: 323.0257905,
                        3096: 323.130102361111, 3093: 0.99984, 3082: 804670.24,
                        3083: 0.0}, (101.7, 3.15)),
    ("hotine_b", 29873, {2048: 4298, 3075: 9815, 3089: 4.0, 3088: 115.0,
                         3094: 53.3158204722222, 3096: 53.1301023611111, 3093: 0.99984,
                         3090: 590476.87, 3091: 442857.65}, (116.07, 5.98)),
    ("tm_from_projection_code", 28348, {2048: 4283, 3074: 17348}, (105.6, -10.45)),
    ("tm_datum_and_ellipsoid_axes", 28348, {2048: 32767, 2050: 32767, 2057: 6378137.0,
                                           2059: 298.257222101, 3075: 1, 3080: 105.0,
                                           3092: 0.9996, 3082: 500000.0,
                                           3083: 10000000.0}, (105.6, -10.45)),
]


@pytest.mark.parametrize(("name", "epsg", "values", "lon_lat"), METHOD_CASES,
                         ids=[c[0] for c in METHOD_CASES])
def test_projection_from_parameters_matches_its_epsg_crs(name, epsg, values, lon_lat):
    keys = parse_geokeys(*encode_geokeys({1024: 1, 3072: 32767, **values}), Path(f"{name}.tif"))
    ours = Transformer.from_crs(CRS.from_epsg(epsg).geodetic_crs, projected_crs(keys),
                                always_xy=True)
    to_grid, _ = reference(epsg)
    for dlon, dlat in [(0.0, 0.0), (0.05, -0.03), (-0.08, 0.06)]:
        lon, lat = lon_lat[0] + dlon, lon_lat[1] + dlat
        assert ours.transform(lon, lat) == pytest.approx(to_grid.transform(lon, lat), abs=1e-3)


def test_pixel_is_point_tiepoint_is_the_post_itself(tmp_path):
    area = read_geotiff(write_tile(tmp_path / "a.tif", {1024: 1, 1025: 1, 3072: 32633},
                                   x=500000.0, y=5400000.0, d=2.0))
    point = read_geotiff(write_tile(tmp_path / "p.tif", {1024: 1, 1025: 2, 3072: 32633},
                                    x=500000.0, y=5400000.0, d=2.0))
    assert (area.x0, area.y0) == (500001.0, 5399999.0)
    assert (point.x0, point.y0) == (500000.0, 5400000.0)
    _, to_geodetic = reference(32633)
    lon, lat = to_geodetic.transform(500000.0, 5400000.0)  # the tiepoint itself
    assert point.height_at(lat, lon) == pytest.approx(250.0, abs=0.01)  # post (0, 0)
    assert np.isnan(area.height_at(lat, lon))  # the outer corner: outside the posts
    lon, lat = to_geodetic.transform(500001.0, 5399999.0)
    assert area.height_at(lat, lon) == pytest.approx(250.0, abs=0.01)
    assert point.height_at(lat, lon) == pytest.approx(250.0 + 0.5 * 1.5 + 0.5 * 0.75, abs=0.01)


def test_south_up_raster_is_flipped_to_rows_north_to_south(tmp_path):
    dem = read_geotiff(write_tile(tmp_path / "s.tif", {1024: 1, 1025: 2, 3072: 32633},
                                  x=500000.0, y=5400000.0, d=2.0, scale_y=-2.0,
                                  heights=known_heights()[::-1]))
    assert dem.y0 == 5400000.0 + (ROWS - 1) * 2.0
    np.testing.assert_array_equal(dem.heights, known_heights())


@pytest.mark.parametrize(("dtype", "text", "value"), [
    (np.int16, "-32768", -32768), (np.float32, "-9999", -9999.0),
    (np.float32, "3.4e38", 3.4e38), (np.float32, "-3.4028234663852886e+38", -3.4028235e38),
    (np.float32, "nan", np.nan), (np.int32, "-9999.0", -9999),
])
def test_gdal_nodata_becomes_unknown_ground_and_is_counted(tmp_path, dtype, text, value):
    h = known_heights().astype(dtype)
    h[2, 3] = h[10, 11] = h[39, 49] = dtype(value)
    dem = read_geotiff(write_tile(tmp_path / "n.tif", {1024: 1, 3072: 32633}, x=500000.0,
                                  y=5400000.0, d=1.0, heights=h, nodata=text))
    assert dem.void_count == 3 and np.isnan(dem.heights[10, 11])
    assert dem.heights[0, 0] == 250.0


def test_zero_height_is_ground_without_a_nodata_tag(tmp_path):
    h = known_heights().astype(np.int16)
    h[0, 0] = 0
    dem = read_geotiff(write_tile(tmp_path / "z.tif", {1024: 1, 3072: 32633}, x=500000.0,
                                  y=5400000.0, d=1.0, heights=h))
    assert dem.heights[0, 0] == 0.0 and dem.void_count == 0
    geographic = write_tile(tmp_path / "g.tif", {1024: 2, 2048: 4326}, x=10.0, y=50.0,
                            d=0.001, heights=h)
    assert read_geotiff(geographic).heights[0, 0] == 0.0  # sea level, not a void


@pytest.mark.parametrize(("extra_keys", "wkt", "label"), [
    ({}, None, "unknown (assumed EGM96 AMSL)"),
    ({4096: 5773}, None, "EGM96 height (EPSG:5773)"),
    ({4096: 5711}, None, "AHD height (EPSG:5711)"),
    ({4096: 32767, 4098: 5111}, None, "Australian Height Datum (VerticalDatumGeoKey 5111)"),
    ({}, "compound", "EGM96 height"),
])
def test_vertical_datum_is_what_the_file_says(tmp_path, extra_keys, wkt, label):
    extra = []
    if wkt:
        text = CRS.from_user_input("EPSG:28348+5773").to_wkt("WKT1_GDAL")
        item = text.replace("&", "&amp;").replace('"', "&quot;")
        extra = [(42112, "s", 0, f'<GDALMetadata><Item name="SRS">{item}</Item>'
                                 "</GDALMetadata>", True)]
    keys = {1024: 1, 3072: 32767 if wkt else 28348, **extra_keys}
    dem = read_geotiff(write_tile(tmp_path / "v.tif", keys, x=400000.0, y=8870000.0, d=5.0,
                                  extra=extra))
    assert label in dem.vertical_datum
    assert dem.describe_crs().endswith("GDA94 / MGA zone 48")


def test_heights_in_feet_are_converted_to_metres(tmp_path):
    dem = read_geotiff(write_tile(tmp_path / "f.tif", {**FTUS_KEYS, 4096: 6360, 4099: 9003},
                                  x=3140000.0, y=1700000.0, d=3.0))
    assert dem.heights[0, 0] == pytest.approx(250.0 * US_FT, rel=1e-12)
    assert "NAVD88 height (ftUS) (EPSG:6360)" in dem.vertical_datum


def test_esri_pe_string_names_a_user_defined_crs(tmp_path):
    wkt = CRS.from_epsg(28348).to_wkt("WKT1_ESRI")
    dem = read_geotiff(write_tile(tmp_path / "e.tif",
                                  {1024: 1, 3072: 32767, 3073: f"ESRI PE String = {wkt}"},
                                  x=400000.0, y=8870000.0, d=5.0))
    assert "MGA" in dem.describe_crs() and "48" in dem.describe_crs()
    _, to_geodetic = reference(28348)
    lon, lat = to_geodetic.transform(dem.x0, dem.y0)
    assert dem.height_at(lat, lon) == pytest.approx(250.0, abs=0.01)


@pytest.mark.parametrize(("keys", "message"), [
    ({1024: 1, 3072: 12345}, r"ProjectedCSTypeGeoKey \(3072\) = 12345: not an EPSG code"),
    ({1024: 1, 3072: 4326}, r"ProjectedCSTypeGeoKey \(3072\) = 4326 is WGS 84, not a "
                            "projected CRS"),
    ({1024: 1, 2048: 4326, 3072: 32767}, r"no ProjectedCSTypeGeoKey \(3072\), "
                                         r"ProjectionGeoKey \(3074\) or ProjCoordTransGeoKey"),
    ({1024: 1, 2048: 4326, 3072: 32767, 3075: 2},
     r"ProjCoordTransGeoKey \(3075\) = 2 \(TransvMercator_Modified_Alaska\): a projection "
     "method this reader does not support"),
    ({1024: 1, 3072: 32767, 3075: 1}, r"GeographicTypeGeoKey \(2048\) is user-defined or "
                                      "missing, and neither GeogGeodeticDatumGeoKey"),
    ({1024: 1, 2048: 4326, 3072: 32767, 3075: 1, 3076: 9999},
     r"ProjLinearUnitsGeoKey \(3076\) = 9999: not an EPSG linear unit"),
    ({1024: 1, 2048: 4326, 3072: 32767, 3075: 1, 3076: 32767},
     r"ProjLinearUnitsGeoKey \(3076\) is user-defined \(32767\) without "
     r"ProjLinearUnitSizeGeoKey \(3077\)"),
    ({1024: 1, 2048: 4326, 2054: 9199, 3072: 32767, 3075: 1},
     r"GeogAngularUnitsGeoKey \(2054\) = 9199: not an angular unit"),
    ({1024: 1, 3072: 2053}, r"Lo29 has axes pointing west and south"),
    ({1024: 1, 3072: 28348, 4096: 1}, r"VerticalCSTypeGeoKey \(4096\) = 1: not an EPSG "
                                      "vertical code"),
])
def test_what_is_not_understood_is_named_in_one_line(tmp_path, keys, message):
    path = write_tile(tmp_path / "bad.tif", keys, x=400000.0, y=8870000.0, d=5.0)
    with pytest.raises(InputError, match=message) as info:
        read_geotiff(path)
    text = str(info.value)
    assert text.startswith(f"{path}: ") and "\n" not in text and "damaged" not in text


def test_a_key_pointing_into_a_missing_or_short_tag_is_named(tmp_path):
    directory = [1, 1, 0, 3, 1024, 0, 1, 1, 3072, 0, 1, 32767, 3082, 34736, 1, 0]
    path = tmp_path / "k.tif"
    tifffile.imwrite(path, known_heights(), metadata=None, extratags=[
        (33550, "d", 3, (1.0, 1.0, 0.0), True), (33922, "d", 6, (0, 0, 0, 5e5, 5e6, 0), True),
        (34735, "H", len(directory), directory, True)])
    with pytest.raises(InputError, match=r"ProjFalseEastingGeoKey \(3082\) refers to "
                       r"GeoDoubleParamsTag \(34736\), which the file does not have"):
        read_geotiff(path)
    keys = parse_geokeys([1, 1, 0, 1, 3082, 34736, 2, 0], [1.0, 2.0], None, Path("x.tif"))
    with pytest.raises(InputError, match=r"x.tif: ProjFalseEastingGeoKey \(3082\) should be "
                       r"one number \(DOUBLE\), got \(1.0, 2.0\)"):
        keys.number(3082)
    with pytest.raises(InputError, match=r"points past the end of GeoDoubleParamsTag"):
        parse_geokeys([1, 1, 0, 1, 3082, 34736, 2, 1], [1.0], None, Path("x.tif"))
    with pytest.raises(InputError, match=r"GeoKeyDirectoryTag \(34735\) says 2 keys but "
                       "holds 1"):
        parse_geokeys([1, 1, 0, 2, 1024, 0, 1, 1], None, None, Path("x.tif"))


def test_bad_gdal_nodata_text_is_named(tmp_path):
    path = write_tile(tmp_path / "n.tif", {1024: 1, 3072: 32633}, x=5e5, y=5e6, d=1.0,
                      nodata="none")
    with pytest.raises(InputError, match=r"n.tif: GDAL_NODATA tag \(42113\) = 'none' is not "
                       "a number"):
        read_geotiff(path)


def test_encoded_directory_is_the_spec_layout():
    directory, doubles, ascii = encode_geokeys({3082: 500000.0, 1024: 1, 3073: "MGA 48"})
    assert directory == [1, 1, 1, 3, 1024, 0, 1, 1, 3073, 34737, 7, 0, 3082, 34736, 1, 0]
    assert (doubles, ascii) == ([500000.0], "MGA 48|")


def test_geographic_path_does_not_import_pyproj(tmp_path):
    path = write_tile(tmp_path / "g.tif", {1024: 2, 2048: 4326}, x=10.0, y=50.0, d=0.001)
    code = ("import sys; from gcs_planner.terrain.geotiff import read_geotiff; "
            f"d = read_geotiff({str(path)!r}); print(type(d).__name__, 'pyproj' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["Dem", "False"]


@pytest.mark.slow
def test_random_byte_damage_to_a_projected_tile_gives_a_dem_or_one_input_error(tmp_path):
    path = write_tile(tmp_path / "u.tif", {**MGA48_KEYS, 4096: 5711}, x=4e5, y=8.87e6, d=5.0)
    data = path.read_bytes()
    rng = np.random.default_rng(24)
    outcomes = {"dem": 0, "input": 0}
    for _ in range(400):
        damaged = bytearray(data)
        for i in rng.integers(0, len(data), size=rng.integers(1, 4)):
            damaged[i] = int(rng.integers(0, 256))
        path.write_bytes(bytes(damaged))
        try:
            read_geotiff(path)
            outcomes["dem"] += 1
        except InputError as err:
            assert "\n" not in str(err)
            outcomes["input"] += 1
    assert outcomes["input"] > 0 and outcomes["dem"] > 0


@pytest.mark.slow
def test_random_geokey_values_give_a_dem_or_one_input_error(tmp_path):
    rng = np.random.default_rng(5)
    base = dict(MGA48_KEYS)
    outcomes = {"dem": 0, "input": 0}
    for n in range(300):
        keys = dict(base)
        for key in rng.choice(sorted(base), size=rng.integers(1, 4), replace=False):
            key = int(key)
            if isinstance(base[key], int):
                keys[key] = int(rng.choice([0, 1, 2, 9, 15, 9815, 32767, 4326, 9001,
                                            int(rng.integers(0, 65536))]))
            elif isinstance(base[key], float):
                keys[key] = float(rng.choice([0.0, -1.0, 1e9, np.nan, 90.0, -90.0, 1e-9]))
        path = write_tile(tmp_path / f"k{n}.tif", keys, x=4e5, y=8.87e6, d=5.0)
        try:
            read_geotiff(path)
            outcomes["dem"] += 1
        except InputError as err:
            assert "\n" not in str(err) and "damaged" not in str(err)
            outcomes["input"] += 1
    assert outcomes["input"] > 0 and outcomes["dem"] > 0


def test_a_gdal_nodata_tifffile_cannot_parse_is_no_sign_of_damage(tmp_path):
    h = known_heights().astype(np.int16)
    h[1, 1] = -9999
    path = write_tile(tmp_path / "g.tif", {1024: 2, 2048: 4326}, x=10.0, y=50.0, d=0.001,
                      heights=h, nodata="-9999.0")  # tifffile logs: not an int16 literal
    dem = read_geotiff(path)
    assert dem.void_count == 1 and dem.heights[0, 0] == 250.0
    nad83 = write_tile(tmp_path / "n.tif", {1024: 2, 2048: 4269}, x=10.0, y=50.0, d=0.001,
                       heights=h, nodata="-9999.0")
    with pytest.raises(InputError, match="EPSG:4326") as info:
        read_geotiff(nad83)
    assert "damaged" not in str(info.value)
