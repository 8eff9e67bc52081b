"""Readers as forgiving as Mission Planner and MAVProxy, as strict as safety needs (issue 27).

The corpus in tests/data/ecosystem (README there) holds real files from ArduPilot's autotest
and QGroundControl's unit tests; every one must load, and round-trip through .plan.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from mission_samples import assert_missions_equal, ridge_dem

from gcs_planner.errors import InputError
from gcs_planner.mission.commands import DO_JUMP, NAV_WAYPOINT
from gcs_planner.mission.files import load_mission, read_mission, save_mission
from gcs_planner.mission.legs import LegKind
from gcs_planner.mission.unchecked import checked_legs, needs_home, unchecked_items
from gcs_planner.mission.waypoints import parse_waypoints
from gcs_planner.mission.wire import to_vehicle_items

CORPUS = Path(__file__).resolve().parents[2] / "data" / "ecosystem"
CORPUS_FILES = sorted(p for p in CORPUS.iterdir() if p.name != "README.md")

HOME = "0\t1\t0\t16\t0\t0\t0\t0\t46.5\t6.5\t400\t1"
CLEAN = "\n".join([
    "QGC WPL 110", HOME,
    "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t30\t1",
    "2\t0\t3\t16\t0\t0\t0\tnan\t46.501\t6.501\t50\t1",
    "3\t0\t0\t16\t0\t0\t0\t0\t46.502\t6.502\t520.5\t1",
    "4\t0\t3\t177\t2\t1\t0\t0\t0\t0\t0\t1",
    "5\t0\t3\t21\t0\t0\t0\t0\t46.5\t6.5\t0\t1",
]) + "\n"


def _parse(text: str, notes: list[str] | None = None):
    return parse_waypoints(text, path="m.waypoints", notes=[] if notes is None else notes)


def test_comments_blank_lines_crlf_bom_spaces_and_trailing_fields_read_as_the_clean_file():
    clean = _parse(CLEAN)
    rows = CLEAN.splitlines()
    messy = ["\ufeffQGC WPL 110", "# written by hand", "", rows[1].replace("\t", "   "),
             *rows[2:4], rows[4] + "\tMP-extra\t7", "   ", *rows[5:]]
    notes: list[str] = []
    got = _parse("\r\n".join(messy).lstrip("\ufeff") + "\r\n", notes)
    assert_missions_equal(got, clean)
    assert notes == ["m.waypoints: line 7: fields past the 12th ignored (as Mission Planner "
                     "reads them)"]


def test_a_bom_on_disk_is_read(tmp_path):
    path = tmp_path / "bom.waypoints"
    path.write_bytes(b"\xef\xbb\xbf" + CLEAN.replace("\n", "\r\n").encode())
    assert_missions_equal(load_mission(path), _parse(CLEAN))


def test_gaps_and_duplicates_are_renumbered_in_file_order_with_a_note_naming_the_lines():
    rows = CLEAN.splitlines()
    renumbered = [rows[0], rows[1], rows[2], "7" + rows[3][1:], "7" + rows[4][1:], *rows[5:]]
    notes: list[str] = []
    got = _parse("\n".join(renumbered) + "\n", notes)
    assert_missions_equal(got, _parse(CLEAN))
    assert len(notes) == 1 and notes[0].startswith("m.waypoints: lines 4, 5: index out of "
                                                   "sequence")
    # DO_JUMP param1 names a row by its place in the file (as uploaded), not by its index
    jump = next(item for item in got.items if item.command == DO_JUMP)
    assert jump.param1 == 1.0  # file row 2 -> neutral item 1


def test_without_a_notes_list_the_renumbering_is_logged(caplog):
    text = CLEAN.replace("\n3\t0\t0\t16", "\n9\t0\t0\t16")
    mission = parse_waypoints(text, path="m.waypoints")
    assert len(mission.items) == 5
    assert "line 5: index out of sequence" in caplog.text


def test_the_fence_reader_stays_strict_about_the_index():
    from gcs_planner.mission.waypoints import read_rows

    text = CLEAN.replace("\n3\t0\t0\t16", "\n9\t0\t0\t16")
    with pytest.raises(InputError) as info:
        read_rows(text, "f.waypoints")
    assert (info.value.line, info.value.field) == (5, "index")


def test_a_zero_home_row_leaves_home_to_the_vehicle():
    mission = _parse(CLEAN.replace("46.5\t6.5\t400\t1\n1\t", "0\t0\t0\t1\n1\t", 1))
    assert mission.home is None and needs_home(mission)
    sent = to_vehicle_items(mission)
    assert (sent[0].x, sent[0].y, sent[0].z) == (0, 0, 0.0)


def test_the_current_flag_on_any_row_is_read_and_sent_on_the_first_item_only():
    rows = CLEAN.splitlines()
    rows[3] = rows[3].replace("2\t0\t3", "2\t1\t3", 1)
    mission = _parse("\n".join(rows) + "\n")
    assert mission.items[1].current == 1
    assert [item.current for item in to_vehicle_items(mission)] == [1, 0, 0, 0, 0, 0]


def test_int_frames_read_as_their_current_synonyms():
    rows = CLEAN.splitlines()
    rows[2] = rows[2].replace("1\t0\t3\t22", "1\t0\t6\t22")
    rows[4] = rows[4].replace("3\t0\t0\t16", "3\t0\t5\t16")
    got = _parse("\n".join(rows) + "\n")
    assert [item.frame for item in got.items][:3] == [3, 3, 0]


def test_nan_stays_only_where_the_firmware_allows_it():
    rows = CLEAN.splitlines()
    rows[4] = rows[4].replace("3\t0\t0\t16\t0\t0", "3\t0\t0\t16\tnan\t0")  # param1 hold
    got = _parse("\n".join(rows) + "\n")
    assert math.isnan(got.items[1].param4)  # NAV_WAYPOINT yaw: "unchanged"
    assert got.items[2].param1 == 0.0  # hold time: ArduPilot refuses NaN, sent as 0


@pytest.mark.parametrize("text, line, field", [
    ("QGC WPL 110\n" + HOME + "\n1\t0\t3\t16\t0\t0\t0\t0\t46.5\t6.5\n", 3, "row"),
    ("QGC WPL 110\n" + HOME + "\n1\t0\t3\t16\t0\t0\t0\t0\t46,5\t6.5\t9\t1\n", 3, "latitude"),
    ("QGC WPL 110\n" + HOME + "\n1\t0\t3\t16\t0\t0\t0\t0\t46.5\t6.5\tnan\t1\n", 3, "altitude"),
    ("QGC WPL 110\n" + HOME + "\n\n# c\n1\t0\t3\t177\t9\t1\t0\t0\t0\t0\t0\t1\n", 5, "param1"),
])
def test_bad_input_is_still_one_line_naming_file_line_and_field(text, line, field):
    with pytest.raises(InputError) as info:
        _parse(text)
    assert (info.value.line, info.value.field) == (line, field)
    assert "\n" not in str(info.value) and str(info.value).startswith(f"m.waypoints:{line}")


@pytest.mark.parametrize("path", CORPUS_FILES, ids=lambda p: p.name)
def test_every_corpus_file_loads_and_round_trips_through_plan(tmp_path, path):
    loaded = read_mission(path)
    assert loaded.mission.items
    plan = tmp_path / "back.plan"
    save_mission(loaded.mission, plan, complex_items=loaded.complex_items)
    assert_missions_equal(load_mission(plan), loaded.mission, header=False)
    if loaded.mission.firmware.name == "ARDUPILOT":  # a .waypoints file is ArduPilot's
        text = tmp_path / "back.waypoints"
        save_mission(load_mission(plan), text)
        assert_missions_equal(load_mission(text), loaded.mission, header=False)


def test_the_corpus_gap_is_renumbered_and_named():
    loaded = read_mission(CORPUS / "ardupilot_inf_loop.txt")
    assert [item.command for item in loaded.mission.items] == [19, DO_JUMP, NAV_WAYPOINT]
    assert len(loaded.notes) == 1 and ": line 5: index out of sequence" in loaded.notes[0]


def test_spline_waypoints_and_roi_are_named_unchecked_with_their_true_path():
    mission = load_mission(CORPUS / "ardupilot_copter_spline_mission.txt")
    unchecked = unchecked_items(mission)
    assert [u.wire_seq for u in unchecked] == [3, 4, 5, 6, 9, 11, 12]
    assert all(u.flown and "spline curve" in u.reason for u in unchecked)
    roi = parse_waypoints(CLEAN.replace("4\t0\t3\t177\t2\t1\t0\t0\t0\t0\t0",
                                        "4\t0\t3\t201\t0\t0\t0\t0\t46.6\t6.6\t0"), notes=[])
    assert [(u.wire_seq, u.flown) for u in unchecked_items(roi)] == [(4, False)]


def test_with_home_unknown_the_legs_that_do_not_need_it_are_judged_alone():
    zero = CLEAN.replace("46.5\t6.5\t400\t1\n1\t", "0\t0\t0\t1\n1\t", 1)
    rows = zero.splitlines()
    rows.insert(5, "3\t0\t0\t16\t0\t0\t0\t0\t46.502\t6.56\t520.5\t1")  # AMSL, over the ridge
    mission = _parse("\n".join(rows) + "\n")
    legs = checked_legs(mission, ridge_dem())
    assert [(leg.from_seq, leg.to_seq, leg.kind) for leg in legs] == [(3, 4, LegKind.ROUTE)]
    assert legs[0].min_clearance_m < 0  # the ridge (650 m) is above 520.5 m AMSL
    unchecked = {u.wire_seq: u for u in unchecked_items(mission)}
    assert sorted(unchecked) == [1, 2, 5, 6]  # relative items, the DO_JUMP, the landing
    assert "zero home row" in unchecked[1].reason and unchecked[5].command == DO_JUMP


def test_qgc_wpl_100_rows_are_read_in_their_own_column_order():
    # seq frame action p3 p4 p1 p2 current lon lat alt - autocontinue (pymavlink's v100)
    old = "\n".join([
        "QGC WPL 100",
        "0\t0\t25\t0\t0\t0\t0\t1\t6.5\t46.5\t400\t0\t1",
        "1\t3\t24\t0\t0\t15\t0\t0\t6.5\t46.5\t30\t0\t1",
        "2\t3\t25\t0\t7\t3\t2\t0\t6.501\t46.501\t50\t0\t1",
        "3\t3\t26\t0\t0\t0\t0\t0\t6.5\t46.5\t0\t0\t1",
    ]) + "\n"
    got = _parse(old)
    assert got.home is not None and (got.home.lat_e7, got.home.lon_e7) == (465000000, 65000000)
    assert [item.command for item in got.items] == [22, 16, 21]
    wp = got.items[1]
    assert (wp.param1, wp.param2, wp.param4, wp.lat_deg, wp.lon_deg, wp.z) == (
        3.0, 2.0, 7.0, 46.501, 6.501, 50.0)
    with pytest.raises(InputError) as info:
        _parse(old.replace("3\t3\t26", "3\t3\t99"))
    assert (info.value.line, info.value.field) == (5, "command")
    with pytest.raises(InputError) as info:
        _parse(CLEAN.replace("QGC WPL 110", "QGC WPL 100"))  # 12 fields: not a 100 row
    assert (info.value.line, info.value.field) == (2, "row")


def test_the_protobuf_layout_is_refused_in_one_line():
    with pytest.raises(InputError) as info:
        _parse("QGC WPL PB 110\nwaypoint {\n  command: 16\n}\n")
    assert (info.value.line, info.value.field) == (1, "header") and "protobuf" in str(info.value)


def test_a_px4_nan_param_written_to_waypoints_is_warned_about(tmp_path, caplog):
    import math as _math

    from gcs_planner.mission.items import MissionItem
    from gcs_planner.mission.model import Firmware, Home, Mission
    from gcs_planner.mission.waypoints import save_waypoints

    home = Home.from_deg(47.0, 8.0, 400.0)
    items = (MissionItem(seq=0, frame=3, command=16, param4=_math.nan, x=470000000,
                         y=80000000, z=30.0),)
    with caplog.at_level("WARNING"):
        save_waypoints(Mission(items, home, Firmware.PX4), tmp_path / "px4.waypoints")
    assert "row(s) 1" in caplog.text and "unchanged" in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING"):
        save_waypoints(Mission(items, home, Firmware.ARDUPILOT), tmp_path / "ap.waypoints")
    assert caplog.text == ""
