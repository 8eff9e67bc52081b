"""PNG plots: produced from real runs and missions, non-trivial, and a hint without matplotlib."""

import json
import sys

import numpy as np
import pytest

from gcs_planner.cli import main
from gcs_planner.errors import InputError
from gcs_planner.mission.builder import build_mission
from gcs_planner.mission.files import load_mission, save_mission
from gcs_planner.mission.model import Home
from gcs_planner.mission.track import mission_clearance
from gcs_planner.terrain.default_tile import DEFAULT_TILE_PATH, default_dem
from gcs_planner.terrain.io import load_dem

matplotlib = pytest.importorskip("matplotlib", reason="the 'plot' extra is not installed")
from matplotlib.image import imread  # noqa: E402


def colours(png):
    pixels = imread(png)
    return pixels, len(np.unique(pixels.reshape(-1, pixels.shape[-1]).round(2), axis=0))


@pytest.fixture(scope="module")
def table1_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("plots") / "table1.json"
    assert main(["--quiet", "bench", "table1", "--runs", "2", "--iterations", "40",
                 "--json", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def mission_file(tmp_path_factory):
    dem = default_dem()
    lat = np.linspace(46.03, 46.2, 5)
    lon = np.linspace(-29.97, -29.78, 5)
    nodes = np.column_stack([lat, lon, dem.height(lat, lon) + 250.0])
    home = Home.from_deg(lat[0], lon[0], float(dem.height(lat[:1], lon[:1])[0]))
    out = tmp_path_factory.mktemp("plots") / "route.waypoints"
    save_mission(build_mission(nodes, home, terrain=dem), out)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("kind, size", [("convergence", (495, 1320)), ("paths", (605, 1320))])
def test_table1_plots_are_non_trivial_pngs_of_the_expected_size(kind, size, table1_file,
                                                                tmp_path):
    out = tmp_path / f"{kind}.png"
    assert main(["plot", kind, str(table1_file), "--out", str(out)]) == 0
    pixels, n_colours = colours(out)
    assert pixels.shape[:2] == size
    assert n_colours > 50


@pytest.mark.slow
def test_mission_map_and_profile_are_written_beside_the_mission(mission_file, capsys):
    assert main(["plot", "mission", str(mission_file), "--dem", str(DEFAULT_TILE_PATH),
                 "--clearance", "30"]) == 0
    _, clear = mission_clearance(load_mission(mission_file), load_dem(DEFAULT_TILE_PATH))
    out = capsys.readouterr().out
    bad = int(clear.violations(30.0).sum())
    assert bad == 2  # the sample mission dives into the mountains
    assert (f"lowest exact clearance {clear.min_clearance:.2f} m on the en-route legs; {bad} of "
            f"{clear.n_legs} legs below 30 m") in out
    stem = mission_file.with_suffix("")
    for name, size in ((f"{stem}-map.png", (770, 880)), (f"{stem}-profile.png", (495, 1100))):
        pixels, n_colours = colours(name)
        assert pixels.shape[:2] == size
        assert n_colours > 200  # hillshade and terrain colours, not a blank canvas


def test_a_file_that_is_not_table1_json_is_bad_input(tmp_path, capsys):
    bad = tmp_path / "other.json"
    bad.write_text(json.dumps({"type": "FeatureCollection"}))
    assert main(["plot", "convergence", str(bad), "--out", str(tmp_path / "x.png")]) == 2
    assert "environments" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


def test_without_matplotlib_a_one_line_hint_and_exit_2(table1_file, tmp_path, monkeypatch,
                                                       capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    from gcs_planner.plot import require_matplotlib

    with pytest.raises(InputError, match=r"pip install 'gcs-planner\[plot\]'"):
        require_matplotlib()
    assert main(["plot", "convergence", str(table1_file), "--out", str(tmp_path / "c.png")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
