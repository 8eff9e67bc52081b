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
from gcs_planner.link.mav import mavlink
from gcs_planner.link.param_ops import get_param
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


def test_fence_total_and_rally_total_follow_the_lists_as_arducopter_sets_them(ardupilot):
    _, _, link, _ = ardupilot
    assert get_param(link, "FENCE_TOTAL").value == 0
    upload_fence(link, (SITE, AIRFIELD, TOWER), timeouts=QUICK)
    total = get_param(link, "FENCE_TOTAL")
    assert total.value == 4 + 1 + 3 + 2 and total.param_type == mavlink.MAV_PARAM_TYPE_INT8
    upload_fence(link, (AIRFIELD, OTHER), timeouts=QUICK)  # 2 circles: below 3, so 0
    assert get_param(link, "FENCE_TOTAL").value == 0
    upload_rally(link, (RallyPoint(46.07, -29.93, 50.0), RallyPoint(46.06, -29.93, 50.0)),
                 timeouts=QUICK)
    assert get_param(link, "RALLY_TOTAL").value == 2
    clear_rally(link, timeouts=QUICK)
    assert get_param(link, "RALLY_TOTAL").value == 0


def _ring(n: int) -> Zone:
    """A keep-in polygon of ``n`` vertices around the simulator's home."""
    import math

    turn = [2 * math.pi * k / n for k in range(n)]
    return Zone("ring", Keep.IN, Polygon(tuple((46.06 + 0.01 * math.cos(a),
                                                -29.94 + 0.01 * math.sin(a)) for a in turn)))


def test_a_simulated_plane_stores_arduplanes_672_fence_bytes_and_50_rally_points(sim_udp, gcs):
    _, _, conn = sim_udp(FAST[Firmware.ARDUPILOT], mav_type=mavlink.MAV_TYPE_FIXED_WING)
    plane = gcs(conn)
    assert upload_fence(plane, (_ring(80),), timeouts=QUICK).verified  # 4 + 2 + 8 * 80 bytes
    with pytest.raises(TransferError, match="NO_SPACE.*keeps its previous fence"):
        upload_fence(plane, (_ring(85),), timeouts=QUICK)  # 84 items at most
    points = tuple(RallyPoint(46.0 + 0.001 * i, -29.9, 40.0) for i in range(51))
    with pytest.raises(TransferError, match="NO_SPACE.*keeps its previous rally list"):
        upload_rally(plane, points, timeouts=QUICK)
    assert upload_rally(plane, points[:50], timeouts=QUICK).verified


def test_a_simulated_copter_has_arducopters_smaller_fence(ardupilot):
    _, _, copter, _ = ardupilot
    with pytest.raises(TransferError, match="NO_SPACE"):
        upload_fence(copter, (_ring(80),), timeouts=QUICK)  # 70 items at most
    assert upload_rally(copter, tuple(RallyPoint(46.0 + 0.001 * i, -29.9, 40.0)
                                      for i in range(46)), timeouts=QUICK).verified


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


# --- fly --fence ---------------------------------------------------------------------------
FENCED_ROUTE = """
[route]
start = { lat = 46.06, lon = -29.94, alt_m = 40 }
goal = { lat = 46.10, lon = -29.90, alt_m = 40 }
[planner]
iterations = 120
[airspace]
margin_m = 25
[[zones]]
name = "site"
keep = "in"
polygon = [[46.05, -29.95], [46.05, -29.89], [46.11, -29.89], [46.11, -29.95]]
[[zones]]
name = "airfield"
keep = "out"
circle = { lat = 46.085, lon = -29.935, radius_m = 400 }
"""
FENCED_ZONES = (
    Zone("site", Keep.IN, Polygon(((46.05, -29.95), (46.05, -29.89), (46.11, -29.89),
                                   (46.11, -29.95)))),
    Zone("airfield", Keep.OUT, Circle(46.085, -29.935, 400.0)))


def _fenced(tmp_path: Path, text: str = FENCED_ROUTE) -> Path:
    path = tmp_path / "fenced.toml"
    path.write_text(text)
    return path


def _sim_at_the_start(sim_udp):
    """An ArduCopter-profile simulator at the route's start on the default tile; it notes
    FENCE_ENABLE and its fence when it arms."""
    from gcs_planner.link.sim import ARDUPILOT
    from gcs_planner.mission import Home
    from gcs_planner.terrain.default_tile import default_dem

    home = Home.from_deg(46.06, -29.94, round(default_dem().height_at(46.06, -29.94), 2))
    vehicle, server, conn = sim_udp(ARDUPILOT.with_timing(rerequest_s=0.02, abort_s=1.0),
                                    speedup=400.0, position_s=0.05, home=home,
                                    terrain=default_dem())
    at_arming: list[tuple[float, list[int]]] = []
    arm = vehicle._arm

    def noting(now: float):
        at_arming.append((vehicle.params["FENCE_ENABLE"],
                          [i.command for i in vehicle.server.fence.items]))
        return arm(now)

    vehicle._arm = noting
    return vehicle, server, conn, at_arming


def _fly(path: Path, conn: str, *extra: str) -> int:
    from gcs_planner.cli import main as cli_main

    return cli_main(["--quiet", "fly", str(path), "--connect", conn, "--fence", *extra])


@pytest.mark.slow
def test_fly_fence_uploads_the_zones_and_enables_the_fence_before_arming(
        tmp_path, capsys, sim_udp):
    import json

    vehicle, server, conn, at_arming = _sim_at_the_start(sim_udp)
    with server.lock:
        vehicle.params.values["FENCE_TYPE"] = 4.0  # the operator's choice: zones only
    code = _fly(_fenced(tmp_path), conn, "--json")
    captured = capsys.readouterr()
    assert code == 0, captured.err
    result = json.loads(captured.out)
    fence = result["fence"]
    assert fence["verified"] and fence["items"] == 5 and fence["list"] == "fence"
    assert (fence["enable_param"], fence["enabled_before"], fence["enabled"]) == (
        "FENCE_ENABLE", 0, 1)
    assert fence["types"] == 4 and fence["also"] == []
    assert [z["keep"] for z in fence["zones"]] == ["in", "out"]
    assert result["flight"]["landed"]
    wire = [i.command for i in fence_items(FENCED_ZONES)]
    assert at_arming and at_arming[0] == (1.0, wire)  # enforced before it armed
    with server.lock:
        assert vehicle.params["FENCE_TYPE"] == 4 and vehicle.params["FENCE_TOTAL"] == 4 + 1 + 2


@pytest.mark.slow
def test_fly_fence_says_what_it_enforces(tmp_path, capsys, sim_udp):
    vehicle, server, conn, _ = _sim_at_the_start(sim_udp)
    with server.lock:
        vehicle.params.values["FENCE_RADIUS"] = 9000.0  # the circle round home leaves room
        vehicle.params.values["FENCE_ALT_MAX"] = 2000.0
    code = _fly(_fenced(tmp_path), conn)
    captured = capsys.readouterr()
    assert code == 0, captured.err
    text = " ".join(captured.out.split())  # the console wraps long lines
    line = text[text.index("fence of"):]
    assert line.startswith("fence of 2 zones (5 items) uploaded to ARDUPILOT: verified; "
                           "FENCE_ENABLE 1 (was 0, read back), FENCE_TYPE 7 left as it was")
    assert "circle centred on home (FENCE_RADIUS 9000 m)" in line
    assert "max altitude (FENCE_ALT_MAX 2000 m above home)" in line


@pytest.mark.slow
@pytest.mark.parametrize("params, names", [
    ({}, "FENCE_RADIUS 150 m"),  # ArduCopter's FENCE_TYPE 7: the 150 m circle round home
    ({"FENCE_TYPE": 3.0}, "FENCE_TYPE is 3 (max altitude, circle centred on home)"),
    ({"FENCE_TYPE": 5.0}, "FENCE_ALT_MAX 100 m above home"),
])
def test_fly_fence_refuses_fence_parameters_that_would_not_work_naming_them(
        tmp_path, capsys, sim_udp, params, names):
    vehicle, server, conn, at_arming = _sim_at_the_start(sim_udp)
    with server.lock:
        vehicle.params.values.update(params)
    code = _fly(_fenced(tmp_path), conn)
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert code == 2 and names in err and "nothing was sent" in err, err
    with server.lock:
        assert vehicle.mission == () and vehicle.server.fence.items == [] and not at_arming
        assert vehicle.params["FENCE_ENABLE"] == 0 and vehicle.params["FENCE_TYPE"] == \
            params.get("FENCE_TYPE", 7)


def test_fly_fence_without_zones_is_refused_before_anything_is_sent(tmp_path, capsys,
                                                                     sim_udp):
    vehicle, server, conn, _ = _sim_at_the_start(sim_udp)
    bare = FENCED_ROUTE[:FENCED_ROUTE.index("[airspace]")]
    code = _fly(_fenced(tmp_path, bare), conn)
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "no zones" in err and "fenced.toml" in err
    with server.lock:
        assert vehicle.mission == () and vehicle.params["FENCE_ENABLE"] == 0


@pytest.mark.slow
def test_a_failed_fence_upload_stops_the_flight_before_arming(tmp_path, capsys, sim_udp):
    vehicle, server, conn, at_arming = _sim_at_the_start(sim_udp)
    with server.lock:
        vehicle.params.values["FENCE_TYPE"] = 4.0
        vehicle.server.fence.storage_bytes = 40  # the old fence (none) stays: write_fence fails
    code = _fly(_fenced(tmp_path), conn)
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert code == 1 and "the vehicle keeps its previous fence" in err, err
    with server.lock:
        assert not at_arming and not vehicle.armed and vehicle.server.fence.items == []
        assert vehicle.params["FENCE_ENABLE"] == 0
        assert len(vehicle.mission) > 1  # the mission went first, verified
