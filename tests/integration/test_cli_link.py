"""``gcs-planner upload/download/clear/sim`` against the simulator: results, JSON, bad input."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest
from rich.console import Console

import gcs_planner.link.backup as backup_module
from gcs_planner.cli import main
from gcs_planner.cli.link import run_upload
from gcs_planner.link import free_udp_port
from gcs_planner.link.sim import SimVehicle
from gcs_planner.mission import Firmware, save_mission
from gcs_planner.testing import FAST_PROFILES as FAST
from gcs_planner.testing import sample_waypoints as waypoints


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    """Uploads write their default backup under out/ of the working directory."""
    monkeypatch.chdir(tmp_path)


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    code = main(["--quiet", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
def test_upload_download_clear_round_trip(sim_udp, tmp_path, capsys):
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT])
    path = tmp_path / "m.waypoints"
    save_mission(waypoints(5), path)
    code, out, err = _run(["upload", str(path), "--connect", conn, "--timeout", "3"], capsys)
    assert code == 0 and "uploaded 5 mission items (+ home row) to ARDUPILOT: verified" in out, err
    back = tmp_path / "back.plan"
    code, out, _ = _run(["download", "--connect", conn, "--out", str(back)], capsys)
    assert code == 0 and "downloaded 5 mission items (+ home row) to" in out and back.exists()
    code, out, _ = _run(["clear", "--connect", conn], capsys)
    assert code == 0 and vehicle.mission == ()


@pytest.mark.slow
def test_upload_failure_is_one_line_exit_1_and_says_what_the_vehicle_holds(
        sim_udp, tmp_path, capsys):
    _, _, conn = sim_udp(FAST[Firmware.ARDUPILOT], capacity=3)
    path = tmp_path / "m.waypoints"
    save_mission(waypoints(5), path)
    code, out, err = _run(["upload", str(path), "--connect", conn, "--timeout", "3"], capsys)
    assert code == 1 and out == ""
    assert "NO_SPACE" in err and "keeps its previous mission" in err
    assert len([line for line in err.splitlines() if line.startswith("error:")]) == 1


def test_bad_inputs_give_one_line_and_a_nonzero_exit(tmp_path, capsys):
    broken = tmp_path / "bad.waypoints"
    broken.write_text("QGC WPL 110\n0\t1\tx\n")
    port = free_udp_port()
    cases = [
        (["upload", str(broken), "--connect", f"udpout:127.0.0.1:{port}"], 2),
        (["clear", "--connect", "udpin:8.8.8.8:9"], 2),
        (["clear", "--connect", f"udpout:127.0.0.1:{port}", "--timeout", "0.3"], 1),
        (["download", "--connect", f"udpout:127.0.0.1:{port}", "--out", "x.csv"], 2),
    ]
    for argv, expected in cases:
        code, out, err = _run(argv, capsys)
        assert code == expected, (argv, err)
        assert len(err.strip().splitlines()) == 1 and err.startswith("error:"), err


@pytest.mark.slow
def test_upload_progress_bar_renders_on_the_ui_console(sim_udp, tmp_path):
    from gcs_planner.cli import build_parser
    from gcs_planner.cli.ui import Ui

    _, _, conn = sim_udp(FAST[Firmware.PX4])
    path = tmp_path / "m.plan"
    save_mission(waypoints(20, Firmware.PX4), path)
    err = io.StringIO()
    ui = Ui(out=Console(file=io.StringIO()), err=Console(file=err, force_terminal=True))
    args = build_parser().parse_args(["upload", str(path), "--connect", conn])
    assert run_upload(args, ui) == 0
    assert "Upload" in err.getvalue()


@pytest.mark.slow
def test_json_results_say_what_the_result_line_says(sim_udp, tmp_path, capsys):
    _, _, conn = sim_udp(FAST[Firmware.PX4])
    path = tmp_path / "m.plan"
    save_mission(waypoints(4, Firmware.PX4), path)
    link = ["--connect", conn, "--timeout", "3", "--json"]
    code, out, err = _run(["upload", str(path), *link], capsys)
    assert code == 0, err
    got = json.loads(out)
    times = {key: got.pop(key) for key in ("elapsed_s", "backup_s", "upload_s", "verify_s")}
    backup = got.pop("backup")
    checks = {c["check"]: c["verdict"] for c in got.pop("preflight")}
    assert checks["armed"] == "ok" and checks["gcs id"] == "ok"
    assert got == {"command": "upload", "file": str(path), "count": 4, "home_row": False,
                   "firmware": "PX4", "acked": True, "verified": True, "retries": 0,
                   "backup_count": 0}
    # the default folder (conftest points it into a temporary folder, never the checkout)
    default = backup_module.backup_folder()
    assert Path(backup).parent == default and Path(backup).name.startswith("backup-sys1-")
    assert Path(backup).exists()
    assert all(t > 0 for t in times.values())
    back = tmp_path / "back.waypoints"
    code, out, err = _run(["download", *link, "--out", str(back)], capsys)
    assert code == 0 and back.exists(), err
    assert json.loads(out) == {"command": "download", "file": str(back), "count": 4,
                               "home_row": False, "firmware": "PX4"}
    code, out, err = _run(["clear", *link], capsys)
    assert code == 0, err
    got = json.loads(out)
    assert {c["check"]: c["verdict"] for c in got.pop("preflight")}["armed"] == "ok"
    assert got == {"command": "clear", "cleared": True, "firmware": "PX4"}


@pytest.mark.parametrize("out, problem", [("nonexistent/dir/x.waypoints", "does not exist"),
                                          ("file.txt/x.plan", "is not a folder")])
def test_download_checks_the_output_folder_before_connecting(tmp_path, capsys, out, problem):
    (tmp_path / "file.txt").write_text("")
    target = tmp_path / out
    # nothing listens on the port: reaching the connection would fail with exit code 1
    argv = ["download", "--connect", f"udpout:127.0.0.1:{free_udp_port()}", "--timeout",
            "0.3", "--out", str(target)]
    code, stdout, err = _run(argv, capsys)
    assert code == 2 and stdout == "", err
    assert f"{target}: field 'out': folder" in err and problem in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv, expected", [
    (["clear", "--connect", "udpin:127.0.0.1:99999"], "'udpin:127.0.0.1:99999': expected"),
    (["clear", "--connect", "bogus"], "'bogus': expected udpin:HOST:PORT"),
    (["sim", "--listen", "udpin:127.0.0.1:99999"], "field 'listen'"),
])
def test_connection_that_cannot_open_is_one_line_exit_2(capsys, argv, expected):
    code, out, err = _run(argv, capsys)
    assert code == 2 and out == "", err
    assert expected in err and "pyserial" not in err
    assert len(err.strip().splitlines()) == 1 and err.startswith("error:")


def test_sim_exits_1_with_one_line_when_its_thread_dies(monkeypatch, capsys):
    def broken(self, now):
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(SimVehicle, "on_tick", broken)
    code, _, err = _run(["sim", "--listen", f"udpin:127.0.0.1:{free_udp_port()}"], capsys)
    assert code == 1
    lines = err.strip().splitlines()
    assert lines[-1] == "error: sim: the simulated vehicle stopped: ZeroDivisionError: boom"
    assert len([line for line in lines if line.startswith("error:")]) == 1


def test_upload_dem_that_does_not_exist_is_refused_before_connecting(tmp_path, capsys):
    path = tmp_path / "m.waypoints"
    save_mission(waypoints(2), path)
    port = free_udp_port()  # nothing listens: a connection attempt would wait for a heartbeat
    code = main(["upload", str(path), "--connect", f"udpout:127.0.0.1:{port}",
                 "--dem", str(tmp_path / "missing.tif")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "missing.tif" in err
