"""Fence and rally lists against our simulator over 127.0.0.1 UDP: upload verified by
read-back, download, clear, ArduPilot's acceptance rules, a broken upload, and the CLI."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gcs_planner.airspace.model import Circle, Keep, Polygon, Zone
from gcs_planner.errors import Interrupted
from gcs_planner.link import FaultConfig, TransferError
from gcs_planner.link.fence_ops import (
    clear_fence,
    clear_rally,
    download_fence,
    download_list,
    download_rally,
    upload_fence,
    upload_list,
    upload_rally,
)
from gcs_planner.mission import Firmware
from gcs_planner.mission.fence import FENCE, RALLY, RallyPoint, fence_items
from gcs_planner.mission.items import MissionItem
from gcs_planner.testing import FAST_PROFILES as FAST
from gcs_planner.testing import LOOPBACK_TIMEOUTS as QUICK

ROOT = Path(__file__).resolve().parents[2]

SITE = Zone("site", Keep.IN, Polygon(((46.050, -29.960), (46.050, -29.920),
                                      (46.075, -29.920), (46.075, -29.960))))
AIRFIELD = Zone("airfield", Keep.OUT, Circle(46.061, -29.941, 600.0))
TOWER = Zone("tower", Keep.OUT, Polygon(((46.066, -29.935), (46.067, -29.935),
                                         (46.0665, -29.933))))
OTHER = Zone("other", Keep.OUT, Circle(46.07, -29.95, 123.5))


def _same_zones(got: tuple[Zone, ...], sent: tuple[Zone, ...]) -> bool:
    """Equal shapes and sides (the vehicle keeps no names): degE7-exact vertices, radii."""
    def wire(zones: tuple[Zone, ...]) -> list[tuple[int, int, int, float]]:
        return [(i.command, i.x, i.y, i.param1) for i in fence_items(zones)]
    return wire(got) == wire(sent) and [z.keep for z in got] == [z.keep for z in sent]


@pytest.fixture
def ardupilot(sim_udp, gcs):
    vehicle, server, conn = sim_udp(FAST[Firmware.ARDUPILOT])
    return vehicle, server, gcs(conn), conn


def test_fence_round_trip_verifies_and_downloads_the_same_zones(ardupilot):
    vehicle, server, link, _ = ardupilot
    zones = (SITE, AIRFIELD, TOWER)
    with server.lock:
        mission_version = vehicle.server.version
    report = upload_fence(link, zones, timeouts=QUICK)
    assert report.verified and report.acked and report.count == 8 and report.backup == ()
    assert _same_zones(download_fence(link, timeouts=QUICK), zones)
    with server.lock:
        assert vehicle.server.fence.total == 4 + 1 + 3 + 2  # FENCE_TOTAL as ArduPilot sets it
        assert vehicle.server.version == mission_version  # the mission was not touched


def test_fence_reads_back_in_frame_0_whatever_frame_it_was_sent_in(ardupilot):
    _, _, link, _ = ardupilot
    relative = [MissionItem(i.seq, 3, i.command, param1=i.param1, x=i.x, y=i.y,
                            mission_type=FENCE) for i in fence_items((AIRFIELD,))]
    with pytest.raises(TransferError, match="read-back differs: item 0: frame 3 != 0"):
        upload_list(link, relative, FENCE, timeouts=QUICK, retries=0)


def test_rally_round_trip_rounds_altitudes_up_to_whole_metres(ardupilot):
    vehicle, server, link, _ = ardupilot
    points = (RallyPoint(46.0612345, -29.9401234, 80.0), RallyPoint(46.07, -29.93, 45.2))
    report = upload_rally(link, points, timeouts=QUICK)
    assert report.verified and report.count == 2
    got = download_rally(link, timeouts=QUICK)
    assert got == (points[0], RallyPoint(46.07, -29.93, 46.0))
    with server.lock:
        assert vehicle.server.rally.total == 2  # RALLY_TOTAL


def test_clear_empties_one_list_and_leaves_the_other(ardupilot):
    _, _, link, _ = ardupilot
    upload_fence(link, (AIRFIELD,), timeouts=QUICK)
    upload_rally(link, (RallyPoint(46.07, -29.93, 50.0),), timeouts=QUICK)
    clear_fence(link, timeouts=QUICK)
    assert download_fence(link, timeouts=QUICK) == ()
    assert len(download_rally(link, timeouts=QUICK)) == 1
    clear_rally(link, timeouts=QUICK)
    assert download_rally(link, timeouts=QUICK) == ()


def test_a_fence_the_vehicle_refuses_leaves_the_old_fence(ardupilot):
    _, _, link, _ = ardupilot
    upload_fence(link, (AIRFIELD,), timeouts=QUICK)
    # a polygon cut short: every item is accepted, write_fence's validation fails at the end
    short = fence_items((TOWER,))[:2]
    with pytest.raises(TransferError, match="ERROR.*the vehicle keeps its previous fence"):
        upload_list(link, short, FENCE, timeouts=QUICK)
    assert _same_zones(download_fence(link, timeouts=QUICK), (AIRFIELD,))


def test_a_rally_point_in_an_amsl_frame_is_refused_naming_the_frame(ardupilot):
    _, _, link, _ = ardupilot
    upload_rally(link, (RallyPoint(46.07, -29.93, 50.0),), timeouts=QUICK)
    with pytest.raises(TransferError, match="UNSUPPORTED_FRAME: field frame"):
        upload_rally(link, (RallyPoint(46.06, -29.94, 1500.0, relative=False),),
                     timeouts=QUICK, retries=0)
    # ArduPilot truncated to the new count (1) and then refused: the backup went back
    assert download_rally(link, timeouts=QUICK) == (RallyPoint(46.07, -29.93, 50.0),)


def test_more_fence_items_than_it_stores_is_no_space(ardupilot):
    _, _, link, _ = ardupilot
    many = Zone("many", Keep.OUT, Polygon(tuple((46.0 + 0.001 * i, -29.9 + (i % 2) * 1e-4)
                                               for i in range(71))))
    with pytest.raises(TransferError, match="NO_SPACE.*keeps its previous fence"):
        upload_fence(link, (many,), timeouts=QUICK)


def _sigint_at(done: int):
    def at(event) -> None:
        if event.stage == "upload" and event.done == done:
            os.kill(os.getpid(), signal.SIGINT)
    return at


@pytest.mark.slow
def test_an_interrupted_fence_upload_leaves_the_old_fence(sim_udp, gcs):
    vehicle, server, conn = sim_udp(FAST[Firmware.ARDUPILOT], faults=FaultConfig(delay_s=0.002))
    link = gcs(conn)
    upload_fence(link, (AIRFIELD,), timeouts=QUICK)
    big = Zone("big", Keep.IN, Polygon(tuple((46.0 + 0.01 * (i % 2), -29.9 + 0.001 * i)
                                             for i in range(40))))
    with pytest.raises(Interrupted, match="interrupted during upload: the upload was "
                                          "cancelled; the vehicle keeps its previous fence"):
        upload_fence(link, (big, OTHER), timeouts=QUICK, progress=_sigint_at(10))
    with server.lock:
        assert [i.command for i in vehicle.server.fence.items] == [5004]
    time.sleep(1.2)  # ArduPilot ignores the cancel: its own timeout (abort_s) ends the upload
    assert _same_zones(download_fence(link, timeouts=QUICK), (AIRFIELD,))


@pytest.mark.slow
def test_an_interrupted_rally_upload_is_restored_from_the_backup(sim_udp, gcs):
    vehicle, server, conn = sim_udp(FAST[Firmware.ARDUPILOT], faults=FaultConfig(delay_s=0.002))
    link = gcs(conn)
    old = tuple(RallyPoint(46.0 + 0.001 * i, -29.9, 40.0) for i in range(20))
    upload_rally(link, old, timeouts=QUICK)
    new = tuple(RallyPoint(46.1 + 0.001 * i, -29.8, 60.0) for i in range(30))
    with pytest.raises(Interrupted, match="the vehicle's previous rally list was restored"):
        upload_rally(link, new, timeouts=QUICK, progress=_sigint_at(10))
    assert download_rally(link, timeouts=QUICK) == old


def test_fence_and_rally_are_kept_apart_from_the_mission(ardupilot):
    _, _, link, _ = ardupilot
    upload_fence(link, (AIRFIELD,), timeouts=QUICK)
    assert len(download_list(link, FENCE, timeouts=QUICK)) == 1
    assert download_list(link, RALLY, timeouts=QUICK) == ()


# --- the CLI -------------------------------------------------------------------------------
def _cli(*argv: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "gcs_planner", "--quiet", *argv], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=60)


ZONES_TOML = """
[airspace]
margin_m = 25

[[zones]]
name = "airfield"
keep = "out"
circle = { lat = 46.061, lon = -29.941, radius_m = 600 }

[[zones]]
name = "tower"
keep = "out"
polygon = [[46.066, -29.935], [46.067, -29.935], [46.0665, -29.933]]
"""


def test_cli_fence_upload_download_clear(ardupilot, tmp_path):
    vehicle, server, _, conn = ardupilot
    (tmp_path / "zones.toml").write_text(ZONES_TOML)
    up = _cli("fence", "upload", "zones.toml", "--connect", conn, cwd=tmp_path)
    assert up.returncode == 0, up.stderr
    assert "uploaded fence of 2 zones (4 items)" in up.stdout and "verified" in up.stdout
    down = _cli("fence", "download", "--connect", conn, "--json", cwd=tmp_path)
    assert down.returncode == 0, down.stderr
    assert '"items": 4' in down.stdout and '"circle"' in down.stdout
    clear = _cli("fence", "clear", "--connect", conn, cwd=tmp_path)
    assert clear.returncode == 0, clear.stderr
    with server.lock:
        assert vehicle.server.fence.items == []


def test_cli_bad_fence_file_is_one_line_exit_2_and_nothing_sent(ardupilot, tmp_path):
    vehicle, server, link, conn = ardupilot
    upload_fence(link, (AIRFIELD,), timeouts=QUICK)
    (tmp_path / "bad.toml").write_text(ZONES_TOML.replace("radius_m = 600", "radius_m = -1"))
    done = _cli("fence", "upload", "bad.toml", "--connect", conn, cwd=tmp_path)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and "bad.toml" in done.stderr
    with server.lock:
        assert [i.command for i in vehicle.server.fence.items] == [5004]
    empty = tmp_path / "empty.toml"
    empty.write_text("[airspace]\nmargin_m = 5\n")
    done = _cli("fence", "upload", str(empty), "--connect", conn, cwd=tmp_path)
    assert done.returncode == 2 and "no zones" in done.stderr


def test_cli_failed_upload_exits_1_saying_what_the_vehicle_holds(ardupilot, tmp_path):
    _, _, _, conn = ardupilot
    circles = "".join(f'[[zones]]\nname = "c{i}"\nkeep = "out"\n'
                      f"circle = {{ lat = {46.0 + 0.01 * i}, lon = -29.9, radius_m = 50 }}\n"
                      for i in range(71))  # ArduCopter stores 70 fence items
    (tmp_path / "many.toml").write_text(circles)
    done = _cli("fence", "upload", "many.toml", "--connect", conn, cwd=tmp_path)
    assert done.returncode == 1, done.stderr
    assert "NO_SPACE" in done.stderr and "keeps its previous fence" in done.stderr


def test_cli_rally_upload_from_a_plan_and_download_to_a_plan(ardupilot, tmp_path):
    from gcs_planner.mission.fence_files import load_rally, save_rally

    vehicle, server, _, conn = ardupilot
    points = (RallyPoint(46.0612345, -29.9401234, 80.0), RallyPoint(46.07, -29.93, 45.0))
    save_rally(points, tmp_path / "rally.plan")
    up = _cli("rally", "upload", "rally.plan", "--connect", conn, cwd=tmp_path)
    assert up.returncode == 0, up.stderr
    assert "uploaded rally list of 2 rally points (2 items)" in up.stdout
    down = _cli("rally", "download", "--connect", conn, "--out", "back.plan", cwd=tmp_path)
    assert down.returncode == 0, down.stderr
    assert load_rally(tmp_path / "back.plan") == points
    bad = _cli("rally", "download", "--connect", conn, "--out", "back.csv", cwd=tmp_path)
    assert bad.returncode == 2 and "back.csv" in bad.stderr and not (tmp_path / "back.csv"
                                                                    ).exists()
    with server.lock:
        assert vehicle.server.rally.points[0] == (460_612_345, -299_401_234, 80)


def test_cli_fence_download_to_a_plan_reads_back_the_zones(ardupilot, tmp_path):
    from gcs_planner.mission.fence_files import load_fence

    _, _, link, conn = ardupilot
    upload_fence(link, (SITE, AIRFIELD), timeouts=QUICK)
    down = _cli("fence", "download", "--connect", conn, "--out", "fence.plan", cwd=tmp_path)
    assert down.returncode == 0, down.stderr
    assert _same_zones(load_fence(tmp_path / "fence.plan"), (SITE, AIRFIELD))
