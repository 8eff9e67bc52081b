"""``check`` and ``show`` on missions other tools wrote (issue 27, point 4), over the ridge DEM:
flat ground at 400 m with a north-south ridge of 650 m at 6.53 E (tests/mission_samples.py).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from mission_samples import write_ridge_hgt

from gcs_planner.cli import main

CORPUS = Path(__file__).resolve().parents[1] / "data" / "ecosystem"
HOME_ZERO = "0\t1\t0\t16\t0\t0\t0\t0\t0\t0\t0\t1"


def _rows(*rows: str, home: str = HOME_ZERO) -> str:
    return "\r\n".join(["QGC WPL 110", home, *rows]) + "\r\n"  # as Mission Planner writes


# Takeoff 100 m over home, a relative waypoint, then two AMSL waypoints 120 m above the flat.
ZERO_HOME = _rows(
    "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t100\t1",
    "2\t0\t3\t16\t0\t0\t0\t0\t46.50\t6.50\t100\t1",
    "3\t0\t0\t16\t0\t0\t0\t0\t46.50\t6.51\t520\t1",
    "4\t0\t0\t16\t0\t0\t0\t0\t46.50\t6.52\t520\t1",
    "5\t0\t3\t21\t0\t0\t0\t0\t46.50\t6.52\t0\t1",
)


@pytest.fixture(autouse=True)
def wide_console(monkeypatch):
    monkeypatch.setenv("COLUMNS", "220")


@pytest.fixture(scope="module")
def dem(tmp_path_factory):
    return write_ridge_hgt(tmp_path_factory.mktemp("dem"))


def _file(tmp_path: Path, text: str, name: str = "imported.waypoints") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode())
    return path


def _check_json(capsys, *args: str) -> tuple[int, dict]:
    code = main(["check", *args, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_a_zero_home_row_is_checked_where_it_can_be_and_the_rest_named(capsys, tmp_path, dem):
    path = _file(tmp_path, ZERO_HOME)
    code, doc = _check_json(capsys, str(path), "--dem", str(dem))
    assert code == 1 and doc["verdict"] == "unproven" and not doc["feasible"]
    assert [(leg["from_seq"], leg["to_seq"], leg["status"]) for leg in doc["legs"]] == [
        (3, 4, "OK")]
    assert doc["legs"][0]["min_clearance_m"] == pytest.approx(120.0)
    assert [(u["seq"], u["command"], u["flown"]) for u in doc["unchecked"]] == [
        (1, "NAV_TAKEOFF", True), (2, "NAV_WAYPOINT", True), (5, "NAV_LAND", True)]
    assert "zero home row" in doc["unchecked"][0]["reason"]


def test_the_table_lists_the_unchecked_items_and_the_error_says_not_proven(capsys, tmp_path,
                                                                           dem):
    path = _file(tmp_path, ZERO_HOME)
    assert main(["check", str(path), "--dem", str(dem)]) == 1
    out, err = capsys.readouterr()
    assert "unchecked items" in out and "NAV_TAKEOFF" in out and "--home" in out
    assert "not proven: 3 flown items not checked (seq 1, 2, 5)" in err
    assert "OK: every" not in out


def test_with_home_given_the_relative_items_are_judged_over_the_dem(capsys, tmp_path, dem):
    path = _file(tmp_path, ZERO_HOME)
    code, doc = _check_json(capsys, str(path), "--dem", str(dem), "--home", "46.5,6.5")
    assert code == 0 and doc["verdict"] == "safe" and doc["unchecked"] == []
    assert [(leg["from_seq"], leg["to_seq"]) for leg in doc["legs"]] == [
        (1, 2), (2, 3), (3, 4), (4, 5)]
    # home at the DEM's ground (400 m): the relative waypoint flies at 500 m AMSL
    assert doc["legs"][1]["min_clearance_m"] == pytest.approx(100.0)


def test_home_given_puts_a_relative_leg_into_the_ridge(capsys, tmp_path, dem):
    low = ZERO_HOME.replace("46.50\t6.51\t520", "46.50\t6.54\t520").replace(
        "2\t0\t3\t16\t0\t0\t0\t0\t46.50\t6.50\t100", "2\t0\t3\t16\t0\t0\t0\t0\t46.50\t6.52\t100")
    path = _file(tmp_path, low)
    code, doc = _check_json(capsys, str(path), "--dem", str(dem), "--home", "46.5,6.5,400")
    assert code == 1 and doc["verdict"] == "unsafe"
    bad = doc["offending_legs"][0]
    assert (bad["from_seq"], bad["to_seq"], bad["status"]) == (2, 3, "LOW")
    assert bad["min_clearance_m"] < 0  # 500 m AMSL across the 650 m ridge


def test_home_given_replaces_the_planned_home_with_a_warning(capsys, tmp_path, dem):
    path = _file(tmp_path, ZERO_HOME, "planned.waypoints")
    text = ZERO_HOME.replace(HOME_ZERO, "0\t1\t0\t16\t0\t0\t0\t0\t46.5\t6.5\t400\t1")
    path.write_bytes(text.encode())
    assert main(["check", str(path), "--dem", str(dem), "--home", "46.5,6.5,450"]) == 0
    err = capsys.readouterr().err
    assert "--home 46.5000000, 6.5000000, 450.00 m replaces the file's planned home" in err


def test_gaps_in_the_index_are_renumbered_with_a_warning_naming_the_lines(capsys, tmp_path,
                                                                          dem):
    path = _file(tmp_path, ZERO_HOME.replace("\r\n3\t", "\r\n7\t").replace("\r\n4\t", "\r\n7\t"))
    assert main(["check", str(path), "--dem", str(dem), "--home", "46.5,6.5"]) == 0
    err = capsys.readouterr().err
    assert "lines 5, 6: index out of sequence" in err


def test_show_prints_what_will_be_sent_and_the_unchecked_items(capsys, tmp_path, dem):
    path = _file(tmp_path, ZERO_HOME)
    assert main(["show", str(path), "--dem", str(dem), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["home"] is None and [i["seq"] for i in doc["items"]] == [1, 2, 3, 4, 5]
    assert [i["alt_amsl_m"] for i in doc["items"]] == [None, None, 520.0, 520.0, None]
    assert [u["seq"] for u in doc["unchecked"]] == [1, 2, 5]


def test_spline_waypoints_are_named_unchecked(capsys, tmp_path, dem):
    path = _file(tmp_path, _rows(
        "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t100\t1",
        "2\t0\t3\t82\t0\t0\t0\t0\t46.50\t6.51\t100\t1",
        "3\t0\t3\t16\t0\t0\t0\t0\t46.50\t6.52\t100\t1",
        home="0\t1\t0\t16\t0\t0\t0\t0\t46.5\t6.5\t400\t1"))
    code, doc = _check_json(capsys, str(path), "--dem", str(dem))
    assert code == 1 and doc["verdict"] == "unproven"
    assert [(u["seq"], u["command"]) for u in doc["unchecked"]] == [(2, "NAV_SPLINE_WAYPOINT")]
    assert all(leg["ok"] for leg in doc["legs"])


def test_an_roi_is_listed_but_does_not_stop_a_safe_verdict(capsys, tmp_path, dem):
    path = _file(tmp_path, _rows(
        "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t100\t1",
        "2\t0\t3\t201\t0\t0\t0\t0\t46.51\t6.53\t0\t1",
        "3\t0\t3\t16\t0\t0\t0\t0\t46.50\t6.52\t100\t1",
        home="0\t1\t0\t16\t0\t0\t0\t0\t46.5\t6.5\t400\t1"))
    assert main(["check", str(path), "--dem", str(dem)]) == 0
    out = capsys.readouterr().out
    assert "unchecked items" in out and "DO_SET_ROI" in out and "OK: every" in out


def _simple(command: int, frame: int, params: list) -> dict:
    return {"type": "SimpleItem", "command": command, "frame": frame, "autoContinue": True,
            "params": params}


def test_a_survey_plan_is_checked_on_the_items_qgc_uploads(capsys, tmp_path, dem):
    lane = [_simple(16, 3, [0, 0, 0, None, 46.501, lon, 60]) for lon in (6.501, 6.503)]
    survey = {"type": "ComplexItem", "complexItemType": "survey", "version": 5,
              "polygon": [[46.5009, 6.5009], [46.5009, 6.5031], [46.5011, 6.5031]],
              "TransectStyleComplexItem": {"version": 2, "Items": [
                  lane[0], _simple(206, 2, [25, 0, 1, 0, 0, 0, 0]), lane[1],
                  _simple(206, 2, [0, 0, 1, 0, 0, 0, 0])]}}
    items = [_simple(22, 3, [0, 0, 0, None, 46.5, 6.5, 30]), survey, _simple(20, 2, [0] * 7)]
    path = tmp_path / "survey.plan"
    path.write_text(json.dumps({
        "fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
        "mission": {"version": 2, "firmwareType": 3, "vehicleType": 2,
                    "plannedHomePosition": [46.5, 6.5, 400], "items": items}}))
    code, doc = _check_json(capsys, str(path), "--dem", str(dem), "--clearance", "20")
    assert code == 0 and doc["verdict"] == "safe"
    assert doc["complex_items"][0]["complex_item_type"] == "survey"
    assert (doc["complex_items"][0]["first_seq"], doc["complex_items"][0]["last_seq"]) == (2, 5)
    assert [(leg["from_seq"], leg["to_seq"]) for leg in doc["legs"]][:3] == [
        (1, 2), (2, 4), (4, 6)]


def test_convert_keeps_the_survey_in_a_plan_and_says_a_waypoints_file_cannot(capsys,
                                                                          tmp_path):
    lane = [_simple(16, 3, [0, 0, 0, None, 46.501, lon, 60]) for lon in (6.501, 6.503)]
    survey = {"type": "ComplexItem", "complexItemType": "survey", "version": 5,
              "polygon": [[46.5, 6.5], [46.5, 6.51], [46.51, 6.51]],
              "TransectStyleComplexItem": {"version": 2, "Items": lane}}
    source = tmp_path / "in.plan"
    source.write_text(json.dumps({
        "fileType": "Plan", "version": 1, "mission": {
            "version": 2, "firmwareType": 3, "plannedHomePosition": [46.5, 6.5, 400],
            "items": [_simple(22, 3, [0, 0, 0, None, 46.5, 6.5, 30]), survey]}}))
    assert main(["convert", str(source), str(tmp_path / "out.plan")]) == 0
    items = json.loads((tmp_path / "out.plan").read_text())["mission"]["items"]
    assert items[1]["complexItemType"] == "survey" and items[1]["polygon"] == survey["polygon"]
    capsys.readouterr()
    assert main(["convert", str(source), str(tmp_path / "out.waypoints")]) == 0
    assert "1 complex items (survey/corridor) written as their mission items" in (
        capsys.readouterr().err)
    assert len((tmp_path / "out.waypoints").read_text().splitlines()) == 5  # header, home, 3


@pytest.mark.parametrize("name", ["ardupilot_inf_loop.txt", "ardupilot_aux_functions.txt",
                                  "qgc_OldFileFormat.mission"])
def test_corpus_files_off_the_dem_are_refused_in_one_line(capsys, tmp_path, dem, name):
    path = tmp_path / name  # from a copy: tests write only to tmp_path
    shutil.copy(CORPUS / name, path)
    assert main(["check", str(path), "--dem", str(dem)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "the DEM does not cover the mission" in err[-1] and "--dem" in err[-1]


@pytest.mark.parametrize("args, text", [
    (["--home", "46.5"], "expected LAT,LON or LAT,LON,ALT"),
    (["--home", "95,6.5"], "out of range"),
])
def test_a_bad_home_is_refused_by_the_parser(capsys, tmp_path, dem, args, text):
    path = _file(tmp_path, ZERO_HOME)
    with pytest.raises(SystemExit) as info:
        main(["check", str(path), "--dem", str(dem), *args])
    assert info.value.code == 2 and text in capsys.readouterr().err


def test_bad_input_is_one_line_naming_file_line_and_field(capsys, tmp_path, dem):
    path = _file(tmp_path, ZERO_HOME.replace("46.50\t6.51\t520", "46,50\t6.51\t520"))
    assert main(["check", str(path), "--dem", str(dem)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and f"{path}:5" in err and "field 'latitude'" in err


def test_show_gives_a_jump_target_as_the_seq_it_is_sent_as(capsys, tmp_path):
    path = _file(tmp_path, _rows(
        "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t30\t1",
        "2\t1\t3\t16\t0\t0\t0\t0\t46.501\t6.501\t50\t1",
        "3\t0\t3\t177\t2\t1\t0\t0\t0\t0\t0\t1",
        home="0\t1\t0\t16\t0\t0\t0\t0\t46.5\t6.5\t400\t1"))
    for firmware, target in (("ardupilot", 2.0), ("px4", 1.0)):
        assert main(["show", str(path), "--json", "--firmware", firmware]) == 0
        items = json.loads(capsys.readouterr().out)["items"]
        jump = items[-1]
        assert jump["command_name"] == "DO_JUMP" and jump["params"][0] == target
        assert items[int(target) - items[0]["seq"]]["command_name"] == "NAV_WAYPOINT"
