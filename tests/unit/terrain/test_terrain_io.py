import zipfile

import numpy as np
import pytest

from gcs_planner.errors import InputError
from gcs_planner.terrain.dem import Dem, TileSet
from gcs_planner.terrain.geotiff import write_geotiff
from gcs_planner.terrain.io import load_dem, load_tiles
from gcs_planner.terrain.npz import write_npz
from gcs_planner.terrain.srtm import write_hgt


def level(height: float) -> np.ndarray:
    return np.full((1201, 1201), height)


def test_each_suffix_goes_to_its_reader(tmp_path):
    hgt = write_hgt(level(10), tmp_path, 44, -72)
    with zipfile.ZipFile(tmp_path / "N45W072.hgt.zip", "w") as z:
        z.write(hgt, "N45W072.hgt")
    small = Dem(np.full((3, 3), 30.0), lat0=1.0, lon0=1.0, dlat=0.5, dlon=0.5)
    write_geotiff(small, tmp_path / "a.TIF")
    write_geotiff(small, tmp_path / "b.tiff")
    write_npz(small, tmp_path / "c.npz")
    assert load_dem(hgt).height(44.5, -71.5) == 10.0
    assert load_dem(tmp_path / "N45W072.hgt.zip").bounds.south == 45.0
    for name in ("a.TIF", "b.tiff", "c.npz"):
        dem = load_dem(tmp_path / name)
        assert isinstance(dem, Dem) and dem.height(0.5, 1.5) == 30.0


def test_folder_becomes_a_tileset_of_its_dem_files(tmp_path):
    write_hgt(level(10), tmp_path, 44, -72)
    write_hgt(level(20), tmp_path, 44, -71)
    (tmp_path / "README.txt").write_text("not a tile")
    tiles = load_dem(tmp_path)
    assert isinstance(tiles, TileSet) and len(tiles.tiles) == 2
    # The seam lon -71.0 belongs to the eastern tile (floor rule), never a blend.
    assert tiles.height(np.array([44.5, 44.5, 44.5]), np.array([-71.5, -71.0, -70.5])).tolist() \
        == [10.0, 20.0, 20.0]


def test_missing_path_unknown_format_and_empty_folder_are_input_errors(tmp_path):
    with pytest.raises(InputError, match="nothere.hgt: no such file"):
        load_dem(tmp_path / "nothere.hgt")
    (tmp_path / "dem.xyz").write_text("ncols 2")
    with pytest.raises(InputError, match=r"dem.xyz: unknown DEM format; expected one of .hgt"):
        load_dem(tmp_path / "dem.xyz")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(InputError, match="empty: no DEM files"):
        load_dem(empty)
    with pytest.raises(InputError, match="no DEM tiles given"):
        load_tiles([])


def test_two_files_for_one_cell_are_refused_naming_them(tmp_path):
    hgt = write_hgt(level(10), tmp_path, 44, -72)
    write_npz(load_dem(hgt), tmp_path / "copy.npz")
    with pytest.raises(InputError, match=f"covers cell N44W072, as does {hgt}"):
        load_dem(tmp_path)


def test_bad_tile_in_a_folder_names_that_tile(tmp_path):
    write_hgt(level(10), tmp_path, 44, -72)
    (tmp_path / "N44W071.hgt").write_bytes(b"\0" * 100)
    with pytest.raises(InputError, match="N44W071.hgt: not an SRTM tile"):
        load_dem(tmp_path)


def test_an_hgt_and_a_tiff_for_one_cell_are_refused_naming_both_not_a_third(tmp_path):
    hgt = write_hgt(level(10), tmp_path, 43, 6)
    write_geotiff(load_dem(hgt), tmp_path / "N43E006.tiff")
    write_hgt(level(20), tmp_path, 44, -72)  # sorts last: must not be the one named
    with pytest.raises(InputError) as info:
        load_dem(tmp_path)
    assert str(info.value) == (
        f"{tmp_path / 'N43E006.tiff'}: covers cell N43E006, as does {hgt}; keep one tile per "
        "1-degree cell (move one of them out)")
    assert info.value.path == str(tmp_path / "N43E006.tiff")
