"""The mission-file corpus (tests/data/ecosystem, README there) through our readers, writers
and simulator (issue 27, point 5 and its acceptance), on a fake clock.

- Every file is read, or refused in one line naming the file; none raises a traceback.
- ``.waypoints`` -> ``.plan`` -> ``.waypoints`` (and ``.plan`` -> ``.waypoints`` ->
  ``.plan``) with our own writers gives the same items, field for field. The corpus holds no
  QGC ComplexItem (README): a survey flattened to ``.waypoints`` and read back is its
  ``Items`` as SimpleItems, never the same ComplexItem again, since the format has nowhere
  to keep the pattern (``tests/unit/mission/test_qgc_complex.py`` shows the flattening).
- Uploaded to our simulator as ArduCopter and as ArduPlane and downloaded, each item reads
  back in the form the firmware stores it (``vehicles.mission_commands``); an item the
  firmware has no conversion for is refused with MAV_MISSION_UNSUPPORTED in one line naming
  it. ``tests/sitl/test_sitl_corpus.py`` checks the same files against real SITL.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.cli import main
from gcs_planner.errors import InputError
from gcs_planner.link import DownloadMachine, Peer, UploadMachine
from gcs_planner.link.loopback import Loopback
from gcs_planner.link.sim import ARDUPILOT, SimConfig, SimVehicle, airframe_type
from gcs_planner.mission import Firmware, Mission
from gcs_planner.mission.files import read_mission, save_mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.wire import to_vehicle_items
from gcs_planner.testing import BOOTED
from gcs_planner.testing import FAST_PROFILES as FAST
from gcs_planner.vehicles import wire_altitude
from gcs_planner.vehicles.mission_commands import (
    ARDUCOPTER_COMMANDS,
    ARDUPLANE_COMMANDS,
    CommandTable,
    ardupilot_altitude,
    stored_param,
    stored_xy,
    stored_z,
)

CORPUS = Path(__file__).resolve().parents[1] / "data" / "ecosystem"
FILES = sorted(p for p in CORPUS.iterdir() if p.name != "README.md")
VEHICLE = Peer(1, 1)
AIRFRAMES = {"copter": ARDUCOPTER_COMMANDS, "plane": ARDUPLANE_COMMANDS}
ARC, SPLINE = 36, 82  # MAV_CMD_NAV_ARC_WAYPOINT, MAV_CMD_NAV_SPLINE_WAYPOINT

REFUSED: dict[tuple[str, str], tuple[int, int]] = {
    # (file, airframe) -> (wire seq, command) the firmware answers MAV_MISSION_UNSUPPORTED:
    # AP_Mission::mavlink_int_to_mission_cmd (90700977, the SITL build) has no case for
    # NAV_ARC_WAYPOINT, and none for NAV_SPLINE_WAYPOINT in ArduPlane; SITL agrees
    # (tests/sitl/test_sitl_corpus.py, test_sitl_mission_commands.py)
    **{(name, frame): (seq, ARC) for name, seq in (
        ("ardupilot_ArcWPMissionTest.txt", 2), ("ardupilot_plane_items.txt", 6),
        ("mavproxy_copter-mission-geometry.txt", 3)) for frame in AIRFRAMES},
    ("ardupilot_copter_spline_mission.txt", "plane"): (3, SPLINE),
    ("ardupilot_copter_spline_terrain_wp.txt", "plane"): (2, SPLINE),
}
NOT_SENT = {
    # file -> what to_vehicle_items refuses before anything is sent. QGC's old .mission has
    # its NAV_TAKEOFF in MAV_FRAME_MISSION (2); ArduPilot would store that as an absolute
    # (AMSL) altitude, frame 0 (SITL does: test_sitl_corpus.py), so a 50 m takeoff meant
    # relative would climb to 50 m above sea level. We refuse it: stricter than the firmware.
    "qgc_OldFileFormat.mission": "does not accept frame 2 for NAV_TAKEOFF (item 1)",
}


def _same(a: MissionItem, b: MissionItem, *, nan_as_zero: bool = False) -> bool:
    """Every field equal, NaN equal to NaN (or, with ``nan_as_zero``, a NaN in ``b`` equal
    to 0 in ``a``)."""
    for x, y in zip(dataclasses.astuple(a), dataclasses.astuple(b), strict=True):
        nan_ok = isinstance(y, float) and math.isnan(y) and (
            (isinstance(x, float) and math.isnan(x)) or (nan_as_zero and x == 0.0))
        if x != y and not nan_ok:
            return False
    return True


def _assert_same_items(got: Mission, want: Mission, where: str, *,
                       nan_as_zero: bool = False) -> None:
    assert len(got.items) == len(want.items), where
    for a, b in zip(got.items, want.items, strict=True):
        assert _same(a, b, nan_as_zero=nan_as_zero), f"{where}: {a} != {b}"
    assert (got.home is None) == (want.home is None), where
    if got.home is not None and want.home is not None:
        assert (got.home.lat_e7, got.home.lon_e7, got.home.alt_amsl_m) == (
            want.home.lat_e7, want.home.lon_e7, want.home.alt_amsl_m), where


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_every_file_is_read_and_what_was_forgiven_is_one_line_naming_it(path):
    try:
        loaded = read_mission(path)
    except InputError as err:  # none of the corpus is refused today; if one is, say so
        message = str(err)
        assert "\n" not in message and path.name in message, message
        pytest.fail(f"refused: {message}")
    assert loaded.mission.items
    for note in loaded.notes:
        assert "\n" not in note and path.name in note, note


def test_a_damaged_corpus_file_is_refused_in_one_line_naming_file_line_and_field(tmp_path):
    text = (CORPUS / "ardupilot_copter_payload_place.txt").read_bytes()
    broken = tmp_path / "payload.txt"
    broken.write_bytes(text.replace(b"\t94\t", b"\tninety-four\t"))
    with pytest.raises(InputError) as info:
        read_mission(broken)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{broken}:5"), message
    assert info.value.field == "command"


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_the_round_trip_through_both_formats_keeps_every_item(tmp_path, path):
    loaded = read_mission(path)
    mission, firmware = loaded.mission, loaded.mission.firmware
    as_plan, as_text = tmp_path / "a.plan", tmp_path / "a.waypoints"
    if path.suffix == ".plan" or path.read_bytes().lstrip().startswith(b"{"):
        # .plan -> .waypoints -> .plan: the text format does not record the firmware, and
        # our writer puts a NaN param (QGC's "null" yaw: unchanged) as 0, which QGC and
        # Mission Planner can read (waypoints.py); nothing else may change
        save_mission(mission, as_text)
        text = read_mission(as_text, firmware=firmware).mission
        _assert_same_items(text, mission, "via .waypoints", nan_as_zero=True)
        save_mission(text, as_plan)
        back = read_mission(as_plan).mission
        _assert_same_items(back, text, "back to .plan")
        assert (back.firmware, back.vehicle_type) == (firmware, mission.vehicle_type)
    else:
        save_mission(mission, as_plan)
        plan = read_mission(as_plan).mission
        _assert_same_items(plan, mission, "via .plan")
        save_mission(plan, as_text)
        _assert_same_items(read_mission(as_text).mission, mission, "back to .waypoints")


def _stored(item: MissionItem, table: CommandTable) -> MissionItem:
    """``item`` as ArduPilot keeps it (vehicles.mission_commands): each param in its slot,
    a location's altitude in whole centimetres (of the float32 our uploads send for it,
    ``wire_altitude``), frame 0 for a command without one (and for
    MAV_FRAME_MISSION), autocontinue always 1, current 0, NaN params as 0."""
    form = table.form(item.command, item.frame)
    assert form is not None
    params = tuple(0.0 if math.isnan(v) else v for v in item.params)
    p = (params[0], params[1], params[2], params[3])
    changes: dict[str, object] = {f"param{i}": stored_param(form, i, p) for i in range(1, 5)}
    if form.location:
        z = ardupilot_altitude(wire_altitude(item.z))
        changes.update(z=z, frame=0 if item.frame == 2 else item.frame)
    else:
        x, y = stored_xy(form, item.x, item.y)
        changes.update(x=x, y=y, z=stored_z(form, item.z), frame=0)
    return dataclasses.replace(item, current=0, autocontinue=1, **changes)  # type: ignore[arg-type]


def _vehicle(airframe: str) -> SimVehicle:
    plane = {"mav_type": airframe_type("fixed_wing")} if airframe == "plane" else {}
    return SimVehicle(SimConfig(profile=ARDUPILOT, **BOOTED, **plane))  # type: ignore[arg-type]


CASES = [(p, a) for p in FILES for a in AIRFRAMES]  # a PX4 .plan sent as ArduPilot's too


@pytest.mark.parametrize(("path", "airframe"), CASES,
                         ids=[f"{p.name}-{a}" for p, a in CASES])
def test_our_simulator_stores_each_item_as_the_firmware_does(path, airframe):
    mission = read_mission(path, firmware=Firmware.ARDUPILOT).mission
    if path.name in NOT_SENT:
        with pytest.raises(InputError) as info:
            to_vehicle_items(mission)
        assert NOT_SENT[path.name] in str(info.value) and "\n" not in str(info.value)
        return
    sent = to_vehicle_items(mission)
    vehicle = _vehicle(airframe)
    lb = Loopback(vehicle)
    upload = lb.run(UploadMachine(sent, VEHICLE))
    refused = REFUSED.get((path.name, airframe))
    if refused is not None:
        seq, command = refused
        assert upload.error is not None and sent[seq].command == command
        message = str(upload.error)
        assert (upload.error.seq, upload.error.result) == (seq, "UNSUPPORTED"), message
        assert "\n" not in message and f"item {seq} UNSUPPORTED" in message, message
        # ArduPilot wrote the items before the refused one as they arrived
        assert len(vehicle.server.mission) == seq
        return
    assert upload.error is None and upload.result().acked, upload.error
    got = lb.run(DownloadMachine(VEHICLE)).result().items
    assert len(got) == len(sent)
    home = vehicle.config.home  # seq 0: the vehicle's own home, whatever the file says
    assert (got[0].command, got[0].x, got[0].y) == (16, home.lat_e7, home.lon_e7)
    table = AIRFRAMES[airframe]
    for want, back in zip(sent[1:], got[1:], strict=True):
        assert _same(back, _stored(want, table)), f"sent {want}, read back {back}"


def _download(path: Path, airframe: str) -> tuple[MissionItem, ...]:
    vehicle = _vehicle(airframe)
    lb = Loopback(vehicle)
    mission = read_mission(path, firmware=Firmware.ARDUPILOT).mission
    upload = UploadMachine(to_vehicle_items(mission), VEHICLE)
    lb.run(upload)
    assert upload.result().acked
    download = DownloadMachine(VEHICLE)
    lb.run(download)
    return download.result().items


def test_stored_forms_are_the_values_the_firmware_hands_back():
    """Real values, as MAVProxy's geometry missions describe them (and SITL reads back)."""
    plane = _download(CORPUS / "mavproxy_plane-mission-geometry.txt", "plane")
    # LOITER_TIME 45 s with no radius: "hands back +-1 for the direction alone"
    assert (plane[11].command, plane[11].param1, plane[11].param3) == (19, 45.0, 1.0)
    # LOITER_TURNS 3 turns, 100 m counter-clockwise: turns and a signed radius kept
    assert (plane[9].param1, plane[9].param3, plane[9].param4) == (3.0, -100.0, 1.0)
    # a terrain-frame waypoint keeps frame 10; ArduPlane's NAV_WAYPOINT keeps no delay
    assert (plane[12].frame, plane[12].z) == (10, 300.0)
    copter = _download(CORPUS / "ardupilot_copter_do_change_speed.txt", "copter")
    # DO_CHANGE_SPEED sent in frame 3 reads back in frame 0, speed a float
    assert (copter[2].command, copter[2].frame, copter[2].param2) == (178, 0, 4.0)
    cw = _download(CORPUS / "mavproxy_cmac-foamy-mission-cw.txt", "plane")
    # DO_JUMP to item 2, repeat -1 (for ever) kept as int16; the landing's altitude -3 cm
    assert (cw[6].command, cw[6].param1, cw[6].param2) == (177, 2.0, -1.0)
    assert cw[11].z == float(np.float32(-3) * np.float32(0.01))
    qgc = _download(CORPUS / "qgc_SectionTest.plan", "copter")
    # QGC's DO_MOUNT_CONTROL: z reads back MAV_MOUNT_MODE_MAVLINK_TARGETING (2), frame 0;
    # its "null" takeoff yaw goes to ArduPilot as 0
    assert (qgc[4].command, qgc[4].frame, qgc[4].z) == (205, 0, 2.0)
    assert (qgc[1].command, qgc[1].param4) == (22, 0.0)


def _cli(argv: list[str], capsys) -> tuple[int, str, str]:
    code = main(["--quiet", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.slow
def test_the_cli_uploads_corpus_files_and_refuses_in_one_line(sim_udp, tmp_path, capsys,
                                                               monkeypatch):
    monkeypatch.chdir(tmp_path)  # an upload's backup goes under out/ there
    vehicle, _, conn = sim_udp(FAST[Firmware.ARDUPILOT])
    link = ["--connect", conn, "--timeout", "3"]
    aux = CORPUS / "ardupilot_aux_functions.txt"
    code, out, err = _cli(["upload", str(aux), *link], capsys)
    assert code == 0 and "uploaded 4 mission items (+ home row)" in out and "verified" in out, err
    assert [i.command for i in vehicle.mission[1:]] == [22, 218, 93, 20]
    code, out, err = _cli(["upload", str(CORPUS / "ardupilot_ArcWPMissionTest.txt"), *link],
                          capsys)
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert code == 1 and len(errors) == 1 and "item 2" in errors[0], err
    assert "UNSUPPORTED" in errors[0]
    code, out, err = _cli(["upload", str(CORPUS / "qgc_OldFileFormat.mission"), *link], capsys)
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert code == 2 and len(errors) == 1 and NOT_SENT["qgc_OldFileFormat.mission"] in errors[0]
    assert "ArduPilot reads the altitude as AMSL" in err  # and the warning says why
