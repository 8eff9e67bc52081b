"""Upload backups live in the user's state folder, named by vehicle and UTC time, and
``gcs-planner backups`` lists them (issue 20 point 7)."""

from __future__ import annotations

import json
from datetime import UTC, datetime
from pathlib import Path

import pytest

from gcs_planner.cli import main
from gcs_planner.link import VehicleLink, upload_mission
from gcs_planner.link.backup import (
    backup_folder,
    default_backup_path,
    list_backups,
)
from gcs_planner.mission import Firmware, save_mission
from gcs_planner.testing import FAST_PROFILES as FAST
from gcs_planner.testing import LOOPBACK_TIMEOUTS as QUICK
from gcs_planner.testing import sample_waypoints as waypoints

NOON = datetime(2031, 5, 4, 12, 0, 7, tzinfo=UTC)


def test_the_folder_is_xdg_state_home_else_local_state_below_home(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    assert backup_folder() == tmp_path / "state" / "gcs-planner" / "backups"
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    for unset in ("", "relative/state"):  # the XDG spec: empty or relative is ignored
        monkeypatch.setenv("XDG_STATE_HOME", unset)
        assert backup_folder() == tmp_path / "home" / ".local" / "state" / "gcs-planner" / \
            "backups"
    monkeypatch.delenv("XDG_STATE_HOME")
    folder = backup_folder(create=True)
    assert folder.is_dir() and (folder.stat().st_mode & 0o777) == 0o700


def test_names_carry_the_system_id_the_fleet_vehicle_and_the_utc_time(tmp_path):
    first = default_backup_path(7, folder=tmp_path, now=NOON)
    assert first == tmp_path / "backup-sys7-20310504T120007Z.waypoints"
    first.write_text("taken")
    assert default_backup_path(7, folder=tmp_path, now=NOON).name == \
        "backup-sys7-20310504T120007Z-2.waypoints"  # same second: a new name, never over
    assert default_backup_path(7, vehicle="north-1", folder=tmp_path, now=NOON).name == \
        "backup-sys7-north-1-20310504T120007Z.waypoints"
    assert default_backup_path(7, folder=tmp_path, now=NOON).name.startswith("backup-sys7-2")


@pytest.mark.slow
def test_an_upload_backs_up_into_the_state_folder_not_the_working_directory(
        sim_udp, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    _, _, conn = sim_udp(FAST[Firmware.ARDUPILOT])
    with VehicleLink.open(conn) as link:  # the mission the backup must hold
        link.wait_vehicle(3.0)
        upload_mission(link, waypoints(5, Firmware.ARDUPILOT), timeouts=QUICK)
    path = tmp_path / "m.waypoints"
    save_mission(waypoints(3, Firmware.ARDUPILOT), path)
    code = main(["--quiet", "upload", str(path), "--connect", conn, "--timeout", "3",
                 "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    backup = Path(json.loads(out)["backup"])
    assert backup.parent == backup_folder() and backup.name.startswith("backup-sys1-")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.waypoints"]  # no ./out/
    assert main(["backups", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert listed["folder"] == str(backup_folder())
    (entry,) = listed["backups"]
    assert entry["file"] == str(backup) and entry["system"] == 1
    assert entry["vehicle"] is None and entry["items"] == 5
    assert entry["time"].endswith("Z") and abs(
        datetime.fromisoformat(entry["time"]) - datetime.now(UTC)).total_seconds() < 3600


def test_the_list_is_newest_first_with_the_vehicle_and_unreadable_files_marked(capsys):
    folder = backup_folder(create=True)
    for name, items in (("backup-sys1-20300101T000000Z.waypoints", 2),
                        ("backup-sys1-20300101T000000Z-2.waypoints", 3),
                        ("backup-sys2-alpha-20310101T000000Z.waypoints", 4)):
        save_mission(waypoints(items, Firmware.ARDUPILOT), folder / name)
    (folder / "backup-sys3-20290101T000000Z.waypoints").write_text("not a mission\n")
    found = list_backups()
    assert [(b.path.name, b.system, b.vehicle, b.items) for b in found] == [
        ("backup-sys2-alpha-20310101T000000Z.waypoints", 2, "alpha", 4),
        ("backup-sys1-20300101T000000Z-2.waypoints", 1, None, 3),
        ("backup-sys1-20300101T000000Z.waypoints", 1, None, 2),
        ("backup-sys3-20290101T000000Z.waypoints", 3, None, None)]
    assert main(["backups"]) == 0
    out = capsys.readouterr().out
    assert "4 backups in" in out and "sysid 2 (alpha)" in out and "unreadable" in out
    assert "2031-01-01 00:00:00" in out
    assert out.index("alpha") < out.index("sys3")


def test_no_backups_says_where_it_looked(capsys):
    assert main(["backups"]) == 0
    assert capsys.readouterr().out.strip() == f"no backups in {backup_folder()}"
