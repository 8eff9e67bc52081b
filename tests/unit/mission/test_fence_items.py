"""Zones <-> fence items and rally points <-> rally items (``mission.fence``): round trips
with real geometry, the wire layout ArduPilot expects, and lists refused naming the item."""

from __future__ import annotations

import dataclasses

import pytest

from gcs_planner.airspace.model import Circle, Keep, Polygon, Zone
from gcs_planner.mission.fence import (
    CIRCLE_EXCLUSION,
    CIRCLE_INCLUSION,
    FENCE,
    POLYGON_EXCLUSION,
    POLYGON_INCLUSION,
    RALLY,
    RALLY_POINT,
    FenceItemError,
    RallyPoint,
    fence_items,
    fence_zones,
    rally_items,
    rally_points,
)
from gcs_planner.mission.items import MissionItem

# a site boundary on Faial (Azores) with an airfield circle and a mast polygon inside
SITE = Zone("site", Keep.IN, Polygon(((38.5190, -28.7300), (38.5190, -28.6900),
                                      (38.5420, -28.6900), (38.5420, -28.7300),
                                      (38.5300, -28.7450))))
AIRFIELD = Zone("airfield", Keep.OUT, Circle(38.5200, -28.7155, 750.5))
MAST = Zone("mast", Keep.OUT, Polygon(((38.5301234, -28.7001234), (38.5305678, -28.7001234),
                                       (38.5303456, -28.6995678))))
CORE = Zone("core", Keep.IN, Circle(38.5300, -28.7100, 2000.0))


def test_zones_become_items_numbered_in_order_with_counts_and_radii():
    items = fence_items((SITE, AIRFIELD, MAST))
    assert [i.seq for i in items] == list(range(9))
    assert [i.command for i in items] == [POLYGON_INCLUSION] * 5 + [CIRCLE_EXCLUSION] + [
        POLYGON_EXCLUSION] * 3
    assert [i.param1 for i in items] == [5.0] * 5 + [750.5] + [3.0] * 3
    assert {i.mission_type for i in items} == {FENCE} and {i.frame for i in items} == {0}
    assert (items[6].x, items[6].y) == (385_301_234, -287_001_234)  # degE7, rounded exactly


def test_fence_round_trip_keeps_shapes_and_sides_and_names_by_place():
    got = fence_zones(fence_items((SITE, AIRFIELD, MAST, CORE)))
    assert [z.name for z in got] == ["fence 1", "fence 2", "fence 3", "fence 4"]
    for back, sent in zip(got, (SITE, AIRFIELD, MAST, CORE), strict=True):
        assert back.keep is sent.keep
        assert back.shape == sent.shape  # these degrees are whole degE7: exact
        assert (back.floor_m, back.ceiling_m) == (None, None)


def test_a_return_point_is_skipped():
    items = fence_items((AIRFIELD,))
    ret = MissionItem(0, 0, 5000, x=385_300_000, y=-287_100_000, mission_type=FENCE)
    moved = [ret] + [dataclasses.replace(i, seq=i.seq + 1) for i in items]
    assert fence_zones(moved) == (dataclasses.replace(AIRFIELD, name="fence 1"),)


def test_circle_inclusion_command():
    assert fence_items((CORE,))[0].command == CIRCLE_INCLUSION


def test_a_polygon_cut_short_is_refused_naming_its_first_item():
    items = fence_items((AIRFIELD, MAST))[:3]  # circle, then 2 of the mast's 3 vertices
    with pytest.raises(FenceItemError, match="item 1: a polygon of 3 vertices is cut short"
                       ) as err:
        fence_zones(items)
    assert err.value.index == 1


def test_mixed_vertex_runs_are_refused():
    inc, exc = fence_items((MAST,)), fence_items((dataclasses.replace(MAST, keep=Keep.IN),))
    with pytest.raises(FenceItemError, match="item 0: a polygon of 3 vertices is cut short"):
        fence_zones([inc[0], exc[1], inc[2]])


def test_a_non_fence_command_is_refused_naming_the_item():
    items = fence_items((AIRFIELD,)) + [MissionItem(1, 0, 16, mission_type=FENCE)]
    with pytest.raises(FenceItemError, match="item 1: command 16 is not a fence item"):
        fence_zones(items)


@pytest.mark.parametrize("count, text", [(2.0, "2"), (3.5, "3.5")])
def test_a_bad_vertex_count_is_refused(count, text):
    items = [dataclasses.replace(i, param1=count) for i in fence_items((MAST,))]
    with pytest.raises(FenceItemError, match=f"item 0: polygon vertex count {text} must be"):
        fence_zones(items)


def test_a_circle_without_radius_is_refused():
    items = [dataclasses.replace(fence_items((AIRFIELD,))[0], param1=0.0)]
    with pytest.raises(FenceItemError, match="item 0: circle radius 0 must be > 0"):
        fence_zones(items)


def test_rally_round_trip_relative_and_amsl():
    points = (RallyPoint(38.5250001, -28.7050009, 60.0),
              RallyPoint(38.5350000, -28.7000000, 512.25, relative=False))
    items = rally_items(points)
    assert [(i.seq, i.command, i.frame, i.mission_type) for i in items] == [
        (0, RALLY_POINT, 3, RALLY), (1, RALLY_POINT, 0, RALLY)]
    assert (items[0].x, items[0].y, items[0].z) == (385_250_001, -287_050_009, 60.0)
    assert rally_points(items) == points


def test_a_bad_rally_list_is_refused_naming_the_item():
    items = rally_items((RallyPoint(38.52, -28.70, 50.0),))
    bad = items + [MissionItem(1, 10, RALLY_POINT, x=385_200_000, y=-287_000_000,
                               mission_type=RALLY)]
    with pytest.raises(FenceItemError, match="item 1: command 5100 frame 10 is not a rally "
                       "point") as err:
        rally_points(bad)
    assert err.value.index == 1
