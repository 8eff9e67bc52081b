"""Issue 20 point 6: every odd output or input either works, warns, or ends as "exit 2, one
line, nothing written" (plan, demo, show, check, plot, bench)."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.cli import main
from gcs_planner.errors import InputError
from gcs_planner.fileio import all_or_nothing
from gcs_planner.mission import Home, build_mission, save_mission
from gcs_planner.terrain.default_tile import DEFAULT_TILE_PATH, default_dem

ROUTE = """
[route]
start = { lat = 46.06, lon = -29.94, alt_m = 40 }
goal = { lat = 46.10, lon = -29.90, alt_m = 40 }
[planner]
iterations = 60
"""


def _request(folder: Path, extra: str = "", *, name: str = "req.toml", bom: bool = False
             ) -> Path:
    path = folder / name
    path.write_bytes((b"\xef\xbb\xbf" if bom else b"") + (ROUTE + extra).encode())
    return path


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    code = main(["--quiet", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _one_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


def _files(folder: Path) -> list[str]:
    """Every file below ``folder`` (hidden temporaries too), relative."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


@pytest.fixture
def read_only(tmp_path):
    """A folder nobody can create a file in, root included: mode 0555 for a user; for root
    (who ignores permissions) the immutable attribute, or skip where the file system has
    none."""
    folder = tmp_path / "ro"
    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)
        return
    chattr = shutil.which("chattr")
    if chattr is None or subprocess.run([chattr, "+i", str(folder)],
                                        capture_output=True).returncode != 0:
        pytest.skip("running as root on a file system without the immutable attribute: "
                    "no folder is read-only for root here")
    try:
        yield folder
    finally:
        subprocess.run([chattr, "-i", str(folder)], check=True)


# -- a UTF-8 BOM --------------------------------------------------------------------------

def test_a_request_starting_with_a_utf8_bom_is_accepted(tmp_path, capsys):
    out = tmp_path / "a.waypoints"
    code, _, err = _run(["plan", str(_request(tmp_path, bom=True)), "--out", str(out)], capsys)
    assert code == 0, err
    assert out.read_text().startswith("QGC WPL 110\n")


def test_a_fleet_request_starting_with_a_utf8_bom_is_accepted(tmp_path):
    from gcs_planner.fleet.request import FleetRequest, load_any

    fleet = Path(__file__).resolve().parents[2] / "missions" / "fleet.toml"
    path = tmp_path / "fleet.toml"
    path.write_bytes(b"\xef\xbb\xbf" + fleet.read_bytes())
    loaded, plain = load_any(path), load_any(fleet)
    assert isinstance(loaded, FleetRequest) and isinstance(plain, FleetRequest)
    assert [v.name for v in loaded.vehicles] == [v.name for v in plain.vehicles]
    assert loaded.separation == plain.separation


# -- one file named twice -----------------------------------------------------------------

def test_one_file_for_two_plan_outputs_is_refused_naming_both_options(tmp_path, capsys):
    same = tmp_path / "a.waypoints"
    code, _, err = _run(["plan", str(_request(tmp_path)), "--out", str(same),
                         "--plan-json", str(tmp_path / "x" / ".." / "a.waypoints")], capsys)
    line = _one_error(err)
    assert code == 2 and "--out and --plan-json name the same file" in line
    assert _files(tmp_path) == ["req.toml"]


def test_one_file_for_two_outputs_of_the_request_is_refused_naming_both_keys(tmp_path, capsys):
    extra = '[output]\nwaypoints = "m.waypoints"\nplan = "m.waypoints"\n'
    code, _, err = _run(["plan", str(_request(tmp_path, extra))], capsys)
    assert code == 2 and "output.waypoints and output.plan name the same file" in _one_error(err)
    assert _files(tmp_path) == ["req.toml"]


# -- an existing folder, a wrong suffix ----------------------------------------------------

def test_an_output_naming_an_existing_folder_is_refused(tmp_path, capsys):
    (tmp_path / "d.waypoints").mkdir()
    code, _, err = _run(["plan", str(_request(tmp_path)), "--out", str(tmp_path / "d.waypoints")],
                        capsys)
    assert code == 2 and "is a folder" in _one_error(err) and "'--out'" in err
    assert _files(tmp_path) == ["req.toml"]


@pytest.mark.parametrize("option, name, allowed", [
    ("--plan-json", "x.waypoints", ".plan"),
    ("--geojson", "x.plan", ".geojson"),
    ("--out", "x.geojson", ".waypoints"),
])
def test_a_suffix_that_is_not_the_options_format_is_refused(tmp_path, capsys, option, name,
                                                            allowed):
    code, _, err = _run(["plan", str(_request(tmp_path)), option, str(tmp_path / name)], capsys)
    line = _one_error(err)
    assert code == 2 and f"field '{option}'" in line and allowed in line
    assert _files(tmp_path) == ["req.toml"]


# -- read-only folders: all or nothing ----------------------------------------------------

def test_outputs_into_a_read_only_folder_write_nothing_anywhere(tmp_path, read_only, capsys):
    ok = tmp_path / "ok"
    ok.mkdir()
    code, _, err = _run(["plan", str(_request(tmp_path)), "--out", str(ok / "a.waypoints"),
                         "--plan-json", str(read_only / "a.plan")], capsys)
    line = _one_error(err)
    assert code == 2 and f"{read_only / 'a.plan'}: field '--plan-json': cannot write here" in line
    assert _files(tmp_path) == ["req.toml"]  # no .partial, no probe, no first output


def test_all_or_nothing_into_a_read_only_folder_names_the_target_and_leaves_nothing(
        tmp_path, read_only):
    first, second = tmp_path / "a.waypoints", read_only / "b.plan"
    with pytest.raises(InputError, match=f"^{second}: cannot write here"), \
            all_or_nothing([first, second]) as (t1, t2):
        save_mission(_mission(), t1)  # the first is written (as a temporary)...
        save_mission(_mission(), t2)  # ...the second cannot be
    assert _files(tmp_path) == []


def test_the_demo_into_a_read_only_folder_is_one_line_and_writes_nothing(read_only, capsys):
    code, _, err = _run(["demo", "--out-dir", str(read_only), "--speedup", "400"], capsys)
    assert code == 2 and "--out-dir (waypoints)" in _one_error(err)
    assert _files(read_only) == []


# -- clearance 0 --------------------------------------------------------------------------

def test_clearance_zero_on_the_command_line_is_a_warning(tmp_path, capsys):
    out = tmp_path / "a.waypoints"
    code, _, err = _run(["plan", str(_request(tmp_path)), "--clearance", "0", "--out",
                         str(out)], capsys)
    assert code == 0 and out.exists()
    assert "warning: clearance 0 m" in err and "may touch the ground" in err


def test_clearance_zero_in_the_request_is_a_warning_naming_the_key(tmp_path, capsys):
    text = ROUTE.replace("[planner]", "[constraints]\nclearance_m = 0\n[planner]")
    path = tmp_path / "zero.toml"
    path.write_text(text)
    code, _, err = _run(["plan", str(path), "--out", str(tmp_path / "a.waypoints")], capsys)
    assert code == 0 and "[constraints] clearance_m in" in err and "may touch the ground" in err


def test_a_default_clearance_gives_no_such_warning(tmp_path, capsys):
    code, _, err = _run(["plan", str(_request(tmp_path)), "--out", str(tmp_path / "a.waypoints")],
                        capsys)
    assert code == 0 and "clearance 0" not in err


# -- DO_JUMP loops --------------------------------------------------------------------------

def _mission(jumps: tuple[tuple[int, float, float], ...] = (), *, lat0: float = 46.05,
             lat1: float = 46.10, n: int = 4, alt_m: float | None = None):
    """Takeoff, speed, ``n`` waypoints (250 m over the default tile, or at ``alt_m`` AMSL)
    and a landing; then a DO_JUMP at each (index, target, repeat), indices neutral and in
    the final list (ArduPilot's seq is one more)."""
    import dataclasses

    from gcs_planner.mission.commands import DO_JUMP
    from gcs_planner.mission.items import MissionItem

    dem = default_dem()
    lat = np.linspace(lat0, lat1, n)
    lon = np.full(n, -29.9)
    alt = dem.height(lat, lon) + 250.0 if alt_m is None else np.full(n, alt_m)
    home = Home.from_deg(lat[0], lon[0], float(dem.height(lat[:1], lon[:1])[0]))
    mission = build_mission(np.column_stack([lat, lon, alt]), home, terrain=dem)
    items = list(mission.items)
    for index, target, repeat in sorted(jumps):
        items.insert(index, MissionItem(seq=0, frame=0, command=DO_JUMP, param1=float(target),
                                        param2=float(repeat)))
    return dataclasses.replace(mission, items=tuple(dataclasses.replace(item, seq=i)
                                                    for i, item in enumerate(items)))


def _jump_file(tmp_path, jumps) -> Path:
    path = tmp_path / "jumps.waypoints"
    save_mission(_mission(jumps, alt_m=2500.0), path)  # clear of every ridge, jumps too
    return path


@pytest.mark.parametrize("command", ["show", "check"])
def test_a_do_jump_repeating_forever_is_a_warning_naming_the_item(tmp_path, capsys, command):
    path = _jump_file(tmp_path, ((4, 2, -1),))  # back to the first waypoint, forever
    argv = [command, str(path)] + (["--dem", str(DEFAULT_TILE_PATH)] if command == "check"
                                   else [])
    code, _, err = _run(argv, capsys)
    assert code == 0, err
    assert "endless DO_JUMP loop: item 5 (DO_JUMP to 3, repeat -1, forever)" in err


def test_a_cycle_of_jumps_with_nothing_between_is_a_warning(tmp_path, capsys):
    path = _jump_file(tmp_path, ((4, 5, -1), (5, 4, -1)))  # jump 4 -> jump 5 -> jump 4
    code, _, err = _run(["show", str(path)], capsys)
    assert code == 0 and "DO_JUMP loop with no item between the jumps" in err
    assert "the firmware gives up after 64 jumps" in err


def test_a_cycle_of_jumps_that_never_ends_through_several_jumps_is_named(tmp_path, capsys):
    # a jump ahead taken twice, then a jump back that repeats for ever once it is exhausted
    path = _jump_file(tmp_path, ((3, 5, 2), (6, 1, -1)))
    code, _, err = _run(["show", str(path)], capsys)
    assert code == 0, err
    assert "endless DO_JUMP loop: item 7 (DO_JUMP to 2, repeat -1, forever)" in err


def test_finite_jumps_give_no_loop_warning(tmp_path, capsys):
    path = _jump_file(tmp_path, ((4, 2, 3),))
    code, _, err = _run(["show", str(path)], capsys)
    assert code == 0 and "DO_JUMP" not in err


# -- a DEM that does not cover the mission --------------------------------------------------

@pytest.mark.parametrize("as_json", [False, True])
def test_check_on_a_dem_not_covering_the_mission_is_exit_2_naming_what_is_outside(
        tmp_path, capsys, as_json):
    path = tmp_path / "edge.waypoints"  # the tile ends at 46.25 N: seq 5, 6 and 7 are beyond
    save_mission(_mission(lat0=46.15, lat1=46.35, n=4, alt_m=1800.0), path)
    code, out, err = _run(["check", str(path), "--dem", str(DEFAULT_TILE_PATH),
                           *(["--json"] if as_json else [])], capsys)
    line = _one_error(err)
    assert code == 2 and out == ""
    assert "the DEM does not cover the mission: no ground data under items 5, 6, 7 and " \
           "legs 2 (seq 4->5), 3 (seq 5->6), 4 (seq 6->7) (outside the DEM" in line
    assert "inf" not in out + err and "nan" not in (out + err).lower()


def test_show_with_a_dem_not_covering_the_mission_never_prints_inf(tmp_path, capsys):
    path = tmp_path / "edge.waypoints"
    save_mission(_mission(lat0=46.15, lat1=46.35, n=4, alt_m=1800.0), path)
    code, out, err = _run(["show", str(path), "--dem", str(DEFAULT_TILE_PATH)], capsys)
    assert code == 0 and "inf" not in out and "nan" not in out.lower()


# -- --scheduler for a single plan ------------------------------------------------------

def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_an_unreachable_scheduler_for_a_single_plan_is_exit_2_and_writes_nothing(
        tmp_path, capsys):
    out = tmp_path / "a.waypoints"
    code, _, err = _run(["plan", str(_request(tmp_path)), "--out", str(out), "--scheduler",
                         f"127.0.0.1:{_free_port()}"], capsys)
    line = _one_error(err)
    assert code == 2 and "'--scheduler'" in line and "no Dask scheduler answered" in line
    assert _files(tmp_path) == ["req.toml"]


@pytest.mark.slow
def test_a_single_plan_runs_on_the_scheduler_given_with_the_same_result(tmp_path, capsys):
    from distributed import LocalCluster

    here, there = tmp_path / "here.waypoints", tmp_path / "there.waypoints"
    request = str(_request(tmp_path))
    assert _run(["plan", request, "--out", str(here), "--json"], capsys)[0] == 0
    with LocalCluster(n_workers=1, processes=False, threads_per_worker=1,
                      dashboard_address=None, host="127.0.0.1", protocol="tcp") as cluster:
        code, out, err = _run(["plan", request, "--out", str(there), "--json", "--scheduler",
                               cluster.scheduler_address], capsys)
        assert code == 0, err
        ran_there = "plan_detached" in cluster.scheduler.task_prefixes
    assert ran_there and json.loads(out)["files"] == [str(there)]
    assert there.read_text() == here.read_text()


# -- bench --json ---------------------------------------------------------------------------

@pytest.mark.parametrize("where", ["folder", "read-only"])
def test_bench_json_into_a_folder_or_a_read_only_place_fails_before_the_runs(
        tmp_path, capsys, request, where):
    target = tmp_path / "out.json"
    if where == "folder":
        target.mkdir()
    else:
        target = request.getfixturevalue("read_only") / "out.json"
    code = main(["bench", "table1", "--runs", "30", "--iterations", "3000", "--json",
                 str(target)])  # not quiet: a run would show its progress line
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and "Table 1" not in err
    assert "field '--json'" in _one_error(err)


# -- plot --------------------------------------------------------------------------------

@pytest.fixture
def route_file(tmp_path):
    path = tmp_path / "route.waypoints"
    save_mission(_mission(), path)
    return path


def test_plot_with_one_file_for_map_and_profile_is_refused(tmp_path, route_file, capsys):
    same = tmp_path / "one.png"
    code, _, err = _run(["plot", "mission", str(route_file), "--dem", str(DEFAULT_TILE_PATH),
                         "--map", str(same), "--profile", str(same)], capsys)
    assert code == 2 and "--map and --profile name the same file" in _one_error(err)
    assert not same.exists()


def test_plot_into_a_read_only_folder_writes_neither_plot(tmp_path, route_file, read_only,
                                                          capsys):
    code, _, err = _run(["plot", "mission", str(route_file), "--dem", str(DEFAULT_TILE_PATH),
                         "--map", str(tmp_path / "m.png"), "--profile",
                         str(read_only / "p.png")], capsys)
    assert code == 2 and "field '--profile'" in _one_error(err)
    assert _files(tmp_path) == ["route.waypoints"]


def test_plot_with_a_jpg_name_writes_a_real_jpeg(tmp_path, route_file, capsys):
    pytest.importorskip("PIL")
    out = tmp_path / "m.jpg"
    code, _, err = _run(["plot", "mission", str(route_file), "--dem", str(DEFAULT_TILE_PATH),
                         "--map", str(out), "--profile", str(tmp_path / "p.jpeg")], capsys)
    assert code == 0, err
    for path in (out, tmp_path / "p.jpeg"):
        data = path.read_bytes()
        assert data[:3] == b"\xff\xd8\xff" and data[-2:] == b"\xff\xd9"  # JPEG SOI ... EOI


def test_plot_with_an_unknown_image_suffix_is_refused(tmp_path, route_file, capsys):
    code, _, err = _run(["plot", "mission", str(route_file), "--dem", str(DEFAULT_TILE_PATH),
                         "--map", str(tmp_path / "m.bmp")], capsys)
    assert code == 2 and "field '--map'" in _one_error(err) and ".jpg" in err
    assert _files(tmp_path) == ["route.waypoints"]
