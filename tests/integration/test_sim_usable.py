"""``gcs-planner sim`` is a usable vehicle: it boots where it is told (on the DEM's ground),
keeps ArduPilot's home semantics over a real link, and refuses a port already in use."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gcs_planner.cli import main
from gcs_planner.link import VehicleLink, download_items, free_udp_port, upload_items
from gcs_planner.link.sim import SimServer, SimVehicle
from gcs_planner.mission.items import MissionItem
from gcs_planner.request import load_request
from gcs_planner.terrain.default_tile import DEFAULT_TILE_PATH, default_dem

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "missions" / "demo.toml"
CMD_REQUEST_MESSAGE, CMD_SET_MODE, CMD_ARM = 512, 176, 400
GUIDED = 4


def _demo_start() -> tuple[float, float]:
    start = load_request(DEMO).start
    return start.lat, start.lon


def _requested(link: VehicleLink, kind: str, msg_id: int, timeout_s: float = 5.0):
    """MAV_CMD_REQUEST_MESSAGE ``msg_id`` until the vehicle sends one ``kind``."""
    end = time.monotonic() + timeout_s
    with link.subscribe(kind) as inbox:
        while time.monotonic() < end:
            assert link.command(CMD_REQUEST_MESSAGE, msg_id) == 0
            msg = link.next_message(inbox, 0.3)
            if msg is not None:
                return msg
    raise AssertionError(f"no {kind} within {timeout_s} s")


def _start_sim(*args: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "gcs_planner", "sim", *args],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def _stop(proc: subprocess.Popen[bytes]) -> tuple[bytes, bytes]:
    if proc.poll() is None:
        proc.kill()
    return proc.communicate(timeout=10)


@pytest.mark.slow
def test_sim_boots_at_the_home_given_on_the_dem_ground_and_serves_seq_0_as_its_home():
    lat, lon = _demo_start()
    ground = default_dem().height_at(lat, lon)
    assert 1000.0 < ground < 2000.0  # the demo starts on a mountain, not at sea level
    port = free_udp_port()
    proc = _start_sim("--listen", f"udpin:127.0.0.1:{port}", "--home", f"{lat},{lon}",
                      "--dem", str(DEFAULT_TILE_PATH))
    try:
        with VehicleLink.open(f"udpout:127.0.0.1:{port}") as link:
            link.wait_vehicle(10.0)
            pos = _requested(link, "GLOBAL_POSITION_INT", 33)
            assert (pos.lat, pos.lon) == (round(lat * 1e7), round(lon * 1e7))
            assert pos.alt == round(ground * 1000) and pos.relative_alt == 0
            home = _requested(link, "HOME_POSITION", 242)  # once it has a position
            assert (home.latitude, home.longitude) == (pos.lat, pos.lon)
            assert home.altitude == round(ground * 1000)
            # a mission whose home row says 0 m somewhere else: the vehicle keeps its own
            elsewhere = MissionItem(seq=0, frame=0, command=16, x=461_000_000,
                                    y=-299_000_000, z=0.0)
            items = (elsewhere, MissionItem(seq=1, frame=3, command=22, z=40.0),
                     MissionItem(seq=2, frame=3, command=16, x=pos.lat + 9000, y=pos.lon,
                                 z=40.0))
            assert upload_items(link, items).acked
            got = download_items(link)
            assert (got[0].x, got[0].y) == (home.latitude, home.longitude)
            assert got[0].z == pytest.approx(ground, abs=0.006)  # whole centimetres
            assert len(got) == 3 and got[2].x == pos.lat + 9000  # the rest as uploaded
            assert link.command(CMD_SET_MODE, 1, GUIDED) == 0
            assert link.command(CMD_ARM, 1) == 0
            after = download_items(link)[0]  # home set again where it armed: the same spot
            assert (after.x, after.y) == (home.latitude, home.longitude)
    finally:
        out, err = _stop(proc)
    assert f"at {lat:.7f},{lon:.7f}, {ground:.2f} m AMSL" in err.decode()


@pytest.mark.slow
def test_sim_without_home_says_where_the_vehicle_is():
    port = free_udp_port()
    proc = _start_sim("--listen", f"udpin:127.0.0.1:{port}")
    try:
        with VehicleLink.open(f"udpout:127.0.0.1:{port}") as link:
            link.wait_vehicle(10.0)
    finally:
        _, err = _stop(proc)
    assert f"udpin:127.0.0.1:{port} at 46.1250000,-29.8750000, 0.00 m AMSL" in err.decode()


@pytest.mark.parametrize("home, expected", [
    ("91,0", "latitude 91 is outside -90..90"),
    ("46.1,-181", "longitude -181 is outside -180..180"),
    ("46.1", "expected LAT,LON or LAT,LON,ALT, got '46.1'"),
    ("46.1,-29.9,1,2", "expected LAT,LON or LAT,LON,ALT"),
    ("46.1,x", "longitude is not a number: 'x'"),
    ("46.1,-29.9,inf", "altitude must be finite"),
    ("46.1,-29.9,1e6", "altitude 1e+06 m is outside -1000..10000"),
])
def test_bad_home_is_one_line_naming_the_field_exit_2(capsys, home, expected):
    code = main(["sim", "--listen", f"udpin:127.0.0.1:{free_udp_port()}", "--home", home])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.startswith("error: field 'home': ") and expected in err, err
    assert len(err.strip().splitlines()) == 1


def test_home_outside_the_dem_is_refused_naming_the_field(capsys):
    code = main(["sim", "--listen", f"udpin:127.0.0.1:{free_udp_port()}", "--home", "10,10",
                 "--dem", str(DEFAULT_TILE_PATH)])
    _, err = capsys.readouterr()
    assert code == 2 and err.startswith("error: field 'home': the terrain has no ground "
                                        "height at home 10.0000000,10.0000000")
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("scheme", ["udpin", "udp", "tcpin"])
def test_second_sim_on_a_port_in_use_is_refused_exit_2(scheme):
    port = free_udp_port()
    listen = f"{scheme}:127.0.0.1:{port}"
    with SimServer(SimVehicle(), listen):
        proc = _start_sim("--listen", listen)
        try:
            out, err = proc.communicate(timeout=10)  # before: it started, sharing the port
        finally:
            _stop(proc)
    assert proc.returncode == 2 and out == b""
    assert err.decode().strip() == f"error: field 'listen': {listen}: port {port} already in use"


def test_the_port_is_free_again_once_the_first_sim_stops(capsys):
    listen = f"udpin:127.0.0.1:{free_udp_port()}"
    with SimServer(SimVehicle(), listen):
        pass
    with SimServer(SimVehicle(), listen) as server:  # no false "in use" after a clean stop
        assert server.vehicle is not None


@pytest.mark.slow
def test_fly_the_demo_against_a_sim_process_homed_at_its_start(tmp_path, capsys, monkeypatch):
    """The issue's case: ``fly missions/demo.toml`` against ``gcs-planner sim`` ran 15 min and
    timed out; homed at the start it lands at the goal, and away from it is refused."""
    monkeypatch.chdir(tmp_path)
    demo = tmp_path / "demo.toml"  # its files go to tmp_path/out, not missions/out
    demo.write_text(DEMO.read_text())
    lat, lon = _demo_start()
    port = free_udp_port()
    proc = _start_sim("--listen", f"udpin:127.0.0.1:{port}", "--home", f"{lat},{lon}",
                      "--dem", str(DEFAULT_TILE_PATH), "--speedup", "100")
    try:
        code = main(["--quiet", "fly", str(demo), "--iterations", "150", "--connect",
                     f"udpout:127.0.0.1:{port}", "--json"])
        out = capsys.readouterr().out
    finally:
        _stop(proc)
    flight = json.loads(out)["flight"]
    assert code == 0 and flight["landed"] and flight["min_agl_m"] >= 30.0
    port = free_udp_port()
    proc = _start_sim("--listen", f"udpin:127.0.0.1:{port}")  # the default home, 9 km away
    try:
        started = time.monotonic()
        code = main(["--quiet", "fly", str(demo), "--iterations", "150", "--connect",
                     f"udpout:127.0.0.1:{port}"])
        err = capsys.readouterr().err
    finally:
        _stop(proc)
    # refused before anything was sent: the pre-flight check names the home it measured
    assert code == 2 and "pre-flight check 'home' failed" in err and "nothing was sent" in err
    assert time.monotonic() - started < 60
