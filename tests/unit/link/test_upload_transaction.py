"""Transactional uploads: backup first, retries, cancel and restore, Ctrl-C, never a mix."""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from gcs_planner.errors import Interrupted
from gcs_planner.link import (
    FaultConfig,
    Peer,
    Timeouts,
    TransferError,
    VehicleLink,
    download_mission,
    upload_mission,
)
from gcs_planner.link.sim import ARDUPILOT
from gcs_planner.mission import Firmware, save_mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.testing import FAST_PROFILES as FAST
from gcs_planner.testing import LOOPBACK_TIMEOUTS as QUICK
from gcs_planner.testing import sample_waypoints as waypoints

ROOT = Path(__file__).resolve().parents[3]
DELAY = FaultConfig(delay_s=0.002)  # each way: a 300-item transfer takes a second or two


def _holds(vehicle, server, mission) -> bool:
    with server.lock:
        return download_items_equal(vehicle.mission, mission)


def download_items_equal(stored, mission) -> bool:
    """The stored wire list (home row at 0 on ArduPilot) is ``mission`` item for item."""
    body = stored[1:] if mission.firmware is Firmware.ARDUPILOT else stored
    return [(i.command, i.x, i.y, round(i.z, 2)) for i in body] == [
        (i.command, i.x, i.y, round(i.z, 2)) for i in mission.items]


def _cli(argv: list[str], cwd: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-m", "gcs_planner", "--quiet", *argv], cwd=cwd,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _interrupt_when(proc: subprocess.Popen, ready, timeout_s: float = 20.0) -> tuple[str, str]:
    end = time.monotonic() + timeout_s
    try:
        while not ready():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < end, "the transfer never started"
            time.sleep(0.005)
        proc.send_signal(signal.SIGINT)
        return proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


@pytest.mark.slow
def test_ctrl_c_in_a_300_item_upload_over_a_300_item_mission_leaves_the_old_one(
        sim_udp, gcs, tmp_path):
    vehicle, server, conn = sim_udp(FAST[Firmware.ARDUPILOT])
    old, new = waypoints(300), waypoints(300, alt_m=900.0)
    with VehicleLink.open(conn) as link:
        link.wait_vehicle(3.0)
        upload_mission(link, old, timeouts=QUICK, backup=False, restore="clear")
    server.ingress.config = server.egress.config = DELAY
    path = tmp_path / "new.waypoints"
    save_mission(new, path)

    def new_items_arriving() -> bool:
        with server.lock:
            return len(vehicle.mission) > 60 and vehicle.mission[50].z > 800.0

    proc = _cli(["upload", str(path), "--connect", conn, "--timeout", "5"], tmp_path)
    out, err = _interrupt_when(proc, new_items_arriving)
    assert proc.returncode == 130, err
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert out == "" and "Traceback" not in err and len(errors) == 1, err
    assert errors[0].startswith("error: interrupted during upload: the upload was cancelled; "
                                "the vehicle's previous mission was restored and verified"), err
    server.ingress.config = server.egress.config = FaultConfig()
    assert download_mission(gcs(conn), timeouts=QUICK).items == old.items
    state = Path(os.environ["XDG_STATE_HOME"]) / "gcs-planner" / "backups"  # conftest's
    backups = list(state.glob("backup-sys1-*.waypoints"))
    assert len(backups) == 1  # written before anything was sent


@pytest.mark.slow
def test_ctrl_c_in_a_download_exits_130_with_one_line_and_writes_no_file(sim_udp, tmp_path):
    vehicle, server, conn = sim_udp(FAST[Firmware.PX4])
    with VehicleLink.open(conn) as link:
        link.wait_vehicle(3.0)
        upload_mission(link, waypoints(300, Firmware.PX4), timeouts=QUICK)
    before = vehicle.mission
    server.ingress.config = server.egress.config = FaultConfig(delay_s=0.004)
    out_file = tmp_path / "got.waypoints"

    def downloading() -> bool:
        with server.lock:
            return vehicle.server.state.value == "sending"

    proc = _cli(["download", "--connect", conn, "--out", str(out_file)], tmp_path)
    out, err = _interrupt_when(proc, downloading)
    assert proc.returncode == 130, err
    assert len(err.strip().splitlines()) == 1 and err.startswith("error:"), err
    assert "interrupted during download" in err and "unchanged; no file written" in err
    assert not out_file.exists() and vehicle.mission == before
    time.sleep(0.05)
    with server.lock:  # the cancel ended the vehicle's sending state at once
        assert vehicle.server.state.value == "idle"


def _with_bad_item(mission, seq: int):
    items = list(mission.items)
    items[seq] = MissionItem(seq=seq, frame=2, command=31000)  # the vehicle rejects it
    return dataclasses.replace(mission, items=tuple(items))


@pytest.mark.slow
@pytest.mark.parametrize("restore, left", [("backup", "restored"), ("clear", "cleared")])
def test_a_rejected_upload_on_ardupilot_is_undone_and_verified(sim_udp, gcs, restore, left):
    vehicle, server, conn = sim_udp(FAST[Firmware.ARDUPILOT])
    link = gcs(conn)
    old = waypoints(30)
    upload_mission(link, old, timeouts=QUICK)
    seen: list[str] = []
    with pytest.raises(TransferError, match="UNSUPPORTED: field command") as err:
        upload_mission(link, _with_bad_item(waypoints(40, alt_m=700.0), 20), timeouts=QUICK,
                       restore=restore, progress=lambda e: seen.append(e.stage))
    assert err.value.vehicle_mission == left and err.value.seq == 21
    assert "retries" not in str(err.value)  # a refusal is not retried
    stages = list(dict.fromkeys(seen))  # a clear sends and reads no items: no events
    expected = ["backup", "upload", "restore", "restore check"]
    assert stages == expected[:len(stages)] and len(stages) >= (4 if left == "restored" else 2)
    expected = old if restore == "backup" else dataclasses.replace(old, items=())
    assert _holds(vehicle, server, expected)
    assert "restored and verified" in str(err.value) if left == "restored" else (
        "cleared (verified" in str(err.value))


SCALED_AP = ARDUPILOT.with_timing(rerequest_s=0.0125, abort_s=0.1)
"""ArduPilot's 1 s re-request and 8 s abort, 80 times faster (same ratio, same odds)."""
SCALED = Timeouts(ack_s=0.05, idle_s=0.15, item_retry_s=0.0125, item_retry_min_s=0.004,
                  error_grace_s=0.03, base_s=5.0, per_item_s=0.1)


@pytest.mark.slow
def test_lossy_seeded_uploads_end_verified_or_restored_never_mixed(sim_udp, gcs):
    outcomes = []
    for seed in range(3):
        vehicle, server, conn = sim_udp(SCALED_AP, seed=seed)
        link = gcs(conn)
        old, new = waypoints(40), waypoints(60, alt_m=900.0)
        upload_mission(link, old, timeouts=QUICK)
        server.ingress.config = server.egress.config = FaultConfig(loss=0.3)
        try:
            report = upload_mission(link, new, timeouts=SCALED, retries=3)
        except TransferError as err:
            assert err.vehicle_mission == "restored", err
            outcomes.append("restored")
            assert _holds(vehicle, server, old)
        else:
            assert report.verified and report.mission_items == 60
            outcomes.append("verified")
            assert _holds(vehicle, server, new)
        assert server.ingress.dropped > 0 and server.egress.dropped > 0
        link.close()
    assert set(outcomes) <= {"verified", "restored"}


@pytest.mark.slow
def test_a_failed_transfer_is_retried_from_the_start(sim_udp, gcs):
    vehicle, server, conn = sim_udp(FAST[Firmware.ARDUPILOT])
    link = gcs(conn)
    upload_mission(link, waypoints(10), timeouts=QUICK)
    dead = FaultConfig(loss=0.99, max_consecutive_losses=10**9)
    cut = threading.Event()

    def cut_once(event) -> None:
        if event.stage == "upload" and event.done == 5 and not cut.is_set():
            cut.set()
            server.ingress.config = server.egress.config = dead

    def heal() -> None:  # once the vehicle gave up (its 1 s abort), our next attempt gets in
        cut.wait(10)
        while True:
            with server.lock:
                if vehicle.server.state.value == "idle":
                    break
            time.sleep(0.005)
        server.ingress.config = server.egress.config = FaultConfig()

    healer = threading.Thread(target=heal, daemon=True)
    healer.start()
    patient = dataclasses.replace(QUICK, retries=30)  # COUNT re-sent for 3 s per attempt
    report = upload_mission(link, waypoints(40, alt_m=700.0), timeouts=patient,
                            progress=cut_once)
    healer.join(5)
    assert report.verified and report.retries >= 1
    assert report.upload_s > 0 and report.verify_s > 0 and report.backup_s > 0
    assert report.elapsed_s >= report.upload_s + report.verify_s + report.backup_s
    assert (report.count, report.mission_items, report.home_row) == (41, 40, True)
    assert _holds(vehicle, server, waypoints(40, alt_m=700.0))


@pytest.mark.slow
def test_a_second_concurrent_uploader_is_refused(sim_udp, gcs):
    vehicle, server, conn = sim_udp(FAST[Firmware.ARDUPILOT], faults=DELAY)
    first, second = gcs(conn), gcs(conn, me=Peer(254, 190))
    mine = waypoints(300)
    midway = threading.Event()
    results: list[object] = []

    def upload_first() -> None:
        def at(event) -> None:
            if event.stage == "upload" and event.done == 50:
                midway.set()

        results.append(upload_mission(first, mine, timeouts=QUICK, progress=at))

    thread = threading.Thread(target=upload_first)
    thread.start()
    try:
        assert midway.wait(20)
        with pytest.raises(TransferError, match="backup DENIED.*nothing was sent") as err:
            upload_mission(second, waypoints(20, alt_m=900.0), timeouts=QUICK)
        assert err.value.vehicle_mission == "unchanged"
    finally:
        thread.join(30)
    assert results and results[0].verified  # type: ignore[attr-defined]
    assert _holds(vehicle, server, mine)


def _interrupt_main_at(stage: str, done: int, *more: tuple[str, int]):
    """A progress callback pressing Ctrl-C (SIGINT to this process) at these events."""
    points = [(stage, done), *more]

    def at(event) -> None:
        if points and (event.stage, event.done) == points[0]:
            points.pop(0)
            os.kill(os.getpid(), signal.SIGINT)  # a real signal wakes the main thread's wait

    return at


@pytest.mark.slow
def test_ctrl_c_on_atomic_firmware_cancels_and_leaves_the_old_mission(sim_udp, gcs):
    vehicle, server, conn = sim_udp(FAST[Firmware.PX4], faults=DELAY)
    link = gcs(conn)
    old = waypoints(50, Firmware.PX4)
    upload_mission(link, old, timeouts=QUICK)
    with pytest.raises(Interrupted, match="interrupted during upload: the upload was "
                                          "cancelled; the vehicle keeps its previous mission"):
        upload_mission(link, waypoints(200, Firmware.PX4, alt_m=900.0), timeouts=QUICK,
                       progress=_interrupt_main_at("upload", 40))
    assert _holds(vehicle, server, old)
    with server.lock:
        assert vehicle.server.state.value == "idle"  # the cancel was honoured


@pytest.mark.slow
def test_a_second_ctrl_c_during_the_restore_says_the_mission_may_be_mixed(sim_udp, gcs):
    vehicle, server, conn = sim_udp(FAST[Firmware.ARDUPILOT], faults=DELAY)
    link = gcs(conn)
    upload_mission(link, waypoints(100), timeouts=QUICK)
    with pytest.raises(Interrupted, match="and again during the restore; the vehicle's "
                                          "mission may now MIX old and new items"):
        upload_mission(link, waypoints(100, alt_m=900.0), timeouts=QUICK,
                       progress=_interrupt_main_at("upload", 50, ("restore", 20)))


def test_the_storage_rule_of_each_list_is_a_firmware_fact():
    from gcs_planner.vehicles.ardupilot import ARDUPILOT_PROTOCOL
    from gcs_planner.vehicles.px4 import PX4_PROTOCOL

    # ArduPilot: mission and rally written as they arrive, the fence buffered until complete
    assert [ARDUPILOT_PROTOCOL.atomic_list(t) for t in (0, 1, 2)] == [False, True, False]
    assert [PX4_PROTOCOL.atomic_list(t) for t in (0, 1, 2)] == [True, True, True]


def test_a_rally_transaction_that_reads_back_different_is_restored_and_says_rally_list(
        sim_udp, gcs):
    from gcs_planner.link.transaction import transact
    from gcs_planner.mission.fence import RALLY, RallyPoint, rally_items

    vehicle, server, conn = sim_udp(FAST[Firmware.ARDUPILOT])
    link = gcs(conn)
    old = tuple(rally_items((RallyPoint(46.07, -29.93, 50.0),)))
    assert transact(link, old, mission_type=RALLY, timeouts=QUICK).verified
    new = tuple(rally_items((RallyPoint(46.08, -29.93, 60.0), RallyPoint(46.09, -29.9, 60.0))))
    with pytest.raises(TransferError) as raised:
        transact(link, new, mission_type=RALLY, timeouts=QUICK,
                 compare=lambda sent, got: ["item 0: always different"] if len(sent) == 2
                 else [])
    text = str(raised.value)
    assert "read-back differs: item 0: always different" in text
    assert "the vehicle's previous rally list was restored" in text and "mission" not in text
    with server.lock:
        assert vehicle.server.rally.points == [(460_700_000, -299_300_000, 50)]
        assert vehicle.mission == ()  # the mission was never touched
