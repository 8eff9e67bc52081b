"""Vertical datums: heights converted to EGM96 (ArduPilot's AMSL) with PROJ, once per post.

No PROJ grid is installed here (pyproj's data holds none): the geoid conversions are tested
by their refusal naming the grid; a real conversion is tested with EPSG's constant vertical
offsets (Kumul 34 and POM96 heights in Papua New Guinea are EGM96 - 0.87 m and - 1.58 m),
which PROJ applies without a grid.
"""

from pathlib import Path

import numpy as np
import pyproj
import pyproj.datadir
import pyproj.network
import pytest

from gcs_planner.errors import InputError
from gcs_planner.request import parse_request
from gcs_planner.terrain.dem import Dem, datum_is_amsl, datum_warning
from gcs_planner.terrain.geotiff import write_geotiff
from gcs_planner.terrain.io import DemRules, load_dem
from gcs_planner.terrain.projected import ProjectedDem
from gcs_planner.terrain.vertical import parse_vertical, stated_vertical, to_amsl

ARCSEC = 1 / 3600
KUMUL_34, POM96 = 7651, 7832  # EGM96 height to ... height: -0.87 m, -1.58 m (EPSG 7653, 7873)


def _installed(grid: str) -> bool:
    folders = [pyproj.datadir.get_data_dir(), pyproj.datadir.get_user_data_dir()]
    return any((Path(p) / grid).exists() for f in folders for p in f.split(":"))


needs_no_egm96 = pytest.mark.skipif(_installed("us_nga_egm96_15.tif"),
                                    reason="the EGM96 grid is installed here")


def _heights() -> np.ndarray:
    r, c = np.mgrid[0:12, 0:15]
    return 500.0 + 3.0 * r + 2.0 * c  # whole metres: an int16 GeoTIFF keeps them exactly


def _tile(tmp_path: Path, name: str, lat0: float, lon0: float,
          vertical_epsg: int | None) -> Path:
    dem = Dem(_heights(), lat0=lat0, lon0=lon0, dlat=ARCSEC, dlon=ARCSEC)
    return write_geotiff(dem, tmp_path / name, vertical_epsg=vertical_epsg)


@needs_no_egm96
def test_ellipsoid_heights_without_the_geoid_grid_are_refused_naming_it(tmp_path):
    tif = _tile(tmp_path, "e.tif", 46.1, 7.0, None)
    with pytest.raises(InputError) as caught:
        load_dem(tif, DemRules(vertical="ellipsoid"))
    err = caught.value
    assert err.field == "terrain.vertical" and str(tif) in str(err)
    assert "needs the PROJ grid us_nga_egm96_15.tif, which is not installed" in err.message
    assert "projsync --file us_nga_egm96_15.tif" in err.message
    assert "proj-data" in err.message and "nothing is downloaded" in err.message


@needs_no_egm96
def test_an_egm2008_file_without_the_grids_is_kept_and_said_so_on_every_plan(tmp_path):
    from gcs_planner.terrain.dem import datum_warning

    tif = _tile(tmp_path, "c.tif", 45.1, 6.0, 3855)
    dem = load_dem(tif, DemRules())
    assert np.array_equal(dem.heights, _heights())  # kept: both are mean-sea-level heights
    assert "taken as EGM96 height (grids us_nga_egm08_25.tif, us_nga_egm96_15.tif to " \
        "convert it not installed)" in dem.vertical_datum
    warning = datum_warning(dem)
    assert warning is not None and "used as ArduPilot's AMSL (EGM96) unconverted" in warning
    # asked for explicitly, the same conversion is refused naming both grids
    other = _tile(tmp_path, "u.tif", 45.1, 6.0, None)
    with pytest.raises(InputError, match="us_nga_egm08_25.tif, us_nga_egm96_15.tif, which "
                                         "are not installed") as caught:
        load_dem(other, DemRules(vertical="egm2008"))
    assert caught.value.field == "terrain.vertical"
    assert "projsync --file us_nga_egm08_25.tif` and `projsync --file us_nga_egm96_15.tif" \
        in caught.value.message
    # without rules (terrain info/height) the file's heights are read as they are
    assert np.array_equal(load_dem(tif).heights, _heights())


def test_navd88_without_its_geoid_grids_is_refused_and_network_stays_off(tmp_path):
    tif = _tile(tmp_path, "n.tif", 40.0, -105.0, None)
    before = pyproj.network.is_network_enabled()
    with pytest.raises(InputError, match=r"converting NAVD88 height \(EPSG:5703\) to EGM96 "
                                         r"height .*needs the PROJ grids? .*projsync --file "):
        load_dem(tif, DemRules(vertical="navd88"))
    assert pyproj.network.is_network_enabled() is before is False


def test_egm96_file_with_egm96_wanted_converts_nothing(tmp_path):
    tif = _tile(tmp_path, "96.tif", 46.1, 7.0, 5773)
    read = load_dem(tif)
    for rules in (DemRules(), DemRules(vertical="egm96"), DemRules(vertical="EPSG:5773")):
        dem = load_dem(tif, rules)
        assert np.array_equal(dem.heights, read.heights)
        assert dem.vertical_datum == read.vertical_datum == "EGM96 geoid (EPSG:5773)"


def test_constant_vertical_offset_is_applied_to_every_post(tmp_path):
    tif = _tile(tmp_path, "k.tif", -6.5, 143.5, KUMUL_34)
    dem = load_dem(tif, DemRules())
    np.testing.assert_allclose(dem.heights, _heights() + 0.87, rtol=0, atol=1e-9)
    assert dem.vertical_datum.startswith("EGM96 height (EPSG:5773), converted from "
                                         "EPSG:7651 by PROJ")
    assert datum_is_amsl(dem.vertical_datum) and datum_warning(dem) is None


def test_request_datum_is_used_when_the_file_states_none(tmp_path):
    tif = _tile(tmp_path, "p.tif", -9.4, 147.2, None)
    dem = load_dem(tif, DemRules(vertical=f"EPSG:{POM96}"))
    np.testing.assert_allclose(dem.heights, _heights() + 1.58, rtol=0, atol=1e-9)
    assert "POM96 height (EPSG:7832) (per [terrain] vertical; the file states 'unknown" \
        in dem.vertical_datum
    assert datum_warning(dem) is None
    unstated = load_dem(tif, DemRules())  # nothing said: EGM96 assumed, and warned of
    assert np.array_equal(unstated.heights, _heights()) and datum_warning(unstated)


def test_nodata_posts_stay_unknown_through_a_conversion(tmp_path):
    h = _heights()
    h[4, 5] = np.nan
    dem = Dem(h, lat0=-6.5, lon0=143.5, dlat=ARCSEC, dlon=ARCSEC, vertical_datum="EPSG:7651")
    out = to_amsl(dem)
    assert np.isnan(out.heights[4, 5]) and out.void_count == 1
    assert out.heights[0, 0] == pytest.approx(500.87, abs=1e-9)


def test_projected_grid_is_converted_at_its_own_posts():
    # UTM 54S posts over the Kumul 34 area (PNG, near 6.5 S 143.3 E); the offset is the
    # same everywhere, so every post gains it exactly
    grid = ProjectedDem(_heights(), x0=750000.0, y0=9280000.0, dx=5.0, dy=5.0,
                        crs="EPSG:32754")
    out = to_amsl(grid, parse_vertical("EPSG:7651"))
    assert isinstance(out, ProjectedDem) and (out.x0, out.y0, out.dx) == (750000.0, 9280000.0,
                                                                           5.0)
    np.testing.assert_allclose(out.heights, _heights() + 0.87, rtol=0, atol=1e-9)


def test_a_datum_outside_its_area_is_refused_not_assumed(tmp_path):
    tif = _tile(tmp_path, "far.tif", 46.1, 7.0, KUMUL_34)  # Kumul 34 is a PNG datum
    with pytest.raises(InputError, match=r"PROJ knows no transformation for this DEM's area "
                                         r"\(lat 46\.0969\.\.46\.1000"):
        load_dem(tif, DemRules())


def test_a_request_contradicting_the_file_is_refused_naming_both(tmp_path):
    tif = _tile(tmp_path, "96.tif", 46.1, 7.0, 5773)
    with pytest.raises(InputError) as caught:
        load_dem(tif, DemRules(vertical="navd88"))
    assert caught.value.field == "terrain.vertical"
    assert ("the DEM says its heights are EGM96 height (EPSG:5773), [terrain] vertical says "
            "NAVD88 height (EPSG:5703)") in caught.value.message


@pytest.mark.parametrize(("label", "code", "ellipsoid"), [
    ("EGM96 geoid (EPSG:5773)", 5773, False), ("EGM96 geoid (SRTM)", 5773, False),
    ("EGM2008 geoid (DTED E08)", 3855, False), ("EPSG:4979", 4979, True),
    ("NAVD88 height (ftUS) (EPSG:6360)", 6360, False),
    ("North American Vertical Datum 1988 (VerticalDatumGeoKey 5103)", 5703, False),
    ("AHD height (EPSG:5711); height unit not stated", 5711, False),
])
def test_the_file_statement_is_read_from_every_reader_label(label, code, ellipsoid):
    ref = stated_vertical(label)
    assert ref is not None and (ref.code, ref.ellipsoid) == (code, ellipsoid)


@pytest.mark.parametrize("label", ["unknown (assumed AMSL)", "unknown (assumed EGM96 AMSL)",
                                   "synthetic (metres AMSL)", "Local survey (VerticalCitation"
                                   "GeoKey)"])
def test_labels_stating_no_datum_leave_it_to_the_request(label):
    assert stated_vertical(label) is None


def test_navd88_in_feet_and_metres_are_one_datum():
    feet = stated_vertical("x (EPSG:6360)")
    assert feet is not None and parse_vertical("navd88").same_datum(feet)
    assert not parse_vertical("egm96").same_datum(parse_vertical("egm2008"))
    assert not parse_vertical("ellipsoid").same_datum(parse_vertical("egm96"))


@pytest.mark.parametrize(("value", "message"), [
    ("bogus", "must be one of egm96, egm2008"), ("EPSG:4326", "neither a vertical CRS"),
    ("EPSG:999999", "not in PROJ's database"),
])
def test_a_bad_vertical_key_is_one_line_naming_the_key(tmp_path, value, message):
    route = {"start": {"lat": 46.05, "lon": 7.01}, "goal": {"lat": 46.06, "lon": 7.02}}
    with pytest.raises(InputError, match=message) as caught:
        parse_request({"route": route, "terrain": {"dem": "x.tif", "vertical": value}},
                      source=tmp_path / "r.toml")
    assert caught.value.field == "terrain.vertical" and "\n" not in str(caught.value)


def test_vertical_key_reaches_the_request_and_a_paper_map_refuses_it(tmp_path):
    route = {"start": {"lat": 46.05, "lon": 7.01}, "goal": {"lat": 46.06, "lon": 7.02}}
    req = parse_request({"route": route, "terrain": {"dem": "x.tif", "vertical": "ahd"}},
                        source=tmp_path / "r.toml")
    assert req.dem_rules == DemRules(vertical="ahd")
    with pytest.raises(InputError, match="applies to a DEM, not a paper map") as caught:
        parse_request({"terrain": {"paper": "simple", "vertical": "egm96"}})
    assert caught.value.field == "terrain.vertical"

