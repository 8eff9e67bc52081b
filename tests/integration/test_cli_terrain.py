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
