"""CLI show / check / convert on the shared examples, our exports and a generated ridge DEM."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from mission_samples import (
    RIDGE_HOME,
    ridge_dem,
    ridge_mission,
    write_ridge_hgt,
)
from shared_data import MAVLINK_EXAMPLES as EXAMPLES

from gcs_planner.cli import main
from gcs_planner.mission import AltitudeFrame, BuildOptions, Finish, build_mission, save_mission
from gcs_planner.mission.waypoints import format_waypoints, load_waypoints


@pytest.fixture(autouse=True)
def wide_console(monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")


@pytest.fixture(scope="module")
def ridge_hgt(tmp_path_factory):
    return write_ridge_hgt(tmp_path_factory.mktemp("dem"))


def _examples() -> list:
    if not EXAMPLES.is_dir():
        pytest.skip(f"shared examples folder missing: {EXAMPLES}")
    return [EXAMPLES / "example.waypoints", EXAMPLES / "example.plan"]


@pytest.mark.parametrize("name", ["example.waypoints", "example.plan"])
def test_show_lists_the_shared_examples(capsys, name):
    path = next(p for p in _examples() if p.name == name)
    assert main(["show", str(path)]) == 0
    out = capsys.readouterr().out
    for text in ("HOME", "NAV_TAKEOFF", "DO_CHANGE_SPEED", "46.5191234", "470.50",
                 "NAV_RETURN_TO_LAUNCH", "3 REL HOME"):
        assert text in out


def test_show_with_dem_adds_agl_and_leg_clearance(capsys, tmp_path, ridge_hgt):
    path = tmp_path / "ridge.plan"
    save_mission(ridge_mission(), path)
    assert main(["show", str(path), "--dem", str(ridge_hgt)]) == 0
    out = capsys.readouterr().out
    assert "AGL" in out and "leg min clr" in out and "-150." in out


@pytest.mark.parametrize("name", ["example.waypoints", "example.plan"])
def test_check_passes_the_examples_over_flat_ground(capsys, ridge_hgt, name):
    path = next(p for p in _examples() if p.name == name)
    assert main(["check", str(path), "--dem", str(ridge_hgt), "--clearance", "10"]) == 0
    assert "OK: every en-route leg clears the terrain by >= 10 m" in capsys.readouterr().out


def test_check_fails_a_leg_through_a_ridge_with_high_end_points(capsys, tmp_path, ridge_hgt):
    path = tmp_path / "ridge.waypoints"
    save_mission(ridge_mission(), path)
    assert main(["check", str(path), "--dem", str(ridge_hgt)]) == 1
    captured = capsys.readouterr()
    assert "LOW" in captured.out
    # Out across the ridge and RTL back across it; the takeoff climb (leg 0) is fine.
    assert "unsafe: 2 of 3 legs below 30 m" in captured.err  # the default, as plan
    assert "legs 1 (seq 3->4, -150.00 m), 2 (seq 4->5, -150.00 m)" in captured.err
    high = tmp_path / "high.waypoints"
    save_mission(ridge_mission(700.0), high)
    assert main(["check", str(high), "--dem", str(ridge_hgt), "--clearance", "30"]) == 0


def test_check_outside_the_dem_is_bad_input_saying_the_dem_does_not_cover_it(
        capsys, tmp_path, ridge_hgt):
    wp = _examples()[0]
    text = wp.read_text().replace("46.5", "45.5")  # move the mission off the tile
    moved = tmp_path / "moved.waypoints"
    moved.write_text(text)
    assert main(["check", str(moved), "--dem", str(ridge_hgt)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1
    assert "the DEM does not cover the mission" in err and "inf" not in err


def test_check_requires_a_dem(capsys):
    with pytest.raises(SystemExit) as info:
        main(["check", "x.waypoints"])
    assert info.value.code == 2


def test_convert_waypoints_plan_waypoints_is_exact(capsys, tmp_path):
    src = _examples()[0]
    plan, back = tmp_path / "a.plan", tmp_path / "b.waypoints"
    assert main(["convert", str(src), str(plan)]) == 0
    assert main(["convert", str(plan), str(back)]) == 0
    assert format_waypoints(load_waypoints(back)) == format_waypoints(load_waypoints(src))
    assert json.loads(plan.read_text())["mission"]["firmwareType"] == 3


def test_convert_to_geojson_with_dem(tmp_path, ridge_hgt):
    src = _examples()[1]
    out = tmp_path / "m.geojson"
    assert main(["convert", str(src), str(out), "--dem", str(ridge_hgt)]) == 0
    line = json.loads(out.read_text())["features"][0]
    assert line["properties"]["agl_m"][0] == pytest.approx(42.0, abs=0.01)


BAD_WAYPOINTS = {
    "header": ("QGC WPL 999\n", "bad.waypoints:1: field 'header'"),
    "11 fields": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\n",
                  "bad.waypoints:2: field 'row'"),
    "command": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n"
                "1\t0\t3\t16.5\t0\t0\t0\t0\t1\t2\t3\t1\n", "bad.waypoints:3: field 'command'"),
    "lat 95": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n"
               "1\t0\t3\t16\t0\t0\t0\t0\t95\t2\t3\t1\n", "bad.waypoints:3: field 'latitude'"),
    "frame": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n"
              "1\t0\t99\t16\t0\t0\t0\t0\t1\t2\t3\t1\n", "bad.waypoints:3: field 'frame'"),
}


@pytest.mark.parametrize("case", list(BAD_WAYPOINTS))
def test_bad_input_is_one_line_exit_2_and_leaves_the_output_untouched(capsys, tmp_path,
                                                                      case):
    text, expected = BAD_WAYPOINTS[case]
    bad, out = tmp_path / "bad.waypoints", tmp_path / "out.plan"
    bad.write_text(text)
    out.write_text("previous content\n")
    assert main(["convert", str(bad), str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and expected in err
    assert out.read_text() == "previous content\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.waypoints", "out.plan"]


def test_plan_missing_home_is_exit_2_naming_the_json_path(capsys, tmp_path):
    src = _examples()[1]
    data = json.loads(src.read_text())
    del data["mission"]["plannedHomePosition"]
    bad, out = tmp_path / "bad.plan", tmp_path / "out.waypoints"
    bad.write_text(json.dumps(data))
    shutil.copy(_examples()[0], out)
    before = out.read_bytes()
    assert main(["show", str(bad)]) == 2
    assert main(["convert", str(bad), str(out)]) == 2
    err = capsys.readouterr().err
    assert "bad.plan: field 'mission.plannedHomePosition': missing" in err
    assert out.read_bytes() == before


def _terrain_frame_ridge(tmp_path):
    nodes = [[46.50, 6.50, 500.0], [46.50, 6.505, 500.0], [46.50, 6.51, 500.0]]
    options = BuildOptions(frame=AltitudeFrame.TERRAIN, takeoff_alt_m=100.0, finish=Finish.RTL)
    path = tmp_path / "r_terrain.waypoints"
    save_mission(build_mission(nodes, RIDGE_HOME, options, terrain=ridge_dem()), path)
    return path


def test_show_numbers_warnings_by_wire_seq_in_one_line(capsys, tmp_path):
    path = _terrain_frame_ridge(tmp_path)  # takeoff 1, speed 2, waypoints 3-5, RTL 6
    assert main(["show", str(path)]) == 0
    captured = capsys.readouterr()
    assert "NAV_TAKEOFF" in captured.out
    lines = [line for line in captured.err.splitlines() if "terrain frame" in line]
    assert len(lines) == 1 and "items 1, 3-5: terrain frame" in lines[0]
    assert "item 0" not in captured.err


def test_show_json_lists_the_items_by_wire_seq(capsys, tmp_path, ridge_hgt):
    src = _examples()[0]
    assert main(["show", str(src), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["firmware"] == "ARDUPILOT" and data["home"]["alt_amsl_m"] == 412.0
    assert [i["seq"] for i in data["items"]] == [1, 2, 3, 4, 5]
    assert data["items"][0]["command_name"] == "NAV_TAKEOFF"
    assert data["items"][3]["alt_amsl_m"] == 470.5 and data["items"][3]["agl_m"] is None
    path = tmp_path / "ridge.plan"
    save_mission(ridge_mission(), path)
    assert main(["show", str(path), "--dem", str(ridge_hgt), "--json"]) == 0
    items = json.loads(capsys.readouterr().out)["items"]
    assert items[2]["agl_m"] == pytest.approx(100.0, abs=0.01)
    assert items[3]["leg_min_clearance_m"] == pytest.approx(-150.0, abs=0.5)


def test_check_json_gives_verdict_legs_and_offenders_with_the_same_exit_codes(
        capsys, tmp_path, ridge_hgt):
    path = tmp_path / "ridge.waypoints"
    save_mission(ridge_mission(), path)
    assert main(["check", str(path), "--dem", str(ridge_hgt), "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["verdict"] == "unsafe" and data["required_clearance_m"] == 30.0
    assert [(leg["from_seq"], leg["to_seq"]) for leg in data["legs"]] == [(1, 3), (3, 4),
                                                                        (4, 5)]
    assert [leg["leg"] for leg in data["offending_legs"]] == [1, 2]
    assert data["offending_legs"][0]["min_clearance_m"] == pytest.approx(-150.0, abs=0.5)
    safe = _examples()[0]
    assert main(["check", str(safe), "--dem", str(ridge_hgt), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["verdict"] == "safe" and data["offending_legs"] == []
    assert all(leg["status"] == "OK" for leg in data["legs"])


def test_convert_json_names_the_output_and_item_count(capsys, tmp_path):
    out = tmp_path / "a.plan"
    assert main(["convert", str(_examples()[0]), str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["output"] == str(out) and data["items"] == 5


@pytest.mark.parametrize(("epsg", "label"), [(None, "unknown (assumed AMSL)"),
                                             (4979, "EPSG:4979")])
def test_show_and_check_warn_once_when_the_dem_datum_is_not_amsl(capsys, tmp_path, epsg,
                                                                 label):
    from gcs_planner.terrain.geotiff import write_geotiff

    dem = write_geotiff(ridge_dem(), tmp_path / "ridge.tif", vertical_epsg=epsg)
    src = _examples()[0]
    for command in ("show", "check"):
        assert main([command, str(src), "--dem", str(dem)]) == 0
        err = capsys.readouterr().err
        assert err.count("not a geoid/MSL datum") == 1 and repr(label) in err
        assert "AGL and clearance assume its heights are AMSL" in err


def test_a_geoid_dem_gives_no_datum_warning(capsys, ridge_hgt):
    assert main(["check", str(_examples()[0]), "--dem", str(ridge_hgt)]) == 0
    assert "geoid/MSL" not in capsys.readouterr().err


def test_show_lists_params_1_to_4_of_every_item(capsys):
    src = _examples()[0]  # DO_CHANGE_SPEED 1 6 -1 0, waypoints with acceptance radius 2
    assert main(["show", str(src)]) == 0
    rows = {line.split()[0]: line.split() for line in capsys.readouterr().out.splitlines()
            if line.strip()[:1].isdigit()}
    assert rows["2"][1:7] == ["DO_CHANGE_SPEED", "2", "MISSION", "1", "6", "-1"]
    assert rows["2"][7] == "0"
    assert rows["3"][1:8] == ["NAV_WAYPOINT", "3", "REL", "HOME", "0", "2", "0"]


def test_show_marks_nan_params_and_keeps_large_ones_exact(capsys, tmp_path):
    mission = load_waypoints(_examples()[0])
    path = tmp_path / "m.plan"
    save_mission(mission, path)
    data = json.loads(path.read_text())
    data["mission"]["items"][2]["params"][3] = None  # yaw NaN: "keep heading"
    data["mission"]["items"][2]["params"][0] = 123456.5
    path.write_text(json.dumps(data))
    assert main(["show", str(path)]) == 0
    row = next(line.split() for line in capsys.readouterr().out.splitlines()
               if line.split()[:1] == ["3"])
    assert row[5:9] == ["123456.5", "2", "0", "-"]


def test_convert_from_geojson_is_refused_up_front_as_export_only(capsys, tmp_path):
    geojson, out = tmp_path / "x.geojson", tmp_path / "y.waypoints"
    assert main(["convert", str(_examples()[0]), str(geojson)]) == 0
    capsys.readouterr()
    assert main(["convert", str(geojson), str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"error: {geojson}: GeoJSON is export-only: convert from .waypoints or .plan"
    assert not out.exists()


def test_a_short_planned_home_position_is_reported_whole(capsys, tmp_path):
    data = json.loads(_examples()[1].read_text())
    data["mission"]["plannedHomePosition"] = [46.5, 6.5]
    bad = tmp_path / "bad.plan"
    bad.write_text(json.dumps(data))
    assert main(["show", str(bad)]) == 2
    assert capsys.readouterr().err.strip() == (
        f"error: {bad}: field 'mission.plannedHomePosition': expected 3 values (latitude, "
        "longitude, altitude AMSL), got 2")


@pytest.mark.parametrize("command", ["show", "convert"])
def test_an_altitude_the_wire_cannot_carry_is_refused_at_load(capsys, tmp_path, command):
    text = _examples()[0].read_text().replace("470.500000", "1e39")
    bad, out = tmp_path / "big.waypoints", tmp_path / "big.plan"
    bad.write_text(text)
    argv = ["show", str(bad)] if command == "show" else ["convert", str(bad), str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err == (f"error: {bad}:6: field 'altitude': altitude 1e+39 does not fit the "
                   "wire's float32 (|value| <= 3.402823e+38)")
    assert not out.exists()


@pytest.mark.parametrize("target", ["README.md/x.waypoints", "/proc/x/y.waypoints"])
def test_convert_to_an_impossible_place_is_one_line(capsys, tmp_path, target):
    if target.startswith("/proc") and not Path("/proc/self").exists():
        pytest.skip("no /proc here")
    (tmp_path / "README.md").write_text("x")
    out = target if target.startswith("/") else str(tmp_path / target)
    assert main(["convert", str(_examples()[0]), out]) == 2
    err = capsys.readouterr().err.strip()
    reason = "No such file or directory" if target.startswith("/proc") else "Not a directory"
    assert err == f"error: {out}: cannot write here: {reason}"
