"""Ctrl-C (SIGINT to a real ``gcs-planner`` process) exits 130 with one line saying what state
things are in; never a traceback, never a changed file."""

from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path

import pytest
from processes import signal_when, start_cli

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "missions" / "demo.toml"


def _start(*args: str, cwd: Path = ROOT) -> subprocess.Popen[str]:
    return start_cli(*args, cwd=cwd, terminal=True)


def _interrupt_when(proc: subprocess.Popen[str], marker: str, *, timeout_s: float = 60.0,
                    after_s: float = 0.3) -> tuple[int, str]:
    """SIGINT once ``marker`` appeared on stderr (plus ``after_s``); the exit code and
    stderr without its terminal escapes."""
    return signal_when(proc, marker, signal.SIGINT, after_s=after_s, timeout_s=timeout_s,
                       exit_s=30)


def _said(stderr: str) -> list[str]:
    """The lines a user reads after the progress bars: errors and warnings, no traceback."""
    assert "Traceback" not in stderr, stderr[-2000:]
    lines = [line.strip() for line in stderr.replace("\r", "\n").splitlines()]
    return [line for line in lines if line.startswith(("error:", "warning:"))]


@pytest.mark.slow
@pytest.mark.parametrize("marker, args", [
    ("Planning", ["plan", str(DEMO), "--iterations", "100000"]),
    ("Table 1", ["bench", "table1", "--runs", "50"]),
])
def test_ctrl_c_while_computing_exits_130_with_one_line(tmp_path, marker, args):
    out = tmp_path / "x.waypoints"
    out.write_text("old\n")
    extra = ["--out", str(out)] if args[0] == "plan" else ["--json", str(tmp_path / "t.json")]
    code, stderr = _interrupt_when(_start(*args, *extra), marker)
    assert code == 130
    errors = [line for line in _said(stderr) if line.startswith("error:")]
    assert errors == ["error: interrupted: no file was changed and nothing was sent"]
    assert out.read_text() == "old\n"
    assert not (tmp_path / "t.json").exists()


@pytest.mark.slow
def test_ctrl_c_while_flying_says_the_vehicle_is_still_armed_and_where(tmp_path, sim_udp):
    from gcs_planner.link.sim import ARDUPILOT
    from gcs_planner.mission import Home
    from gcs_planner.terrain.default_tile import default_dem

    fast = ARDUPILOT.with_timing(rerequest_s=0.02, abort_s=1.0)
    lat, lon = 46.06, -29.94
    home = Home.from_deg(lat, lon, round(default_dem().height_at(lat, lon), 2))
    vehicle, server, connection = sim_udp(fast, speedup=4.0, position_s=0.05, home=home,
                                          prearm_s=0.0)
    request = tmp_path / "demo.toml"  # its files go to tmp_path/out, not missions/out
    request.write_text(DEMO.read_text())
    proc = _start("fly", str(request), "--iterations", "150", "--connect", connection,
                  cwd=tmp_path)
    code, stderr = _interrupt_when(proc, "Flying", after_s=1.0)
    errors = [line for line in _said(stderr) if line.startswith("error:")]
    with server.lock:
        armed, flying = vehicle.armed, vehicle.flying
    assert code == 130 and armed and flying
    assert len(errors) == 1, stderr[-2000:]
    message = errors[0]
    assert message.startswith("error: interrupted while flying: the vehicle is ARMED and "
                              "flying its mission without us (last heard armed in AUTO")
    assert " m above our DEM" in message and "its mission stays uploaded" in message
    backups = Path(os.environ["XDG_STATE_HOME"]) / "gcs-planner" / "backups"  # conftest
    assert len(list(backups.glob("backup-sys1-*.waypoints"))) == 1


@pytest.mark.slow
def test_ctrl_c_while_a_fleet_flies_says_each_vehicles_state(tmp_path, sim_udp):
    from gcs_planner.fleet.request import load_fleet
    from gcs_planner.link.sim import ARDUPILOT
    from gcs_planner.mission import Home
    from gcs_planner.terrain.default_tile import default_dem

    fast = ARDUPILOT.with_timing(rerequest_s=0.02, abort_s=1.0)
    text = (ROOT / "missions" / "fleet.toml").read_text()
    for vehicle in load_fleet(ROOT / "missions" / "fleet.toml").vehicles:
        start = vehicle.request.start
        home = Home.from_deg(start.lat, start.lon,
                             round(default_dem().height_at(start.lat, start.lon), 2))
        _, _, url = sim_udp(fast, speedup=4.0, position_s=0.05, home=home, prearm_s=0.0)
        text = text.replace(vehicle.connection, url)
    request = tmp_path / "fleet.toml"
    request.write_text(text)
    proc = _start("fly", str(request), "--agents", "16", "--iterations", "60", "--workers",
                  "1", "--time-scale", "4", cwd=tmp_path)
    code, stderr = _interrupt_when(proc, "Flying", after_s=0.5)
    errors = [line for line in _said(stderr) if line.startswith("error:")]
    assert code == 130
    assert len(errors) == 1, stderr[-2000:]
    message = errors[0]
    assert message.startswith("error: interrupted while flying the fleet: ")
    assert "is flying its mission without us" in message
    for name in ("alpha", "bravo", "charlie"):
        assert name in message
