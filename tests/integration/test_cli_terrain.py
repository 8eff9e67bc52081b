import io
import json
from pathlib import Path

import numpy as np
import pytest
from rich.console import Console
from shared_data import terrain_sample

from gcs_planner.app.serialize import dem_json as dem_summary
from gcs_planner.app.serialize import height_json as height_answer
from gcs_planner.cli import main
from gcs_planner.cli.terrain import info_table, tiles_table
from gcs_planner.terrain.dem import Dem
from gcs_planner.terrain.io import load_dem
from gcs_planner.terrain.srtm import write_hgt


@pytest.fixture
def tile(tmp_path: Path) -> Path:
    h = np.full((1201, 1201), 250.0)
    h[600, 600] = np.nan
    h[0, 0] = 1234.0
    return write_hgt(h, tmp_path, 44, -72)


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def render(table) -> str:
    console = Console(file=io.StringIO(), width=200)
    console.print(table)
    return console.file.getvalue()


def test_info_json_reports_bounds_size_spacing_heights_voids_datum(capsys, tile):
    code, out, _ = run(capsys, "terrain", "info", str(tile), "--json")
    assert code == 0
    info = json.loads(out)
    assert info["cell"] == "N44W072" and (info["rows"], info["cols"]) == (1201, 1201)
    assert info["bounds"] == {"south": 44.0, "west": -72.0, "north": 45.0, "east": -71.0}
    assert info["spacing_m"]["north_south"] == pytest.approx(92.6, abs=0.1)
    assert (info["height_min_m"], info["height_max_m"], info["voids"]) == (250.0, 1234.0, 1)
    assert info["vertical_datum"].startswith("EGM96")


def test_info_table_shows_the_same_facts(capsys, tile):
    code, out, _ = run(capsys, "terrain", "info", str(tile))
    assert code == 0
    text = render(info_table(dem_summary(load_dem(tile))))
    for fact in ("N44W072", "1201 rows x 1201 columns", "44.000000 .. 45.000000",
                 "250 .. 1234 m", "1 (0.00 %)", "EGM96", '3" x 3"'):
        assert fact in text
    assert "N44W072" in out


def test_info_on_a_folder_lists_every_tile(capsys, tmp_path):
    write_hgt(np.zeros((1201, 1201)), tmp_path, 44, -72)
    write_hgt(np.ones((1201, 1201)), tmp_path, 44, -71)
    code, out, _ = run(capsys, "terrain", "info", str(tmp_path), "--json")
    assert code == 0 and [t["cell"] for t in json.loads(out)] == ["N44W071", "N44W072"]
    text = render(tiles_table([dem_summary(t) for t in load_dem(tmp_path).tiles]))
    assert "2 DEM tiles" in text and "N44W071" in text


def test_height_prints_metres(capsys, tile):
    code, out, _ = run(capsys, "terrain", "height", str(tile), "45.0", "-72.0")
    assert (code, out.strip()) == (0, "1234.0 m")
    code, out, _ = run(capsys, "terrain", "height", str(tile), "44.5", "-71.5", "--json")
    assert code == 1 and json.loads(out) == {"lat": 44.5, "lon": -71.5, "height_m": None,
                                             "status": "void"}


def test_void_and_outside_are_said_with_exit_code_1(capsys, tile):
    code, out, _ = run(capsys, "terrain", "height", str(tile), "44.5", "-71.5")
    assert code == 1 and out.startswith("void:")
    code, out, _ = run(capsys, "terrain", "height", str(tile), "46.0", "-71.5")
    assert code == 1 and out.startswith("outside: 46.0, -71.5 is not covered")


def test_bad_input_exits_2_with_one_line(capsys, tmp_path):
    bad = tmp_path / "N10E010.hgt"
    bad.write_bytes(b"\0" * 1000)
    code, _, err = run(capsys, "terrain", "info", str(bad))
    assert code == 2 and "N10E010.hgt: not an SRTM tile: 1000 bytes" in err
    assert len(err.strip().splitlines()) == 1
    with pytest.raises(SystemExit) as exit_info:
        main(["terrain", "height", str(bad), "91", "0"])
    assert exit_info.value.code == 2
    assert "must be a latitude in degrees in [-90, 90], got 91" in capsys.readouterr().err


def test_height_answer_distinguishes_void_from_outside():
    h = np.zeros((3, 3))
    h[0, 0] = np.nan
    dem = Dem(h, lat0=1.0, lon0=0.0, dlat=0.5, dlon=0.5)
    assert height_answer(dem, 0.0, 1.0)["status"] == "ok"
    assert height_answer(dem, 0.9, 0.1)["status"] == "void"
    assert height_answer(dem, 2.0, 0.1)["status"] == "outside"


def test_real_tile_height_from_the_command_line(capsys):
    path = terrain_sample("N44W072.hgt")
    code, out, _ = run(capsys, "terrain", "height", str(path), "44.1756325", "-71.5965699")
    assert (code, out.strip()) == (0, "804.6 m")


# --- projected DEMs (issue 24) ------------------------------------------------------------

def write_projected(path: Path, values: dict, *, x: float, y: float, d: float,
                    heights: np.ndarray, nodata: str | None = None) -> Path:
    import tifffile

    from gcs_planner.terrain.geokey_directory import encode_geokeys

    directory, doubles, ascii = encode_geokeys(values)
    tags = [(33550, "d", 3, (d, d, 0.0), True), (33922, "d", 6, (0, 0, 0, x, y, 0), True),
            (34735, "H", len(directory), directory, True)]
    if doubles:
        tags.append((34736, "d", len(doubles), doubles, True))
    if ascii:
        tags.append((34737, "s", 0, ascii, True))
    if nodata is not None:
        tags.append((42113, "s", 0, nodata, True))
    tifffile.imwrite(path, heights, metadata=None, extratags=tags)
    return path


MGA48_USER_DEFINED = {1024: 1, 1025: 1, 2048: 4283, 3072: 32767, 3073: "GDA94 / MGA zone 48",
                      3075: 1, 3080: 105.0, 3081: 0.0, 3082: 500000.0, 3083: 10000000.0,
                      3092: 0.9996, 4096: 5711}


@pytest.fixture
def survey_tile(tmp_path: Path) -> Path:
    """A 5 m LiDAR-like tile on GDA94 / MGA zone 48, user-defined (32767) by its GeoKeys."""
    r, c = np.mgrid[0:30, 0:40]
    h = (120.0 + 0.5 * r + 0.25 * c).astype(np.float32)
    h[4, 5] = h[20, 30] = -9999.0
    return write_projected(tmp_path / "lidar_mga48.tif", MGA48_USER_DEFINED, x=400000.0,
                           y=8870000.0, d=5.0, heights=h, nodata="-9999")


def test_info_on_a_projected_tile_names_crs_extent_pixel_nodata_datum(capsys, survey_tile):
    code, out, err = run(capsys, "terrain", "info", str(survey_tile), "--json")
    assert (code, err) == (0, "")
    info = json.loads(out)
    assert info["crs"] == {"epsg": None, "identified_epsg": 28348,
                           "name": "GDA94 / MGA zone 48", "unit": "metre", "unit_m": 1.0}
    assert info["grid_extent"] == {"x_min": 400002.5, "x_max": 400197.5,
                                   "y_min": 8869852.5, "y_max": 8869997.5}
    assert info["spacing_m"] == {"north_south": 5.0, "east_west": 5.0}
    assert info["voids"] == 2 and (info["rows"], info["cols"]) == (30, 40)
    assert info["vertical_datum"] == "AHD height (EPSG:5711)"
    b = info["bounds"]
    assert -10.23 < b["south"] < b["north"] < -10.22 and 104.08 < b["west"] < b["east"] < 104.1
    code, out, _ = run(capsys, "terrain", "info", str(survey_tile))
    assert code == 0
    text = render(info_table(info))
    for fact in ("GDA94 / MGA zone 48 (user-defined in the file; PROJ finds it equal to "
                 "EPSG:28348)", "400002.500 .. 400197.500 metre", "5 x 5 metre = 5.000 m",
                 "2 posts (0.17 %)", "AHD height (EPSG:5711)"):
        assert fact in text
    assert "lidar_mga48.tif" in out and "EPSG:28348" in out


def test_height_on_a_projected_tile_is_the_post_at_its_centre(capsys, survey_tile):
    from pyproj import CRS, Transformer

    to_geodetic = Transformer.from_crs(CRS.from_epsg(28348), CRS.from_epsg(4283),
                                       always_xy=True)
    for r, c in [(0, 0), (7, 13), (29, 39)]:
        lon, lat = to_geodetic.transform(400002.5 + 5 * c, 8869997.5 - 5 * r)
        code, out, _ = run(capsys, "terrain", "height", str(survey_tile), f"{lat:.12f}",
                           f"{lon:.12f}", "--json")
        assert code == 0
        assert json.loads(out)["height_m"] == pytest.approx(120.0 + 0.5 * r + 0.25 * c,
                                                           abs=0.01)
    lon, lat = to_geodetic.transform(400002.5 + 5 * 5, 8869997.5 - 5 * 4)  # a NODATA post
    code, out, _ = run(capsys, "terrain", "height", str(survey_tile), f"{lat:.12f}",
                       f"{lon:.12f}")
    assert code == 1 and out.startswith("void:")


def test_projected_tile_with_an_unknown_projection_exits_2_naming_the_geokey(capsys,
                                                                            tmp_path):
    bad = write_projected(tmp_path / "alaska.tif", {1024: 1, 2048: 4269, 3072: 32767,
                                                    3075: 2}, x=0.0, y=0.0, d=1.0,
                          heights=np.zeros((3, 3), np.float32))
    code, out, err = run(capsys, "terrain", "info", str(bad))
    assert code == 2 and out == ""
    assert err.strip().endswith("alaska.tif: ProjCoordTransGeoKey (3075) = 2 "
                                "(TransvMercator_Modified_Alaska): a projection method this "
                                "reader does not support")
    assert len(err.strip().splitlines()) == 1 and "damaged" not in err


def test_a_folder_of_a_projected_tile_is_a_mosaic_and_lat_lon_tiles_beside_it_are_refused(
        capsys, tmp_path, survey_tile):
    import numpy as np

    from gcs_planner.terrain.dem import Dem
    from gcs_planner.terrain.geotiff import write_geotiff

    code, out, err = run(capsys, "terrain", "info", str(tmp_path), "--json")
    assert (code, err) == (0, "")
    info = json.loads(out)
    assert info["tiles"] == [str(survey_tile)] and info["uncovered"] == 0
    assert (info["rows"], info["cols"]) == (30, 40) and info["voids"] == 2
    write_geotiff(Dem(np.zeros((11, 11)), -10.0, 104.0, 0.1, 0.1), tmp_path / "srtm.tif")
    code, _, err = run(capsys, "terrain", "info", str(tmp_path))
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "lidar_mga48.tif: a projected DEM (GDA94 / MGA zone 48 (user-defined, = " \
           "EPSG:28348)) cannot share a mosaic with lat/lon tiles such as " \
           f"{tmp_path / 'srtm.tif'}; give one kind" in err
