"""``gcs-planner upload/download/clear`` against the simulator, and their bad-input lines."""

from __future__ import annotations

import io

from link_fixtures import FAST, free_port, waypoints
from rich.console import Console

from gcs_planner.cli import main
from gcs_planner.cli.link import run_upload
from gcs_planner.mission import Firmware, save_mission


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    code = main(["--quiet", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_upload_download_clear_round_trip(sim_udp, tmp_path, capsys):
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT])
    path = tmp_path / "m.waypoints"
    save_mission(waypoints(5), path)
    code, out, err = _run(["upload", str(path), "--connect", conn, "--timeout", "3"], capsys)
    assert code == 0 and "uploaded 6 items to ARDUPILOT: verified" in out, err
    back = tmp_path / "back.plan"
    code, out, _ = _run(["download", "--connect", conn, "--out", str(back)], capsys)
    assert code == 0 and "downloaded 5 items" in out and back.exists()
    code, out, _ = _run(["clear", "--connect", conn], capsys)
    assert code == 0 and vehicle.mission == ()


def test_upload_failure_is_one_line_exit_1_and_says_what_the_vehicle_holds(
        sim_udp, tmp_path, capsys):
    _, _, conn = sim_udp(FAST[Firmware.ARDUPILOT], capacity=3)
    path = tmp_path / "m.waypoints"
    save_mission(waypoints(5), path)
    code, out, err = _run(["upload", str(path), "--connect", conn, "--timeout", "3"], capsys)
    assert code == 1 and out == ""
    assert "NO_SPACE" in err and "keeps its previous mission" in err
    assert len(err.strip().splitlines()) == 1


def test_bad_inputs_give_one_line_and_a_nonzero_exit(tmp_path, capsys):
    broken = tmp_path / "bad.waypoints"
    broken.write_text("QGC WPL 110\n0\t1\tx\n")
    port = free_port()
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
