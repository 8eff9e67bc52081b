"""Every corpus file (tests/data/ecosystem) uploaded to real SITL and to our simulator, then
downloaded: the same MISSION_ACK at the same item, and item for item the same stored fields
(issue 27, acceptance: "upload and download of every corpus file gives what our simulator
gives"). ArduCopter SITL against our ArduCopter, ArduPlane SITL against our ArduPlane; all
files to both airframes, through one connection per SITL, the mission cleared between files.

Items go out as our uploads send them (``item_to_msg``: a position's altitude rounded up on
the wire, ``wire_altitude``), so both sides see the same bytes. Seq 0 is each vehicle's own
home (SITL sets it at boot, our simulator from its config), so only items 1.. are compared.
A file our upload refuses before sending (QGC's old .mission: NAV_TAKEOFF in
MAV_FRAME_MISSION, ``wire.to_vehicle_items``) is sent here as its file says, as another
ground station would: both firmwares store it with an absolute altitude, frame 0.
A .plan written for PX4 is sent as an ArduPilot mission (the home row added).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import pytest

from gcs_planner.errors import InputError
from gcs_planner.link.mav import item_to_msg, mavlink, msg_to_item
from gcs_planner.link.sim import ARDUPILOT, SimConfig, SimVehicle, airframe_type
from gcs_planner.mission import Firmware, Mission
from gcs_planner.mission.files import read_mission
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.wire import to_vehicle_items
from gcs_planner.testing import BOOTED, Sitl
from tests.raw_mission import (
    TARGET,
    VEHICLE,
    InProcessWire,
    Wire,
    download,
    mavutil_wire,
    upload,
    wait_accepting,
)

pytestmark = pytest.mark.sitl

CORPUS = Path(__file__).resolve().parents[1] / "data" / "ecosystem"
FILES = sorted(p for p in CORPUS.iterdir() if p.name != "README.md")
MISSION_FRAME, RELATIVE = 2, 3


def _wire(mission: Mission) -> tuple[MissionItem, ...]:
    """The list our upload sends; for a frame it refuses (MAV_FRAME_MISSION on a position),
    the list as the file has it."""
    try:
        return to_vehicle_items(mission)
    except InputError:
        moved = {i.seq for i in mission.items if i.positional and i.frame == MISSION_FRAME}
        fixed = dataclasses.replace(mission, items=tuple(
            dataclasses.replace(i, frame=RELATIVE) if i.seq in moved else i
            for i in mission.items))
        return tuple(dataclasses.replace(w, frame=MISSION_FRAME) if w.seq - 1 in moved else w
                     for w in to_vehicle_items(fixed))


def _upload(wire: Wire, items: tuple[MissionItem, ...]) -> tuple[int, int]:
    """Upload ``items`` (seq 0 the home row): the MISSION_ACK type and the last seq asked."""
    return upload(wire, len(items), lambda seq: item_to_msg(items[seq], VEHICLE))


def _download(wire: Wire) -> list[MissionItem]:
    return [msg_to_item(it) for it in download(wire)]


def _clear(wire: Wire) -> None:
    wire.send(mavlink.MAVLink_mission_clear_all_message(*TARGET, 0))
    ack = wire.recv(("MISSION_ACK",), 5.0)
    assert ack is not None and ack.type == mavlink.MAV_MISSION_ACCEPTED


def _wait_accepting(wire: Wire) -> None:
    wait_accepting(lambda: _upload(wire, (MissionItem(0, 0, 16),))[0])


def _fields(item: MissionItem) -> tuple[Any, ...]:
    """What is compared: command, frame, params, x, y, z, autocontinue (NaN as a string)."""
    values = (item.command, item.frame, *item.params, item.x, item.y, item.z,
              item.autocontinue)
    return tuple("nan" if isinstance(v, float) and math.isnan(v) else v for v in values)


def _result(wire: Wire, items: tuple[MissionItem, ...]) -> tuple[int, int, list[tuple]]:
    _clear(wire)
    ack, last = _upload(wire, items)
    return ack, last, [_fields(i) for i in _download(wire)[1:]]


def assert_corpus_alike(real: Wire, ours: Wire) -> dict[str, int]:
    """Every file to both: the same ACK at the same item and the same stored items.
    Returns the refusals (file -> item refused), which the caller checks are real ones."""
    differ, refused = [], {}
    for path in FILES:
        items = _wire(read_mission(path, firmware=Firmware.ARDUPILOT).mission)
        ack_r, last_r, got_r = _result(real, items)
        ack_o, last_o, got_o = _result(ours, items)
        if (ack_r, last_r) != (ack_o, last_o):
            differ.append(f"{path.name}: MISSION_ACK {ack_r} at item {last_r} on SITL, "
                          f"{ack_o} at item {last_o} on ours")
        if ack_r != mavlink.MAV_MISSION_ACCEPTED:
            refused[path.name] = last_r
        if len(got_r) != len(got_o):
            differ.append(f"{path.name}: {len(got_r)} items stored on SITL, {len(got_o)} ours")
        for seq, (a, b) in enumerate(zip(got_r, got_o, strict=False), start=1):
            if a != b:
                differ.append(f"{path.name} item {seq}: SITL {a}, ours {b}")
    assert not differ, "\n".join(differ)
    return refused


ARC, SPLINE = 36, 82  # NAV_ARC_WAYPOINT: neither airframe; NAV_SPLINE_WAYPOINT: Copter only
ARC_FILES = {"ardupilot_ArcWPMissionTest.txt": 2, "ardupilot_plane_items.txt": 6,
             "mavproxy_copter-mission-geometry.txt": 3}
SPLINE_FILES = {"ardupilot_copter_spline_mission.txt": 3,
                "ardupilot_copter_spline_terrain_wp.txt": 2}


def _ours(airframe: str) -> InProcessWire:
    plane = {"mav_type": airframe_type("fixed_wing")} if airframe == "plane" else {}
    return InProcessWire(SimVehicle(SimConfig(profile=ARDUPILOT, **BOOTED, **plane)))  # type: ignore[arg-type]


def test_arducopter_sitl_stores_every_corpus_file_as_our_simulator_does(sitl: Sitl):
    with mavutil_wire(sitl.connection) as real:
        _wait_accepting(real)
        refused = assert_corpus_alike(real, _ours("copter"))
    assert refused == ARC_FILES


def test_arduplane_sitl_stores_every_corpus_file_as_our_simulator_does(plane_factory):
    plane = plane_factory()
    with mavutil_wire(plane.connection) as real:
        _wait_accepting(real)
        refused = assert_corpus_alike(real, _ours("plane"))
    assert refused == {**ARC_FILES, **SPLINE_FILES}
