"""End to end through the console script, as a user would: plan, check, sim, upload, download."""

import subprocess
import sys
from pathlib import Path

import pytest

from gcs_planner.link import free_udp_port
from gcs_planner.mission import Firmware, diff_items, load_mission, to_vehicle_items
from gcs_planner.terrain.default_tile import DEFAULT_TILE_PATH

REQUEST = """
[route]
start = { lat = 46.06, lon = -29.94, alt_m = 40 }
goal = { lat = 46.10, lon = -29.90, alt_m = 40 }
[planner]
iterations = 120
[mission]
firmware = "ardupilot"
"""


def cli(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", *args],
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def sim_process():
    """``gcs-planner sim`` in its own process on a free port; always terminated."""
    port = free_udp_port()
    process = subprocess.Popen([sys.executable, "-m", "gcs_planner", "sim", "--listen",
                                f"udpin:127.0.0.1:{port}"], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
    try:
        yield f"udpout:127.0.0.1:{port}"
    finally:
        process.terminate()
        process.wait(timeout=10)


@pytest.mark.slow
def test_plan_check_upload_download_round_trip(tmp_path: Path, sim_process: str):
    request = tmp_path / "route.toml"
    request.write_text(REQUEST)
    planned = tmp_path / "route.waypoints"
    run = cli("plan", str(request), "--out", str(planned))
    assert run.returncode == 0, run.stderr
    run = cli("check", str(planned), "--dem", str(DEFAULT_TILE_PATH), "--clearance", "30")
    assert run.returncode == 0, run.stdout + run.stderr
    assert "OK: every en-route leg clears the terrain" in run.stdout
    run = cli("upload", str(planned), "--connect", sim_process)
    assert run.returncode == 0, run.stderr
    assert "verified" in run.stdout
    back = tmp_path / "back.waypoints"
    run = cli("download", "--connect", sim_process, "--out", str(back))
    assert run.returncode == 0, run.stderr
    sent, got = load_mission(planned), load_mission(back)
    assert len(got.items) == len(sent.items)
    assert diff_items(to_vehicle_items(sent), to_vehicle_items(got), Firmware.ARDUPILOT) == []
    for a, b in zip(sent.items, got.items, strict=True):  # positions exact to 1e-7 degrees
        assert (a.command, a.x, a.y) == (b.command, b.x, b.y)


@pytest.mark.slow
def test_check_refuses_a_mission_that_cuts_into_the_ground(tmp_path: Path):
    planned = tmp_path / "route.waypoints"
    request = tmp_path / "route.toml"
    request.write_text(REQUEST)
    assert cli("plan", str(request), "--out", str(planned)).returncode == 0
    run = cli("check", str(planned), "--dem", str(DEFAULT_TILE_PATH), "--clearance", "500")
    assert run.returncode == 1 and "unsafe" in run.stderr
