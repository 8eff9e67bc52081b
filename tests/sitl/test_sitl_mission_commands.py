"""The simulator accepts and stores exactly what ArduPilot does (issue 27, point 3): for every
MAV_CMD number pymavlink knows (common and ardupilotmega), sent as a mission item with
values that show each stored slot's width and sign, ArduCopter SITL and our simulator give
the same MISSION_ACK and read back the same fields; ArduPlane SITL and the mission server
with ArduPlane's table (``vehicles.mission_commands``) likewise.

Batched: one upload of all candidate commands (home plus one item each) runs until the
first one refused; ArduPilot writes items as they arrive, so the ones before it are
accepted, the refused one is noted with its result and the next upload starts after it.
Once only accepted ones remain, one upload of them all and one download give the stored
forms. A scan of all 218 commands takes well under a second on SITL.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from gcs_planner.link.mav import mavlink
from gcs_planner.link.sim import ARDUPILOT, MissionServer, SimConfig
from gcs_planner.testing import Sitl
from gcs_planner.testing.simulator import run_simulator
from gcs_planner.vehicles.mission_commands import ARDUPLANE_COMMANDS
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

COMMANDS = sorted(c for c in mavlink.enums["MAV_CMD"] if c != mavlink.MAV_CMD_ENUM_END)
LAT, LON = 460_612_345, -299_387_654  # x/y: the low bytes (249, 250) show 8/16-bit slots
VALUES = {  # param1..param4, z: fractions, above 255 / 65535, negative, int8 edges
    "fractions": (1.5, 2.5, 3.5, 4.5, 12.345),
    "wide": (300.75, -2.25, 70000.5, -1.0, 1234.5671),
    "negative": (-7.0, 65537.0, -300.0, 255.0, -5.5),
    "int8": (2.0, 170.0, 1.0007, 200.0, 7.0),
}
FRAMES = (3, 2, 10, 1)  # relative, MISSION, terrain, LOCAL_NED (refused with a location)
BOOTED_ARDUCOPTER = SimConfig(profile=ARDUPILOT, boot_s=0.0, prearm_s=0.0)  # no NO_SPACE


Item = tuple[int, int, float, float, float, float, int, int, float]
Stored = tuple[Any, ...]


def _upload(wire: Wire, items: list[Item]) -> tuple[int, int]:
    """Upload home + ``items``: the MISSION_ACK type and the last seq requested."""
    def item(seq: int) -> Any:
        c, f, p1, p2, p3, p4, x, y, z = (items[seq - 1] if seq else
                                         (16, 0, 0.0, 0.0, 0.0, 0.0, LAT, LON, 100.0))
        return mavlink.MAVLink_mission_item_int_message(
            *TARGET, seq, f, c, 0, 1, p1, p2, p3, p4, x, y, z, 0)

    return upload(wire, len(items) + 1, item)


def _download(wire: Wire) -> list[Stored]:
    return [(it.command, it.frame, *(float(np.float32(v)) for v in (
        it.param1, it.param2, it.param3, it.param4)), it.x, it.y,
        float(np.float32(it.z)), it.autocontinue)
        for it in download(wire)[1:]]  # seq 0 is each vehicle's own home


def scan(wire: Wire, frame: int, values: tuple[float, ...]) -> tuple[dict[int, int],
                                                                       dict[int, Stored]]:
    """Every command in ``frame`` with ``values``: the refused ones with their result, and
    the stored form of the accepted ones."""
    p1, p2, p3, p4, z = values
    todo, accepted, refused = list(COMMANDS), [], {}
    while todo:
        ack, last = _upload(wire, [(c, frame, p1, p2, p3, p4, LAT, LON, z) for c in todo])
        if ack == mavlink.MAV_MISSION_ACCEPTED:
            accepted += todo
            break
        assert last >= 1, f"refused at COUNT ({ack})"
        accepted += todo[:last - 1]
        refused[todo[last - 1]] = ack
        todo = todo[last:]
    items = [(c, frame, p1, p2, p3, p4, LAT, LON, z) for c in accepted]
    assert _upload(wire, items)[0] == mavlink.MAV_MISSION_ACCEPTED
    return refused, dict(zip(accepted, _download(wire), strict=True))


def _wait_accepting(wire: Wire) -> None:
    wait_accepting(lambda: _upload(wire, [(16, 0, 0, 0, 0, 0, LAT, LON, 10.0)])[0])


def _name(command: int) -> str:
    return mavlink.enums["MAV_CMD"][command].name.removeprefix("MAV_CMD_")


def _same(a: Stored, b: Stored) -> bool:
    return all(x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
               for x, y in zip(a, b, strict=True))


def assert_same_scans(real: Wire, ours: Wire) -> None:
    for frame in FRAMES:
        for label, values in VALUES.items():
            refused_real, stored_real = scan(real, frame, values)
            refused_ours, stored_ours = scan(ours, frame, values)
            where = f"frame {frame}, {label} {values}"
            differ = {_name(c): (refused_real.get(c), refused_ours.get(c))
                      for c in COMMANDS if refused_real.get(c) != refused_ours.get(c)}
            assert not differ, f"{where}: MISSION_ACK (SITL, ours) differ: {differ}"
            wrong = {_name(c): (stored_real[c], stored_ours[c]) for c in stored_real
                     if not _same(stored_real[c], stored_ours[c])}
            assert not wrong, f"{where}: stored (SITL, ours) differ: {wrong}"
            assert 40 <= len(stored_real) < len(COMMANDS)  # a real mix, not all or none


def test_arducopter_and_the_simulator_accept_and_store_every_command_alike(sitl: Sitl):
    with mavutil_wire(sitl.connection) as real, \
            run_simulator(BOOTED_ARDUCOPTER, monitor=False) as sim, \
            mavutil_wire(sim.connection) as ours:
        _wait_accepting(real)
        assert_same_scans(real, ours)


def test_arduplane_and_the_plane_table_accept_and_store_every_command_alike(plane_factory):
    plane = plane_factory()
    ours = InProcessWire(MissionServer(ARDUPILOT, VEHICLE, commands=ARDUPLANE_COMMANDS))
    with mavutil_wire(plane.connection) as real:
        _wait_accepting(real)
        assert_same_scans(real, ours)
