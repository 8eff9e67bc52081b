"""The wire lists a firmware expects (mission.wire): ArduPilot (home at 0) and PX4, inverse,
read-back diff."""

from __future__ import annotations

import dataclasses
import math

import pytest
from mission_samples import HOME, assert_missions_equal, sample_mission

from gcs_planner.errors import InputError
from gcs_planner.mission import (
    Firmware,
    Mission,
    MissionItem,
    diff_items,
    from_vehicle_items,
    mission_warnings,
    to_vehicle_items,
)
from gcs_planner.vehicles import PROFILES


def _with_jump(firmware: Firmware) -> Mission:
    base = sample_mission(firmware)
    jump = MissionItem(len(base.items), 2, 177, param1=2.0, param2=1.0)
    return dataclasses.replace(base, items=(*base.items, jump))


def test_ardupilot_gets_home_at_seq_0_and_shifted_jumps():
    mission = _with_jump(Firmware.ARDUPILOT)
    wire = to_vehicle_items(mission)
    assert len(wire) == len(mission.items) + 1
    assert (wire[0].command, wire[0].frame, wire[0].x, wire[0].z) == (16, 0, HOME.lat_e7, 412.0)
    assert [i.seq for i in wire] == list(range(len(wire)))
    assert [i.current for i in wire] == [1] + [0] * (len(wire) - 1)
    assert wire[-1].param1 == 3.0


def test_px4_has_no_home_item_and_commands_in_mission_frame():
    base = _with_jump(Firmware.PX4)
    items = list(base.items)
    items[1] = dataclasses.replace(items[1], frame=3)  # a DO_ item in a global frame
    wire = to_vehicle_items(dataclasses.replace(base, items=tuple(items)))
    assert len(wire) == len(base.items) and wire[0].command == 22 and wire[0].current == 1
    assert wire[1].frame == 2 and wire[-1].param1 == 2.0


@pytest.mark.parametrize("firmware", list(Firmware))
def test_vehicle_items_invert_exactly(firmware):
    mission = _with_jump(firmware)
    # PX4 and generic vehicles do not store home: the link takes it from HOME_POSITION.
    home = mission.home if not PROFILES[firmware].home_item else None
    back = from_vehicle_items(to_vehicle_items(mission), firmware=firmware, home=home,
                              cruise_speed_m_s=mission.cruise_speed_m_s,
                              hover_speed_m_s=mission.hover_speed_m_s)
    assert_missions_equal(mission, back)


def test_px4_rejects_the_terrain_frame_on_upload():
    base = sample_mission(Firmware.PX4)
    items = list(base.items)
    items[2] = dataclasses.replace(items[2], frame=10)
    bad = dataclasses.replace(base, items=tuple(items))
    with pytest.raises(InputError, match="PX4 does not accept frame 10"):
        to_vehicle_items(bad)
    assert any("not accepted by PX4" in w for w in mission_warnings(bad))


def test_diff_items_uses_firmware_tolerances():
    wire = to_vehicle_items(sample_mission())
    # ArduPilot: altitude back in centimetres, NaN yaw back as 0, autocontinue not stored,
    # DO_ items downloaded in frame 0, seq 0 replaced by the real home.
    got = [dataclasses.replace(i, z=round(i.z, 2),
                               param4=0.0 if math.isnan(i.param4) else i.param4,
                               frame=i.frame if i.positional else 0)
           for i in wire]
    got[0] = dataclasses.replace(got[0], x=got[0].x + 5)
    assert diff_items(wire, got, Firmware.ARDUPILOT) == []
    got[3] = dataclasses.replace(got[3], x=got[3].x + 1)
    assert diff_items(wire, got, Firmware.ARDUPILOT) == [
        f"item 3: x {wire[3].x} != {wire[3].x + 1}"]
    assert diff_items(wire, got[:-1], Firmware.ARDUPILOT) == [
        f"count {len(wire)} sent, {len(wire) - 1} read back"]
    px4 = to_vehicle_items(sample_mission(Firmware.PX4))
    moved = [dataclasses.replace(i, z=i.z + 0.01) for i in px4]
    assert any("z" in d for d in diff_items(px4, moved, Firmware.PX4))


def test_warnings_name_terrain_frame_and_missing_takeoff():
    base = sample_mission()
    terrain_items = tuple(dataclasses.replace(i, frame=10) if i.command == 16 else i
                          for i in base.items)
    warnings = mission_warnings(dataclasses.replace(base, items=terrain_items))
    assert any("own terrain data" in w for w in warnings)
    no_takeoff = tuple(dataclasses.replace(i, seq=i.seq - 1) for i in base.items[1:])
    assert any("NAV_TAKEOFF" in w for w in
               mission_warnings(dataclasses.replace(base, items=no_takeoff)))


def test_seq_offset_is_the_wire_seq_of_the_first_item():
    assert PROFILES[Firmware.ARDUPILOT].seq_offset == 1
    assert PROFILES[Firmware.PX4].seq_offset == 0
    for firmware in Firmware:
        mission = sample_mission(firmware)
        wire = to_vehicle_items(mission)
        offset = PROFILES[firmware].seq_offset
        assert [w.command for w in wire[offset:]] == [i.command for i in mission.items]


def _with_frame(mission, frame, indices=None):
    items = tuple(dataclasses.replace(i, frame=frame)
                  if i.positional and (indices is None or i.seq in indices) else i
                  for i in mission.items)
    return dataclasses.replace(mission, items=items)


def test_identical_warnings_collapse_into_one_line_of_wire_seqs():
    # takeoff 0, speed 1, waypoints 2-5, land 6 -> wire 1, (2), 3-7 on ArduPilot
    warnings = mission_warnings(_with_frame(sample_mission(), 10))
    terrain = [w for w in warnings if "terrain frame" in w]
    assert len(terrain) == 1
    assert terrain[0].startswith("items 1, 3-7: terrain frame: the vehicle flies above its own")


def test_a_single_warning_names_the_item_by_wire_seq():
    one = mission_warnings(_with_frame(sample_mission(), 10, {2}))
    assert one == ("item 3 NAV_WAYPOINT: terrain frame: the vehicle flies above its own terrain "
                   "database, not our DEM; upload and fly serve it our DEM, and fly starts only "
                   "once it is loaded",)
    px4 = mission_warnings(_with_frame(sample_mission(Firmware.PX4), 10, {2}))
    assert px4 == ("item 2 NAV_WAYPOINT: frame 10 is not accepted by PX4 for a position",)


def test_upload_frame_error_names_the_wire_seq():
    with pytest.raises(InputError, match=r"ARDUPILOT does not accept frame 2 .*\(item 3\)"):
        to_vehicle_items(_with_frame(sample_mission(), 2, {2}))
    with pytest.raises(InputError, match=r"PX4 does not accept frame 10 .*\(item 2\)"):
        to_vehicle_items(_with_frame(sample_mission(Firmware.PX4), 10, {2}))
