"""``.parm`` (MAVProxy) and ``.param`` (Mission Planner) files: round trips of every field,
the writers' exact text, what the reader accepts and the line it blames."""

from __future__ import annotations

import struct

import pytest

from gcs_planner.errors import InputError
from gcs_planner.param_files import (
    FileParam,
    file_format,
    format_params,
    format_value,
    parse_params,
    parse_value,
    read_params,
    save_params,
)


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


# As the vehicle reports them: integers for integer types, float32 values for REAL32.
VALUES = {"ANGLE_MAX": 3000, "WPNAV_SPEED": f32(1000.0), "INS_GYROFFS_X": f32(2.3449767e-05),
          "BARO1_GND_PRESS": f32(101324.98), "LOG_BITMASK": 180222, "ATC_RAT_PIT_P": f32(0.135),
          "RC3_TRIM": -1, "TINY": f32(1.5e-12), "HUGE": f32(3.0e38), "ARMING_ACCTHRESH": f32(0.75),
          "NEG_F": f32(-12.625), "ZERO": f32(0.0)}


@pytest.mark.parametrize("suffix", [".parm", ".param"])
def test_round_trip_keeps_every_name_and_the_exact_float32_of_every_value(tmp_path, suffix):
    path = tmp_path / f"copter{suffix}"
    save_params(path, VALUES)
    back = read_params(path)
    assert [p.name for p in back] == sorted(VALUES)
    for p in back:
        assert f32(p.value) == f32(VALUES[p.name]), (p.name, p.value)
        if isinstance(VALUES[p.name], int):
            assert p.value == VALUES[p.name]  # exactly, whatever its size
    assert [p.line for p in back] == list(range(1, len(VALUES) + 1))


def test_mavproxy_text_is_its_own_format_and_exact_where_six_decimals_are_not():
    text = format_params(VALUES, "parm")
    lines = text.split("\n")
    assert text.endswith("\n") and "\r" not in text
    assert lines[0] == "ANGLE_MAX        3000.000000"  # "%-16.16s %f"
    assert "ARMING_ACCTHRESH 0.750000" in lines  # a 16-character name, then one space
    assert "BARO1_GND_PRESS  101324.976562" in lines  # %f of the float32, as MAVProxy prints
    assert "INS_GYROFFS_X    0.000023449767" in lines  # %f would give 0.000023: not exact
    assert "RC3_TRIM         -1.000000" in lines


def test_mission_planner_text_is_name_comma_value_with_crlf():
    text = format_params(VALUES, "param")
    assert text.startswith("ANGLE_MAX,3000\r\nARMING_ACCTHRESH,0.75\r\n")
    for line in ("BARO1_GND_PRESS,101324.98", "WPNAV_SPEED,1000", "ATC_RAT_PIT_P,0.135",
                 "INS_GYROFFS_X,0.000023449767", "ZERO,0", "NEG_F,-12.625"):
        assert line + "\r\n" in text


def test_files_from_both_tools_with_comments_bom_and_crlf_are_read():
    text = ("\ufeff#NOTE: 24/05/2025 Frame : QUAD\r\n"
            "ANGLE_MAX,3000\r\n"
            "\r\n"
            "WPNAV_SPEED      1000.000000   # trailing comment\r\n"
            "LOG_BITMASK\t0x2BFFE\r\n"
            "   RTL_ALT , 1500\r\n"
            "ATC_RAT_PIT_P 1.35e-1\r\n")
    got = parse_params(text, path="mixed.param")
    assert got == (FileParam("ANGLE_MAX", 3000, 2), FileParam("WPNAV_SPEED", 1000.0, 4),
                   FileParam("LOG_BITMASK", 180222, 5), FileParam("RTL_ALT", 1500, 6),
                   FileParam("ATC_RAT_PIT_P", 0.135, 7))


@pytest.mark.parametrize(("text", "line", "match"), [
    ("ANGLE_MAX 3000\nWPNAV_SPEED\n", 2, r"expected NAME VALUE or NAME,VALUE, got 'WPNAV_SPEED'"),
    ("ANGLE_MAX 3000 4\n", 1, "expected NAME VALUE"),
    ("# c\nANGLE_MAX,fast\n", 2, r"field 'ANGLE_MAX': not a number: 'fast'"),
    ("ANGLE_MAX,1_000\n", 1, "not a number: '1_000'"),
    ("ANGLE_MAX,nan\n", 1, "not a number: 'nan'"),
    ("ANGLE_MAX,1e999\n", 1, "not a finite number: '1e999'"),
    ("A_NAME_LONGER_THAN_16 1\n", 1, "not a parameter name"),
    ("ANGLE-MAX 1\n", 1, "not a parameter name"),
    ("ANGLE_MAX 1\nRTL_ALT 2\nANGLE_MAX 3\n", 3, r"ANGLE_MAX is given twice \(first on line 1\)"),
])
def test_a_bad_line_names_file_and_line(text, line, match):
    with pytest.raises(InputError, match=match) as err:
        parse_params(text, path="bad.parm")
    assert (err.value.path, err.value.line) == ("bad.parm", line)
    assert str(err.value).startswith(f"bad.parm:{line}: ")


def test_unreadable_files_are_named(tmp_path):
    with pytest.raises(InputError, match="missing.parm: cannot read"):
        read_params(tmp_path / "missing.parm")
    latin = tmp_path / "latin.param"
    latin.write_bytes(b"ANGLE_MAX,3000\r\nCAF\xc9,1\r\n")
    with pytest.raises(InputError, match=r"latin.param:2: not UTF-8 text"):
        read_params(latin)
    empty = tmp_path / "empty.parm"
    empty.write_text("# only a comment\n\n")
    with pytest.raises(InputError, match="empty.parm: no parameter lines"):
        read_params(empty)


def test_save_refuses_another_suffix_and_leaves_nothing(tmp_path):
    with pytest.raises(InputError, match=r"expected a .parm \(MAVProxy\) or .param"):
        save_params(tmp_path / "x.txt", VALUES)
    assert list(tmp_path.iterdir()) == []
    assert file_format(tmp_path / "X.PARM") == "parm" and file_format("a.param") == "param"


def test_save_replaces_an_existing_file_whole(tmp_path):
    path = tmp_path / "a.parm"
    path.write_text("OLD 1\n")
    save_params(path, {"ANGLE_MAX": 4500})
    assert path.read_text() == "ANGLE_MAX        4500.000000\n"
    assert [p.name for p in tmp_path.iterdir()] == ["a.parm"]  # no temporary left


@pytest.mark.parametrize(("text", "value"), [("3000", 3000), ("-7", -7), ("+5", 5),
                                             ("0x1F", 31), ("0.5", 0.5), (".5", 0.5),
                                             ("5.", 5.0), ("-1e-3", -0.001)])
def test_numbers_are_decimal_or_hex(text, value):
    got = parse_value(text)
    assert got == value and type(got) is type(value)


def test_shortest_text_is_that_of_the_float32_not_of_the_double():
    assert format_value(f32(0.1), "param") == "0.1"
    assert format_value(f32(0.1), "parm") == "0.100000"
    assert format_value(16777216, "param") == "16777216"
