"""``fly`` on our simulator refuses, before arming, a vehicle it should not fly: exit 2 and one
line naming the check and what was measured; the vehicle is never armed and gets no mission."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from gcs_planner.cli import main
from gcs_planner.mission import Firmware, Home
from gcs_planner.terrain.default_tile import default_dem
from gcs_planner.testing import FAST_PROFILES as FAST

ROOT = Path(__file__).resolve().parents[2]
START = (46.06, -29.94)  # missions/demo.toml's start; the default tile's ground is 1417 m


@pytest.fixture
def demo(tmp_path) -> Path:
    path = tmp_path / "demo.toml"
    shutil.copy(ROOT / "missions" / "demo.toml", path)
    return path


def _fly(demo: Path, conn: str, capsys, *extra: str) -> tuple[int, str, str]:
    code = main(["fly", str(demo), "--iterations", "60", "--connect", conn, "--timeout", "3",
                 "--ready-timeout", "4", *extra])
    out, err = capsys.readouterr()
    return code, out, err


def _last(err: str) -> str:
    return err.strip().splitlines()[-1]


def _untouched(vehicle) -> None:
    assert not vehicle.flying and vehicle.mission == ()


@pytest.mark.slow
def test_a_home_1364_m_below_the_dem_is_refused_before_arming(sim_udp, demo, capsys):
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT], home=Home.from_deg(*START, 53.0),
                               terrain=default_dem(), speedup=20)
    code, out, err = _fly(demo, conn, capsys)
    line = _last(err)
    assert code == 2 and out == "", err
    assert "pre-flight check 'home' failed" in line
    assert "home 53.0 m AMSL, our DEM 1417.0 m there (-1364.0 m)" in line
    _untouched(vehicle)


@pytest.mark.slow
def test_an_airframe_that_is_not_the_requests_is_refused(sim_udp, demo, capsys):
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT], home=Home.from_deg(*START, 1417.0),
                               terrain=default_dem(), mav_type=1)
    code, _, err = _fly(demo, conn, capsys)
    line = _last(err)
    assert code == 2 and "'airframe'" in line and "FIXED_WING (MAV_TYPE 1, plane)" in line
    assert "plans for a copter" in line
    _untouched(vehicle)


@pytest.mark.slow
def test_no_fix_is_refused_after_waiting_for_it(sim_udp, demo, capsys):
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT], home=Home.from_deg(*START, 1417.0),
                               terrain=default_dem(), gps_fix="2d")
    code, _, err = _fly(demo, conn, capsys)
    line = _last(err)
    assert code == 2 and "'gps' failed" in line and "2D fix (fix_type 2)" in line, err
    _untouched(vehicle)


@pytest.mark.slow
def test_a_low_battery_is_refused_naming_the_charge_and_the_floor(sim_udp, demo, capsys):
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT], home=Home.from_deg(*START, 1417.0),
                               terrain=default_dem(), battery_pct=25.0)
    code, _, err = _fly(demo, conn, capsys)
    line = _last(err)
    assert code == 2 and "'battery' failed: 25 %" in line and "at least 30 %" in line, err
    _untouched(vehicle)


@pytest.mark.slow
def test_an_unsafe_transit_is_named_and_only_flown_with_force(sim_udp, demo, capsys):
    north = (46.12, -29.94)  # 6.7 km north of the start, the mountains in between
    dem = default_dem()
    ground = float(dem.height_at(*north))
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT], home=Home.from_deg(*north, ground),
                               terrain=dem, speedup=50)
    code, _, err = _fly(demo, conn, capsys, "-q")
    line = _last(err)
    assert code == 2 and "'transit' failed" in line and "lowest clearance -" in line, err
    assert re.search(r"at 46\.\d{6}, -29\.\d{6}", line) and "to item 3" in line
    _untouched(vehicle)
    code, _, err = _fly(demo, conn, capsys, "--force", "--on-alarm", "loiter",
                        "--stall-timeout", "5")
    warned = [w for w in err.splitlines() if "--force: flying an unsafe transit" in w]
    assert warned and "lowest clearance -" in warned[0]
    assert code == 1  # flown, into the hill: the flight watch ends it
