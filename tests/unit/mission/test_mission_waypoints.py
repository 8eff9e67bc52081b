""".waypoints (QGC WPL 110/120): exact round trips, pymavlink interop, strict format, bad input."""

from __future__ import annotations

import math
import os
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mission_samples import HOME, assert_missions_equal, sample_mission
from shared_data import MAVLINK_EXAMPLES as EXAMPLES

from gcs_planner.errors import InputError
from gcs_planner.mission import Finish, Firmware, Mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.waypoints import (
    format_waypoints,
    load_waypoints,
    parse_waypoints,
    save_waypoints,
)

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavwp  # noqa: E402


def qgc_strict_check(text: str) -> None:
    """What QGC's own reader demands: header, TAB split, 12 fields, ints where ints go."""
    assert "\r" not in text and text.endswith("\n")
    lines = text.split("\n")[:-1]
    assert lines[0] == "QGC WPL 110"
    for n, line in enumerate(lines[1:]):
        fields = line.split("\t")
        assert len(fields) == 12, line
        assert all(re.fullmatch(r"-?\d+", fields[i]) for i in (0, 1, 2, 3, 11)), line
        assert int(fields[0]) == n
        assert all(re.fullmatch(r"-?\d+\.\d+", f) for f in fields[4:11]), line
        assert re.fullmatch(r"-?\d+\.\d{8}", fields[8]) and re.fullmatch(r"-?\d+\.\d{8}",
                                                                            fields[9])


@pytest.mark.parametrize("firmware", list(Firmware))
@pytest.mark.parametrize("finish", list(Finish))
def test_mission_file_mission_is_exact(tmp_path, firmware, finish):
    mission = sample_mission(firmware, finish)
    path = tmp_path / "m.waypoints"
    save_waypoints(mission, path)
    back = load_waypoints(path, firmware=firmware)
    assert_missions_equal(mission, back, nan_as_zero=True, header=False)
    qgc_strict_check(path.read_text())


def test_nan_params_are_written_as_zero_and_file_has_no_comments():
    text = format_waypoints(sample_mission())
    assert "nan" not in text.lower() and "#" not in text


def test_our_file_loads_in_pymavlink_with_the_same_items(tmp_path):
    mission = sample_mission()
    path = tmp_path / "m.waypoints"
    save_waypoints(mission, path)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(mission.items) + 1
    home = loader.wp(0)
    assert (home.x, home.y, home.z) == pytest.approx((46.518, 6.566, 412.0), abs=1e-9)
    for item in mission.items:
        wp = loader.wp(item.seq + 1)
        assert (wp.seq, wp.frame, wp.command) == (item.seq + 1, item.frame, item.command)
        assert wp.autocontinue == item.autocontinue
        p = [0.0 if math.isnan(v) else v for v in item.params]
        assert [wp.param1, wp.param2, wp.param3, wp.param4] == pytest.approx(p, abs=1e-9)
        if item.positional:
            assert round(wp.x * 1e7) == item.x and round(wp.y * 1e7) == item.y
        assert wp.z == pytest.approx(item.z, abs=1e-6)


def test_files_saved_by_pymavlink_load_in_ours(tmp_path):
    source = tmp_path / "ours.waypoints"
    save_waypoints(sample_mission(), source)
    loader = mavwp.MAVWPLoader()
    loader.load(str(source))
    loader.wp(2).comment = "a comment line pymavlink writes"
    loader.wp(3).param4 = math.nan  # NAV_WAYPOINT yaw: pymavlink writes "nan"
    loader.wp(2).param1 = math.nan  # DO_CHANGE_SPEED param1: NaN not allowed there
    resaved = tmp_path / "pymavlink.waypoints"
    loader.save(str(resaved))
    assert "#" in resaved.read_text() and "nan" in resaved.read_text()
    back = load_waypoints(resaved)
    assert math.isnan(back.items[2].param4) and back.items[1].param1 == 0.0
    assert len(back.items) == loader.count() - 1
    for item in back.items:
        wp = loader.wp(item.seq + 1)
        assert (item.command, item.frame) == (wp.command, wp.frame)
        if item.positional:  # %f keeps 6 decimals: within 0.5e-6 deg of pymavlink's value
            assert abs(item.lat_deg - wp.x) <= 5e-7 and abs(item.lon_deg - wp.y) <= 5e-7


def test_example_file_reads_as_the_notes_describe():
    path = EXAMPLES / "example.waypoints"
    if not path.exists():
        pytest.skip(f"shared example missing: {path}")
    mission = load_waypoints(path)
    assert mission.home == HOME
    assert [i.command for i in mission.items] == [22, 178, 16, 16, 20]
    assert [i.frame for i in mission.items] == [3, 2, 3, 0, 2]
    assert mission.items[2].x == 465191234 and mission.items[3].z == 470.5


def test_reader_accepts_crlf_spaces_comments_120_and_mission_planner_home():
    rows = ["0 1 0 0 0 0 0 0 46.518000 6.566000 412.000000 1",  # old MP home: command 0
            "# a comment", "", "1 0 6 16 0 2 0 0 46.51912340 6.56745670 45.000000 1"]
    mission = parse_waypoints("\r\n".join(["QGC WPL 110", *rows]) + "\r\n")
    assert mission.home == HOME and mission.items[0].frame == 3  # 6 read as 3
    no_home = parse_waypoints("QGC WPL 120\n0\t0\t3\t16\t0\t0\t0\t0\t1.5\t2.5\t10\t1\n")
    assert no_home.home is None and no_home.items[0].x == 15_000_000


def test_decimal_point_ignores_the_locale():
    import locale

    old = locale.setlocale(locale.LC_NUMERIC)
    for name in ("de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8"):
        try:
            locale.setlocale(locale.LC_NUMERIC, name)
            break
        except locale.Error:
            continue
    try:
        text = format_waypoints(sample_mission())
    finally:
        locale.setlocale(locale.LC_NUMERIC, old)
    assert "46.51912340" in text and "," not in text


def test_do_jump_targets_count_the_home_row():
    items = (MissionItem(0, 3, 16, x=10, y=10, z=5.0), MissionItem(1, 2, 177, param1=0.0,
                                                                   param2=3.0))
    text = format_waypoints(Mission(items, HOME))
    assert text.splitlines()[3].split("\t")[4] == "1.00000000"
    assert parse_waypoints(text).items[1].param1 == 0.0


WIRE_HOME = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t46.5\t6.5\t400\t1\n"


def _row(*, current="0", frame="3", command="16", p1="0", p4="0", lat="46.5", lon="6.5",
         z="30", auto="1") -> str:
    return "\t".join(["1", current, frame, command, p1, "0", "0", p4, lat, lon, z, auto])


BAD = {
    "header": ("QGC WPL 999\n", 1, "header"),
    "11 fields": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\n", 2, "row"),
    "command": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n"
                "1\t0\t3\twp\t0\t0\t0\t0\t1\t2\t3\t1\n", 3, "command"),
    "lat 95": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n"
               "1\t0\t3\t16\t0\t0\t0\t0\t95\t2\t3\t1\n", 3, "latitude"),
    "frame": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n"
              "1\t0\t42\t16\t0\t0\t0\t0\t1\t2\t3\t1\n", 3, "frame"),
    "comma": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t46,5\t2\t3\t1\n", 2, "latitude"),
    "jump": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n"
             "1\t0\t2\t177\t7\t1\t0\t0\t0\t0\t0\t1\n", 3, "param1"),
    # Numbers the wire (MISSION_ITEM_INT: float32 params/z, int32 x/y, uint16 command,
    # uint8 frame/current/autocontinue) cannot carry.
    **{name: (WIRE_HOME + row + "\n", 3, field) for name, (row, field) in {
        "z 1e39": (_row(z="1e39"), "altitude"),
        "z -1e300": (_row(z="-1e300"), "altitude"),
        "z 1e400 (inf)": (_row(z="1e400"), "altitude"),
        "z nan": (_row(z="nan"), "altitude"),
        "param1 1e39": (_row(p1="1e39"), "param1"),
        "param4 -1e300": (_row(p4="-1e300"), "param4"),
        "lat 1e300": (_row(lat="1e300"), "latitude"),
        "lon -181": (_row(lon="-181"), "longitude"),
        "raw x 3e9": (_row(command="178", frame="2", lat="3e9"), "latitude"),
        "raw y inf": (_row(command="178", frame="2", lon="1e999"), "longitude"),
        "command 65536": (_row(command="65536"), "command"),
        "frame 256": (_row(frame="256"), "frame"),
        "current 2": (_row(current="2"), "current"),
        "current -1": (_row(current="-1"), "current"),
        "autocontinue 256": (_row(auto="256"), "autocontinue"),
    }.items()},
    "home alt 1e39": ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t1e39\t1\n", 2,
                      "altitude"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_names_file_line_and_field(case):
    text, line, field = BAD[case]
    with pytest.raises(InputError) as info:
        parse_waypoints(text, path="bad.waypoints")
    err = info.value
    assert (err.path, err.line, err.field) == ("bad.waypoints", line, field)
    assert str(err).startswith(f"bad.waypoints:{line}: field '{field}': ")
    assert "\n" not in str(err)


def test_out_of_range_numbers_say_what_the_wire_carries():
    def message(text: str) -> str:
        with pytest.raises(InputError) as info:
            parse_waypoints(text, path="x.waypoints")
        return str(info.value)

    assert message(WIRE_HOME + _row(z="1e39")) == (
        "x.waypoints:3: field 'altitude': altitude 1e+39 does not fit the wire's float32 "
        "(|value| <= 3.402823e+38)")
    assert message(WIRE_HOME + _row(p1="1e300")) == (
        "x.waypoints:3: field 'param1': param1 1e+300 does not fit the wire's float32 "
        "(|value| <= 3.402823e+38)")
    assert message(WIRE_HOME + _row(command="178", frame="2", lat="3e9")) == (
        "x.waypoints:3: field 'latitude': latitude 3e+09 outside int32 [-2147483648, "
        "2147483647] (a raw param of a command without a position)")
    assert message(WIRE_HOME + _row(command="70000")).endswith(
        "field 'command': command 70000 outside [0, 65535]")
    # The largest float32 itself is fine.
    big = parse_waypoints(WIRE_HOME + _row(z="3.4028234e38"))
    assert big.items[0].z == 3.4028234e38


def _mission_strategy(nan: bool) -> st.SearchStrategy[Mission]:
    param = st.floats(-1e6, 1e6, allow_nan=False).map(lambda v: round(v, 6))
    p4 = st.one_of(param, st.just(math.nan)) if nan else param

    def item(seq: int, draw: st.DrawFn) -> MissionItem:
        command = draw(st.sampled_from([16, 22, 21, 17, 178, 20, 183]))
        if command in (178, 20, 183):
            return MissionItem(seq, 2, command, 0, draw(st.integers(0, 1)), draw(param),
                               draw(param), draw(param), draw(param),
                               draw(st.integers(-10**6, 10**6)), 0, draw(param))
        return MissionItem(seq, draw(st.sampled_from([0, 3, 10])), command, 0, 1, draw(param),
                           draw(param), draw(param), draw(p4) if command != 17 else 0.0,
                           draw(st.integers(-900_000_000, 900_000_000)),
                           draw(st.integers(-1_800_000_000, 1_800_000_000)),
                           draw(st.floats(-1000, 10000).map(lambda v: round(v, 6))))

    @st.composite
    def missions(draw: st.DrawFn) -> Mission:
        n = draw(st.integers(0, 8))
        items = [item(i, draw) for i in range(n)]
        if n and draw(st.booleans()):  # a DO_JUMP back to any item, shifted by each format
            items.append(MissionItem(n, 2, 177, param1=float(draw(st.integers(0, n - 1))),
                                     param2=float(draw(st.integers(-1, 5)))))
        items = tuple(items)
        home = HOME if draw(st.booleans()) else None
        return Mission(items, home, draw(st.sampled_from(list(Firmware))))

    return missions()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mission=_mission_strategy(nan=False))
def test_random_missions_round_trip(mission):
    back = parse_waypoints(format_waypoints(mission), firmware=mission.firmware)
    assert_missions_equal(mission, back, header=False)


_VALID = format_waypoints(sample_mission())


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_random_corruptions_raise_only_input_error(data):
    text = _VALID
    for _ in range(data.draw(st.integers(1, 4))):
        pos = data.draw(st.integers(0, len(text)))
        op = data.draw(st.sampled_from(["insert", "delete", "replace"]))
        junk = data.draw(st.text(st.sampled_from("0123456789.-+eE\t \n\r#,nNaAiI9x\x00é"),
                                 min_size=1, max_size=4))
        if op == "insert":
            text = text[:pos] + junk + text[pos:]
        elif op == "delete":
            text = text[:pos] + text[pos + len(junk):]
        else:
            text = text[:pos] + junk + text[pos + len(junk):]
    try:
        parse_waypoints(text)
    except InputError as err:
        assert "\n" not in str(err)
