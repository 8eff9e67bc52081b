"""MissionItem: exact degE7 encoding, validation at the door, MISSION_ITEM_INT fields."""

from __future__ import annotations

import math
import os

import pytest

from gcs_planner.mission.commands import command_name, has_location
from gcs_planner.mission.items import (
    INT_FIELDS,
    ItemValueError,
    MissionItem,
    lat_to_e7,
    lon_to_e7,
    sanitize_params,
)


def test_degE7_rounds_instead_of_truncating():
    # int() would give 465191233 (the float product is 465191233.99999994).
    assert lat_to_e7(46.5191234) == 465191234
    assert lat_to_e7(-33.8688197) == -338688197
    assert lon_to_e7(-0.00000005) in (0, -1)  # half-way rounds, never truncates toward 0
    assert lat_to_e7(90.0) == 900_000_000 and lon_to_e7(-180.0) == -1_800_000_000


@pytest.mark.parametrize("lat", [95.0, -90.0000001, math.nan, math.inf])
def test_latitude_outside_range_is_rejected_by_name(lat):
    with pytest.raises(ItemValueError, match="latitude") as info:
        lat_to_e7(lat)
    assert info.value.field == "latitude"


def test_item_rejects_superseded_and_unknown_frames():
    with pytest.raises(ItemValueError, match="unsupported frame 6"):
        MissionItem(seq=0, frame=6, command=16)
    with pytest.raises(ItemValueError, match="unsupported frame 1 .LOCAL_NED"):
        MissionItem(seq=0, frame=1, command=16)


def test_nan_is_allowed_only_where_the_autopilot_accepts_it():
    MissionItem(seq=0, frame=0, command=16, param4=math.nan, x=1, y=1, z=10.0)
    with pytest.raises(ItemValueError, match="param1"):
        MissionItem(seq=0, frame=0, command=16, param1=math.nan)
    with pytest.raises(ItemValueError, match="z must be finite"):
        MissionItem(seq=0, frame=0, command=16, z=math.nan)
    assert sanitize_params(178, (1.0, math.nan, -1.0, math.nan)) == (1.0, 0.0, -1.0, 0.0)
    assert math.isnan(sanitize_params(85, (0.0, 0.0, math.nan, math.nan))[2])


def test_position_and_int32_ranges_are_checked():
    with pytest.raises(ItemValueError, match="x 900000001 outside"):
        MissionItem(seq=0, frame=0, command=16, x=900_000_001)
    MissionItem(seq=0, frame=2, command=183, x=2**31 - 1)  # raw param5 of a DO_ item
    with pytest.raises(ItemValueError, match="x 2147483648 outside"):
        MissionItem(seq=0, frame=2, command=183, x=2**31)
    with pytest.raises(ItemValueError, match="x must be an integer"):
        MissionItem(seq=0, frame=0, command=16, x=46.5)  # type: ignore[arg-type]


def test_int_fields_round_trip_and_canonicalize_superseded_frames():
    item = MissionItem(seq=3, frame=3, command=16, param2=2.0, param4=math.nan,
                       x=465191234, y=65674567, z=45.0)
    fields = item.to_int_fields()
    assert tuple(fields) == INT_FIELDS
    assert isinstance(fields["x"], int) and isinstance(fields["y"], int)
    back = MissionItem.from_int_fields({**fields, "frame": 6, "target_system": 1})
    assert back.frame == 3 and back.x == item.x and math.isnan(back.param4)


def test_int_fields_pack_into_a_pymavlink_mission_item_int():
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink.dialects.v20 import common as mavlink

    item = MissionItem(seq=1, frame=0, command=16, x=-338688197, y=1512092955, z=470.5)
    msg = mavlink.MAVLink_mission_item_int_message(1, 1, **item.to_int_fields())
    decoded = mavlink.MAVLink(None).decode(bytearray(msg.pack(mavlink.MAVLink(None))))
    assert MissionItem.from_int_fields(decoded.to_dict()) == item


def test_command_table_agrees_with_pymavlink_has_location():
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink.dialects.v20 import common as mavlink

    from gcs_planner.mission import commands

    for command, (name, located) in commands._COMMANDS.items():
        entry = mavlink.enums["MAV_CMD"][command]
        assert entry.name == f"MAV_CMD_{name}"
        assert bool(entry.has_location) == located, name
    assert command_name(31337) == "CMD_31337"
    assert has_location(31337, 3) and not has_location(31337, 2)


def test_wire_float_is_the_float32_range_and_names_the_field():
    from gcs_planner.mission.items import FLOAT32_MAX, wire_float

    assert FLOAT32_MAX == 3.4028234663852886e38
    assert wire_float("z", FLOAT32_MAX) == FLOAT32_MAX and wire_float("z", -FLOAT32_MAX)
    assert math.isnan(wire_float("param4", math.nan, nan_ok=True))
    for value in (3.41e38, -1e39, 1e300):
        with pytest.raises(ItemValueError, match=r"does not fit the wire's float32 "
                           r"\(\|value\| <= 3.402823e\+38\)") as info:
            wire_float("param2", value)
        assert info.value.field == "param2" and str(info.value).startswith("param2 ")
    for value in (math.inf, -math.inf, math.nan):
        with pytest.raises(ItemValueError, match="param1 must be finite here"):
            wire_float("param1", value)
    with pytest.raises(ItemValueError, match="z must be a number, got True"):
        wire_float("z", True)


def test_items_refuse_what_mission_item_int_cannot_pack():
    os.environ.setdefault("MAVLINK20", "1")
    from pymavlink.dialects.v20 import common as mavlink

    with pytest.raises(ItemValueError, match="z 1e\\+39 does not fit") as info:
        MissionItem(seq=0, frame=0, command=16, x=1, y=1, z=1e39)
    assert info.value.field == "z"
    with pytest.raises(ItemValueError, match="param3 1e\\+300 does not fit"):
        MissionItem(seq=0, frame=2, command=178, param3=1e300)
    # The largest accepted values do pack.
    item = MissionItem(seq=0, frame=2, command=178, param1=3.4028235e38, x=2**31 - 1,
                       z=-3.4028235e38)
    mavlink.MAVLink_mission_item_int_message(1, 1, **item.to_int_fields()).pack(
        mavlink.MAVLink(None))


def test_wire_int32_rounds_and_refuses_outside_int32():
    from gcs_planner.mission.items import wire_int32

    assert wire_int32("x", 2147483646.6) == 2**31 - 1 and wire_int32("y", -2.5) == -2
    for value in (2147483647.5, -2147483649.0, 1e300):
        with pytest.raises(ItemValueError, match="x .* outside int32") as info:
            wire_int32("x", value)
        assert info.value.field == "x"
    with pytest.raises(ItemValueError, match="y must be finite"):
        wire_int32("y", math.nan)
