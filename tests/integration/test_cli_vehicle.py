"""``status``, ``mode``, ``arm`` and ``disarm`` against our simulator; what each did is read
from the simulated vehicle itself, not from the command's own report."""

from __future__ import annotations

import json
import signal
import threading
import time
from pathlib import Path

import pytest
from processes import start_cli

from gcs_planner.cli import main
from gcs_planner.link import VehicleLink, fly_mission, for_vehicle, free_udp_port, upload_mission
from gcs_planner.link.sim import SimConfig, SimServer, SimVehicle
from gcs_planner.mission import Firmware, Home, Mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.terrain.default_tile import default_dem
from gcs_planner.testing import BOOTED
from gcs_planner.testing import FAST_PROFILES as FAST
from gcs_planner.testing import LOOPBACK_TIMEOUTS as QUICK
from gcs_planner.vehicles import CopterMode

DEM = default_dem()
DEM_PATH = Path(__file__).resolve().parents[2] / "terrain" / "default_N46W030.tif"
HOME = Home.from_deg(46.06, -29.94, DEM.height_at(46.06, -29.94))


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    code = main(["--quiet", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def grounded(sim_udp):
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT], home=HOME, terrain=DEM, **BOOTED)
    return vehicle, ["--connect", conn, "--timeout", "3"]


@pytest.mark.slow
def test_status_json_says_what_the_vehicle_is(grounded, capsys):
    vehicle, conn = grounded
    code, out, err = _run(["status", *conn, "--json"], capsys)
    state = json.loads(out)
    assert code == 0, err
    assert state["armed"] is False and state["mode"] == "STABILIZE"
    assert state["lat_deg"] == pytest.approx(46.06) and state["battery_pct"] == 100
    assert state["airframe"] == "copter" and state["gps_fix"] == 3
    assert {c["check"] for c in state["preflight"]} >= {"armed", "gps", "ekf", "battery"}


@pytest.mark.slow
def test_mode_is_verified_and_an_unknown_one_refused(grounded, capsys):
    vehicle, conn = grounded
    code, out, err = _run(["mode", "loiter", *conn], capsys)
    assert code == 0, err
    assert out.strip() == "mode: STABILIZE -> LOITER (verified by HEARTBEAT)"
    assert vehicle.mode == CopterMode.LOITER
    code, out, err = _run(["mode", "warp", *conn], capsys)
    assert code == 2 and out == ""
    assert "the vehicle has no mode 'warp'; its modes: STABILIZE, ACRO" in err
    assert vehicle.mode == CopterMode.LOITER


@pytest.mark.slow
def test_arm_and_disarm_on_the_ground(grounded, capsys):
    vehicle, conn = grounded
    assert _run(["mode", "guided", *conn], capsys)[0] == 0
    code, out, err = _run(["arm", *conn, "--dem", str(DEM_PATH)], capsys)
    assert code == 0, err
    assert out.strip() == "arming: disarmed -> armed (verified by HEARTBEAT)" and vehicle.armed
    code, out, err = _run(["disarm", *conn], capsys)
    assert code == 0, err
    assert out.strip() == "arming: armed -> disarmed (verified by HEARTBEAT)"
    assert not vehicle.armed


def _mission() -> Mission:
    """Takeoff to 120 m above home, then a long way west 150 m above it, and a landing."""
    items = [MissionItem(seq=0, frame=3, command=22, z=120.0)]
    for k, east in enumerate((-0.01, -0.03, -0.05), start=1):
        items.append(MissionItem(seq=k, frame=3, command=16, x=HOME.lat_e7,
                                 y=round((HOME.lon_deg + east) * 1e7), z=150.0))
    items.append(MissionItem(seq=len(items), frame=3, command=21, x=HOME.lat_e7,
                             y=round((HOME.lon_deg - 0.05) * 1e7), z=0.0))
    return Mission(tuple(items), HOME, Firmware.ARDUPILOT)


@pytest.mark.slow
def test_in_the_air_disarm_is_refused_and_mode_takes_it_over_from_another_port(capsys):
    """A flight from port A; port B (another ground station) sees it armed in the air,
    cannot disarm it without --force, and takes it over with ``mode loiter``."""
    a, b = free_udp_port(), free_udp_port()
    vehicle = SimVehicle(SimConfig(profile=FAST[Firmware.ARDUPILOT], home=HOME, terrain=DEM,
                                   speedup=5.0, position_s=0.05, **BOOTED))
    with SimServer(vehicle, [f"udpin:127.0.0.1:{a}", f"udpin:127.0.0.1:{b}"]), \
            VehicleLink.open(f"udpout:127.0.0.1:{a}") as link:
        link.wait_vehicle(3.0)
        mission = _mission()
        assert upload_mission(link, mission, timeouts=QUICK).verified
        flown: list[object] = []
        flight = threading.Thread(daemon=True, target=lambda: flown.append(_fly(link, mission)))
        flight.start()
        end = time.monotonic() + 30
        while not (vehicle.armed and vehicle.flying) and time.monotonic() < end:
            time.sleep(0.1)
        other = ["--connect", f"udpout:127.0.0.1:{b}", "--timeout", "3", "--gcs-sysid", "254"]
        code, out, _ = _run(["status", *other, "--json"], capsys)
        state = json.loads(out)
        assert code == 0 and state["armed"] is True and state["in_air"] is True
        assert 255 in state["other_gcs"]
        code, out, err = _run(["disarm", *other], capsys)
        assert code == 2 and "the vehicle is in the air" in err and "--force" in err
        assert vehicle.armed
        code, out, err = _run(["mode", "loiter", *other], capsys)
        assert code == 0, err
        assert vehicle.mode == CopterMode.LOITER and vehicle.armed
        flight.join(30)
    # the first ground station's flight saw its mission mode left and said so
    assert flown and "left its mission mode" in str(flown[0])


def _fly(link: VehicleLink, mission: Mission) -> object:
    try:
        return fly_mission(link, for_vehicle(mission, link.require_vehicle()), timeout_s=60.0,
                           terrain=DEM)
    except Exception as err:  # noqa: BLE001 - handed to the test thread
        return err


@pytest.mark.slow
def test_status_watch_prints_a_document_per_refresh_until_ctrl_c(tmp_path):
    port = free_udp_port()
    vehicle = SimVehicle(SimConfig(profile=FAST[Firmware.ARDUPILOT], home=HOME, **BOOTED))
    with SimServer(vehicle, f"udpin:127.0.0.1:{port}"):
        proc = start_cli("status", "--connect", f"udpout:127.0.0.1:{port}", "--watch", "0.5",
                         "--json", cwd=tmp_path, terminal=False)
        time.sleep(6.0)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    decoder, docs, at = json.JSONDecoder(), [], 0
    while at < len(out.strip()):
        doc, at = decoder.raw_decode(out, at)
        docs.append(doc)
        while at < len(out) and out[at].isspace():
            at += 1
    assert len(docs) >= 3
    assert all(d["command"] == "status" and d["armed"] is False for d in docs)
    assert len({d["time_utc"] for d in docs}) >= 2
