"""MAVLink 2 signing against the real ArduCopter (issue 26 acceptance): a key made,
``signing setup`` over SERIAL0 (USB to ArduPilot), then on the telemetry port (SERIAL1) a
signed upload verifies, an unsigned and a wrong-key upload fail naming signing and change
nothing, and a signed download shows the mission as it was."""

from __future__ import annotations

import json

import pytest

from gcs_planner.app.vehicle import Connection, download, upload_file
from gcs_planner.cli import main
from gcs_planner.errors import OperationError
from gcs_planner.mission import save_mission
from gcs_planner.testing import Sitl
from gcs_planner.testing import sample_waypoints as waypoints

pytestmark = pytest.mark.sitl


@pytest.fixture(autouse=True)
def _config(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))


def _telemetry(sitl: Sitl, sign: str | None) -> Connection:
    return Connection(sitl.monitor, heartbeat_s=5.0, transfer_s=3.0, sign=sign)


def test_signed_upload_verifies_and_unsigned_or_wrong_key_ones_fail_naming_signing(
        sitl, tmp_path, capsys):
    assert main(["key", "new", "ours"]) == 0
    assert main(["key", "new", "theirs"]) == 0
    capsys.readouterr()
    assert main(["signing", "setup", "--connect", sitl.connection, "--key", "ours",
                 "--json"]) == 0
    setup = json.loads(capsys.readouterr().out)
    assert setup["verified"] and setup["key"]["name"] == "ours"

    first, second = tmp_path / "first.waypoints", tmp_path / "second.waypoints"
    save_mission(waypoints(7), first)
    save_mission(waypoints(3), second)
    done = upload_file(first, _telemetry(sitl, "ours"))
    assert done.report.verified and done.report.mission_items == 7

    for sign in (None, "theirs"):
        with pytest.raises(OperationError) as failed:
            upload_file(second, _telemetry(sitl, sign))
        line = str(failed.value)
        assert "signing" in line and "\n" not in line and failed.value.result == "SIGNING"

    back = download(_telemetry(sitl, "ours"), tmp_path / "back.waypoints")
    assert [(i.x, i.y) for i in back.mission.items] == [
        (i.x, i.y) for i in waypoints(7).items]


def test_signing_remove_over_serial0_lets_unsigned_uploads_through_again(sitl, tmp_path,
                                                                         capsys):
    assert main(["key", "new", "ours"]) == 0
    assert main(["signing", "setup", "--connect", sitl.connection, "--key", "ours"]) == 0
    assert main(["signing", "remove", "--connect", sitl.connection]) == 0
    assert "no longer signs" in capsys.readouterr().out
    path = tmp_path / "m.waypoints"
    save_mission(waypoints(4), path)
    assert upload_file(path, _telemetry(sitl, None)).report.verified
