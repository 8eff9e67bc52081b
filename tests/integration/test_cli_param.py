"""``gcs-planner param get/set/show/save/load``: against our simulator on 127.0.0.1 (both
firmware profiles), bad input refused before connecting, and real ArduCopter SITL (one boot
for the module)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from gcs_planner.cli import main
from gcs_planner.link import free_udp_port
from gcs_planner.mission import Firmware
from gcs_planner.param_files import NOT_LOADED, read_params
from gcs_planner.testing import BOOTED
from gcs_planner.testing import FAST_PROFILES as FAST

if TYPE_CHECKING:
    from gcs_planner.testing import Sitl


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    try:
        code = main(["--quiet", *argv])
    except SystemExit as exit_:  # argparse refused an argument (one line, exit 2)
        code = int(exit_.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def _one_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


@pytest.fixture
def copter_sim(sim_udp):
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT], **BOOTED)
    return vehicle, ["--connect", conn, "--timeout", "3"]


@pytest.mark.slow
def test_get_set_and_show_on_the_ardupilot_profile(copter_sim, capsys):
    vehicle, conn = copter_sim
    code, out, _ = _run(["param", "get", "angle_max", *conn], capsys)
    assert (code, out) == (0, "ANGLE_MAX = 3000 (INT16)\n")
    code, out, _ = _run(["param", "set", "ANGLE_MAX", "4500", *conn], capsys)
    assert (code, out) == (0, "ANGLE_MAX: 3000 -> 4500 (verified)\n")
    assert vehicle.params["ANGLE_MAX"] == 4500
    code, out, _ = _run(["param", "show", "wpnav_speed*", *conn, "--json"], capsys)
    shown = json.loads(out)
    assert code == 0 and shown["count"] == len(vehicle.params.params)
    assert [(p["name"], p["value"], p["type"]) for p in shown["params"]] == [
        ("WPNAV_SPEED", 1000.0, "REAL32"), ("WPNAV_SPEED_DN", 150.0, "REAL32"),
        ("WPNAV_SPEED_UP", 250.0, "REAL32")]
    code, out, _ = _run(["param", "show", "ANGLE_*", *conn], capsys)
    assert code == 0 and "ANGLE_MAX" in out and "4500" in out and "1 of" in out


@pytest.mark.slow
def test_px4_integers_travel_bytewise_end_to_end(sim_udp, capsys):
    vehicle, _, url = sim_udp(FAST[Firmware.PX4], **BOOTED)
    conn = ["--connect", url, "--timeout", "3"]
    code, out, _ = _run(["param", "set", "SYS_AUTOSTART", "4002", *conn, "--json"], capsys)
    done = json.loads(out)
    assert code == 0 and (done["old"], done["value"], done["type"]) == (4001, 4002, "INT32")
    assert vehicle.params["SYS_AUTOSTART"] == 4002  # not the float 4002.0's bit pattern
    code, out, _ = _run(["param", "set", "MPC_XY_CRUISE", "7.25", *conn], capsys)
    assert (code, out) == (0, "MPC_XY_CRUISE: 5 -> 7.25 (verified)\n")


@pytest.mark.slow
def test_values_the_parameter_cannot_hold_exit_2_and_nothing_is_set(copter_sim, capsys):
    vehicle, conn = copter_sim
    for value, says in (("4500.5", "cannot take the fraction 4500.5"),
                        ("40000", "INT16 takes -32768..32767, got 40000")):
        code, out, err = _run(["param", "set", "ANGLE_MAX", value, *conn], capsys)
        assert code == 2 and out == "" and says in _one_error(err)
    assert vehicle.params["ANGLE_MAX"] == 3000


@pytest.mark.slow
def test_a_name_the_vehicle_lacks_is_bad_input_and_a_silent_vehicle_a_failure(
        copter_sim, sim_udp, capsys):
    _, conn = copter_sim
    code, _, err = _run(["param", "get", "NO_SUCH", *conn], capsys)
    assert code == 2 and "no answer for NO_SUCH after 3 tries while the vehicle answers " \
                         "other parameter requests" in _one_error(err)
    _, _, generic = sim_udp(FAST[Firmware.GENERIC], **BOOTED)  # it has no parameters
    code, _, err = _run(["param", "get", "ANGLE_MAX", "--connect", generic, "--tries", "1"],
                        capsys)
    assert code == 1 and "the vehicle does not answer parameter requests" in _one_error(err)


@pytest.mark.slow
def test_save_then_load_sets_only_what_the_file_changes(copter_sim, tmp_path, capsys):
    vehicle, conn = copter_sim
    for name in ("all.parm", "all.param"):
        code, out, _ = _run(["param", "save", str(tmp_path / name), *conn], capsys)
        assert code == 0 and out.startswith(f"saved {len(vehicle.params.params)} parameters")
        saved = {p.name: p.value for p in read_params(tmp_path / name)}
        assert saved == pytest.approx(vehicle.params.values)
    text = (tmp_path / "all.param").read_bytes().decode()
    edited = tmp_path / "edited.param"
    edited.write_text(text.replace("RTL_ALT,1500\r\n", "RTL_ALT,2500\r\n")
                      .replace("WPNAV_SPEED,1000\r\n", "# faster\r\nWPNAV_SPEED,1250.5\r\n"),
                      newline="")
    code, out, _ = _run(["param", "load", str(edited), *conn], capsys)
    lines = out.splitlines()
    assert code == 0 and lines[:2] == ["RTL_ALT: 1500 -> 2500 (verified)",
                                       "WPNAV_SPEED: 1000 -> 1250.5 (verified)"]
    skipped = sorted(NOT_LOADED & set(saved))  # counters the vehicle keeps (MAVProxy's list)
    assert skipped == ["FENCE_TOTAL", "FORMAT_VERSION", "MIS_TOTAL"]
    assert lines[2].endswith(f"2 changed, {len(saved) - 2 - len(skipped)} unchanged, "
                             f"{len(skipped)} skipped ({', '.join(skipped)}: never loaded "
                             "from a file)")
    assert (vehicle.params["RTL_ALT"], vehicle.params["WPNAV_SPEED"]) == (2500, 1250.5)
    code, out, _ = _run(["param", "load", str(edited), *conn, "--json"], capsys)
    assert code == 0 and json.loads(out)["changed"] == []


@pytest.mark.slow
def test_load_refuses_names_the_vehicle_lacks_before_setting_anything(copter_sim, tmp_path,
                                                                      capsys):
    vehicle, conn = copter_sim
    path = tmp_path / "other.parm"
    path.write_text("ANGLE_MAX 4000\nQ_ENABLE 1\nARSPD_TYPE 2\n")
    code, out, err = _run(["param", "load", str(path), *conn], capsys)
    assert code == 2 and out == ""
    assert _one_error(err).endswith("other.parm:2: the vehicle has no parameters Q_ENABLE, "
                                    "ARSPD_TYPE; nothing was set")
    assert vehicle.params["ANGLE_MAX"] == 3000


@pytest.mark.slow
def test_an_armed_vehicle_keeps_its_parameters_unless_forced(copter_sim, tmp_path, capsys):
    vehicle, conn = copter_sim
    vehicle.armed = True  # the next HEARTBEAT says SAFETY_ARMED
    path = tmp_path / "a.parm"
    path.write_text("ANGLE_MAX 4000\n")
    for argv in (["param", "set", "ANGLE_MAX", "4000", *conn], ["param", "load", str(path),
                                                                *conn]):
        code, _, err = _run(argv, capsys)
        assert code == 2 and "pre-flight check 'armed' failed" in _one_error(err)
    assert vehicle.params["ANGLE_MAX"] == 3000
    code, out, _ = _run(["param", "set", "ANGLE_MAX", "4000", *conn, "--force"], capsys)
    assert code == 0 and vehicle.params["ANGLE_MAX"] == 4000


@pytest.fixture
def nowhere() -> list[str]:
    """A connection nobody answers: a command that reached it would fail with exit 1."""
    return ["--connect", f"udpout:127.0.0.1:{free_udp_port()}", "--timeout", "0.5"]


def test_bad_input_exits_2_before_connecting(nowhere, tmp_path, capsys):
    (tmp_path / "folder.parm").mkdir()
    (tmp_path / "file").write_text("x")
    bad = tmp_path / "bad.param"
    bad.write_text("ANGLE_MAX,3000\r\nWPNAV_SPEED,fast\r\n")
    cases = [
        (["param", "set", "ANGLE_MAX", "nan"], "not a number: 'nan'"),
        (["param", "set", "ANGLE_MAX", "1e999"], "not a finite number"),
        (["param", "get", "NOT-A-NAME"], "not a parameter name"),
        (["param", "save", str(tmp_path / "x.txt")], "expected a .parm (MAVProxy) or .param"),
        (["param", "save", str(tmp_path / "missing" / "x.parm")], "does not exist"),
        (["param", "save", str(tmp_path / "file" / "x.parm")], "is not a folder"),
        (["param", "save", str(tmp_path / "folder.parm")], "is a folder"),
        (["param", "load", str(bad)], "bad.param:2: field 'WPNAV_SPEED': not a number"),
        (["param", "load", str(tmp_path / "none.parm")], "cannot read"),
    ]
    before = sorted(p.name for p in tmp_path.iterdir())
    for argv, says in cases:
        code, out, err = _run([*argv, *nowhere], capsys)
        assert (code, out) == (2, ""), (argv, err)
        assert says in err and len(err.strip().splitlines()) == 1, (argv, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


# -- real ArduCopter SITL -------------------------------------------------------------------

@pytest.fixture(scope="module")
def copter(sitl_dir) -> Iterator[Sitl]:
    """One ArduCopter SITL for every test below (each SERIAL0 client in turn)."""
    from gcs_planner.testing import arducopter

    with arducopter(sitl_dir=sitl_dir) as running:
        yield running


@pytest.mark.sitl
def test_sitl_get_set_show_through_the_cli(copter, capsys):
    conn = ["--connect", copter.connection]
    code, out, err = _run(["param", "get", "ANGLE_MAX", *conn], capsys)
    assert (code, out) == (0, "ANGLE_MAX = 3000 (INT16)\n"), err
    code, out, _ = _run(["param", "set", "ANGLE_MAX", "4500", *conn], capsys)
    assert (code, out) == (0, "ANGLE_MAX: 3000 -> 4500 (verified)\n")
    code, out, _ = _run(["param", "set", "WPNAV_SPEED", "1234.5", *conn, "--json"], capsys)
    assert code == 0 and json.loads(out)["value"] == 1234.5
    code, out, _ = _run(["param", "show", "*", *conn, "--json"], capsys)
    shown = json.loads(out)
    by_name = {p["name"]: p for p in shown["params"]}
    assert code == 0 and shown["count"] == len(shown["params"]) > 1000  # 1354 in May 2025
    assert sorted(p["index"] for p in shown["params"]) == list(range(shown["count"]))
    assert (by_name["ANGLE_MAX"]["value"], by_name["WPNAV_SPEED"]["value"]) == (4500, 1234.5)
    assert by_name["FRAME_CLASS"]["type"] == "INT8" and by_name["LOG_BITMASK"]["type"] == "INT32"
    code, _, err = _run(["param", "set", "FRAME_CLASS", "2.5", *conn], capsys)
    assert code == 2 and "INT8" in _one_error(err)
    code, _, err = _run(["param", "get", "NO_SUCH_PARAM", *conn], capsys)
    assert code == 2 and "the vehicle has no such parameter" in _one_error(err)


@pytest.mark.sitl
def test_sitl_save_and_load_through_the_cli(copter, tmp_path: Path, capsys):
    conn = ["--connect", copter.connection]
    code, out, _ = _run(["param", "save", str(tmp_path / "copter.parm"), *conn], capsys)
    saved = read_params(tmp_path / "copter.parm")
    assert code == 0 and out.startswith(f"saved {len(saved)} parameters") and len(saved) > 1000
    first = {p.name: p.value for p in saved}
    path = tmp_path / "tune.param"
    path.write_text(f"RTL_ALT,{int(first['RTL_ALT']) + 500}\r\nANGLE_MAX,"
                    f"{int(first['ANGLE_MAX'])}\r\nFORMAT_VERSION,5\r\n", newline="")
    code, out, err = _run(["param", "load", str(path), *conn], capsys)
    assert code == 0, err
    assert out.splitlines() == [
        f"RTL_ALT: {int(first['RTL_ALT'])} -> {int(first['RTL_ALT']) + 500} (verified)",
        f"loaded {path}: 1 changed, 1 unchanged, 1 skipped (FORMAT_VERSION: never loaded "
        "from a file)"]
    code, out, _ = _run(["param", "get", "FORMAT_VERSION", *conn], capsys)
    assert out == "FORMAT_VERSION = 120 (INT16)\n"  # never touched
