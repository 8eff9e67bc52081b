import numpy as np
import pytest

from gcs_planner.errors import InputError
from gcs_planner.terrain.dem import Dem
from gcs_planner.terrain.npz import read_npz, write_npz


def test_round_trip_keeps_every_field_and_voids(tmp_path):
    h = np.arange(12, dtype=float).reshape(3, 4) + 0.25
    h[1, 2] = np.nan
    dem = Dem(h, lat0=46.25, lon0=-30.0, dlat=0.01, dlon=0.02, source="synthetic",
              resolution="36\"", vertical_datum="EGM96 geoid")
    back = read_npz(write_npz(dem, tmp_path / "d.npz"))
    np.testing.assert_array_equal(back.heights, dem.heights)
    for name in ("lat0", "lon0", "dlat", "dlon", "source", "resolution", "vertical_datum"):
        assert getattr(back, name) == getattr(dem, name)


def test_labels_are_optional_and_source_defaults_to_the_file(tmp_path):
    path = tmp_path / "bare.npz"
    np.savez(path, heights=np.zeros((2, 2)), lat0=1.0, lon0=2.0, dlat=0.5, dlon=0.5)
    dem = read_npz(path)
    assert dem.source == str(path) and dem.vertical_datum.startswith("unknown")


def test_missing_key_names_the_file_and_field(tmp_path):
    path = tmp_path / "partial.npz"
    np.savez(path, heights=np.zeros((2, 2)), lat0=1.0, lon0=2.0, dlat=0.5)
    with pytest.raises(InputError, match="partial.npz: field 'dlon': missing array"):
        read_npz(path)


def test_invalid_values_and_non_npz_are_refused(tmp_path):
    path = tmp_path / "flat.npz"
    np.savez(path, heights=np.zeros(4), lat0=1.0, lon0=2.0, dlat=0.5, dlon=0.5)
    with pytest.raises(InputError, match="flat.npz: invalid .npz DEM: .*2-D"):
        read_npz(path)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"nope")
    with pytest.raises(InputError, match="junk.npz: not a readable .npz"):
        read_npz(junk)
