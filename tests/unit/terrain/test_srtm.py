import zipfile

import numpy as np
import pytest
from shared_data import terrain_sample

from gcs_planner.errors import InputError
from gcs_planner.terrain.srtm import hgt_bytes, parse_hgt_name, read_hgt, write_hgt


def ramp(side: int) -> np.ndarray:
    """Heights row + 2*col (int16-safe), so every post is identifiable."""
    r, c = np.mgrid[0:side, 0:side]
    return (r + 2 * c).astype(np.float64)


def test_srtm3_tile_is_georeferenced_from_its_name(tmp_path):
    path = write_hgt(ramp(1201), tmp_path, 44, -72)
    assert path.name == "N44W072.hgt"
    dem = read_hgt(path)
    assert dem.shape == (1201, 1201)
    assert (dem.lat0, dem.lon0, dem.dlat) == (45.0, -72.0, 1 / 1200)
    assert dem.resolution.startswith("SRTM3")
    assert dem.vertical_datum.startswith("EGM96")
    assert dem.height(45.0, -72.0) == 0.0  # row 0 is the north edge
    assert dem.height(44.0, -72.0) == 1200.0  # south-west post, last row
    assert dem.height(44.0, -71.0) == 1200.0 + 2400.0  # south-east post
    assert dem.height(45.0 - 10 / 1200, -72.0 + 20 / 1200) == pytest.approx(10 + 40)


@pytest.mark.slow
def test_srtm1_tile_has_one_arc_second_posts(tmp_path):
    path = write_hgt(np.zeros((3601, 3601)), tmp_path, -14, -77)
    dem = read_hgt(path)
    assert path.name == "S14W077.hgt"
    assert dem.shape == (3601, 3601)
    assert dem.dlat == pytest.approx(1 / 3600)
    assert (dem.bounds.south, dem.bounds.west) == (-14.0, -77.0)
    assert dem.resolution.startswith("SRTM1")


def test_void_samples_become_nan(tmp_path):
    h = ramp(1201)
    h[600, 600] = np.nan
    dem = read_hgt(write_hgt(h, tmp_path, 10, 20))
    assert dem.void_count == 1
    raw = np.frombuffer((tmp_path / "N10E020.hgt").read_bytes(), ">i2")
    assert raw[600 * 1201 + 600] == -32768
    assert np.isnan(dem.height(10.5, 20.5))
    assert np.isfinite(dem.height(10.5 + 2 / 1200, 20.5))


def test_zipped_tile_reads_like_the_plain_one(tmp_path):
    plain = write_hgt(ramp(1201), tmp_path, 43, 6)
    archive = tmp_path / "N43E006.hgt.zip"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(plain, "N43E006.hgt")
    a, b = read_hgt(plain), read_hgt(archive)
    np.testing.assert_array_equal(a.heights, b.heights)
    assert (a.lat0, a.lon0, a.dlat, a.dlon) == (b.lat0, b.lon0, b.dlat, b.dlon)
    assert b.source == str(archive)


def test_zip_without_exactly_one_hgt_is_refused(tmp_path):
    archive = tmp_path / "N43E006.hgt.zip"
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("N43E006.hgt", hgt_bytes(ramp(1201)))
        z.writestr("N43E007.hgt", hgt_bytes(ramp(1201)))
    with pytest.raises(InputError, match="N43E006.hgt.zip: zip must hold exactly one .hgt"):
        read_hgt(archive)
    (tmp_path / "bad.hgt.zip").write_bytes(b"not a zip")
    with pytest.raises(InputError, match="bad.hgt.zip: cannot read zip"):
        read_hgt(tmp_path / "bad.hgt.zip")


@pytest.mark.parametrize("n_bytes", [2 * 1201 * 1201 - 2, 2 * 1201 * 1200, 1001, 0])
def test_truncated_or_odd_sized_tile_is_refused_naming_the_file(tmp_path, n_bytes):
    path = tmp_path / "N44W072.hgt"
    path.write_bytes(b"\0" * n_bytes)
    with pytest.raises(InputError, match=rf"N44W072.hgt: not an SRTM tile: {n_bytes} bytes"):
        read_hgt(path)


@pytest.mark.parametrize("name", ["tile.hgt", "N44W72.hgt", "X44W072.hgt", "N95E000.hgt",
                                  "N44W190.hgt"])
def test_bad_tile_name_is_refused(tmp_path, name):
    path = tmp_path / name
    path.write_bytes(hgt_bytes(ramp(1201)))
    with pytest.raises(InputError, match=name.replace(".", r"\.")):
        read_hgt(path)


def test_name_parsing_handles_all_hemispheres_and_case():
    assert parse_hgt_name("N44W072.hgt") == (44, -72)
    assert parse_hgt_name("s14e149.HGT") == (-14, 149)
    assert parse_hgt_name("dir/N00E006.hgt.zip") == (0, 6)


def test_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="N01E001.hgt: cannot read file"):
        read_hgt(tmp_path / "N01E001.hgt")


def test_encoder_refuses_wrong_size_and_out_of_range_heights():
    with pytest.raises(ValueError, match="1201x1201"):
        hgt_bytes(np.zeros((100, 100)))
    with pytest.raises(ValueError, match="-32767..32767"):
        hgt_bytes(np.full((1201, 1201), 40000.0))


def test_real_n44w072_matches_srtm_py_expectations():
    dem = read_hgt(terrain_sample("N44W072.hgt"))
    assert dem.height(44.0, -72.0) == 341.0
    assert 801.0 <= dem.height(44.1756325, -71.5965699) <= 814.0
    assert dem.height(44.1756325, -71.5965699) == pytest.approx(804.6, abs=0.05)
    assert np.nanmax(dem.heights) == 1908.0 and dem.void_count == 0


def _zipped_tile(heights: np.ndarray) -> bytes:
    import io

    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("N44W072.hgt", hgt_bytes(heights))
    return buffer.getvalue()


@pytest.mark.slow
def test_damaged_deflate_data_in_a_zip_is_an_input_error_naming_it(tmp_path):
    data = bytearray(_zipped_tile(np.random.default_rng(3).integers(0, 3000, (1201, 1201))))
    path = tmp_path / "N44W072.hgt.zip"
    start = 30 + len("N44W072.hgt")  # the member's compressed data follows its local header
    messages = set()
    for offset in range(start, start + 4000, 97):  # bytes inside the Deflate stream
        damaged = bytearray(data)
        damaged[offset] ^= 0xFF
        path.write_bytes(bytes(damaged))
        with pytest.raises(InputError) as info:
            read_hgt(path)
        assert str(info.value).startswith(f"{path}: cannot read zip archive: ")
        messages.add(str(info.value).split(": ")[2][:11])
    assert "Error -3 wh" in messages  # zlib's own error, which used to escape

