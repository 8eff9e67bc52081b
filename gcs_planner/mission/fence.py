"""Zones as a vehicle's geofence and rally points as its rally list: the MAVLink items of
MAV_MISSION_TYPE_FENCE and MAV_MISSION_TYPE_RALLY, and back (issue 23 points 4 and 5).

A fence is a list of items, each polygon its vertices in order, every one of them carrying
the polygon's vertex count in param1 (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION/EXCLUSION),
each circle one item with its radius in param1 (MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION/
EXCLUSION); positions in MAV_FRAME_GLOBAL, z unused. A fence holds no names, floors or
ceilings (ArduPilot keeps one altitude limit for the whole fence, FENCE_ALT_MAX), so zones
read back from a vehicle are named by their place in the list and span the whole column.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from gcs_planner.airspace.model import Circle, Keep, Polygon, Zone
from gcs_planner.mission.items import MissionItem, e7_to_deg, lat_to_e7, lon_to_e7

__all__ = ["FENCE", "RALLY", "POLYGON_INCLUSION", "POLYGON_EXCLUSION", "CIRCLE_INCLUSION",
           "CIRCLE_EXCLUSION", "RALLY_POINT", "RallyPoint", "FenceItemError", "fence_items",
           "fence_zones", "rally_items", "rally_points"]

FENCE, RALLY = 1, 2
"""MAV_MISSION_TYPE_FENCE and MAV_MISSION_TYPE_RALLY."""
POLYGON_INCLUSION, POLYGON_EXCLUSION = 5001, 5002
CIRCLE_INCLUSION, CIRCLE_EXCLUSION = 5003, 5004
RALLY_POINT = 5100
_AMSL, _RELATIVE = 0, 3


class FenceItemError(ValueError):
    """A fence or rally list that is not one (``index``: the item at fault)."""

    def __init__(self, message: str, index: int) -> None:
        self.index = index
        super().__init__(message)


@dataclass(frozen=True, slots=True)
class RallyPoint:
    """Where the vehicle may return instead of home: degrees, ``alt_m`` above home
    (``relative``) or AMSL."""

    lat: float
    lon: float
    alt_m: float
    relative: bool = True


def fence_items(zones: Sequence[Zone]) -> list[MissionItem]:
    """The fence items of ``zones`` in order, numbered from 0."""
    items: list[MissionItem] = []
    for zone in zones:
        inside = zone.keep is Keep.IN
        if isinstance(zone.shape, Circle):
            c = zone.shape
            items.append(MissionItem(
                len(items), _AMSL, CIRCLE_INCLUSION if inside else CIRCLE_EXCLUSION,
                param1=c.radius_m, x=lat_to_e7(c.lat), y=lon_to_e7(c.lon), mission_type=FENCE))
            continue
        vertices = zone.shape.vertices
        command = POLYGON_INCLUSION if inside else POLYGON_EXCLUSION
        for lat, lon in vertices:
            items.append(MissionItem(
                len(items), _AMSL, command, param1=float(len(vertices)), x=lat_to_e7(lat),
                y=lon_to_e7(lon), mission_type=FENCE))
    return items


def fence_zones(items: Sequence[MissionItem]) -> tuple[Zone, ...]:
    """The zones of a fence list (``fence N``, N from 1 in list order). Raises
    FenceItemError on an item that is not a fence item or a polygon cut short; a
    MAV_CMD_NAV_FENCE_RETURN_POINT (5000) is skipped, as it bounds nothing."""
    zones: list[Zone] = []
    i = 0
    while i < len(items):
        item = items[i]
        name = f"fence {len(zones) + 1}"
        if item.command == 5000:
            i += 1
            continue
        if item.command in (CIRCLE_INCLUSION, CIRCLE_EXCLUSION):
            if not item.param1 > 0:
                raise FenceItemError(f"item {i}: circle radius {item.param1:g} must be > 0", i)
            keep = Keep.IN if item.command == CIRCLE_INCLUSION else Keep.OUT
            zones.append(Zone(name, keep, Circle(item.lat_deg, item.lon_deg, item.param1)))
            i += 1
            continue
        if item.command not in (POLYGON_INCLUSION, POLYGON_EXCLUSION):
            raise FenceItemError(f"item {i}: command {item.command} is not a fence item", i)
        count = int(item.param1)
        if count < 3 or count != item.param1:
            raise FenceItemError(f"item {i}: polygon vertex count {item.param1:g} must be a "
                                 "whole number >= 3", i)
        run = items[i:i + count]
        if len(run) < count or any(v.command != item.command or v.param1 != item.param1
                                   for v in run):
            raise FenceItemError(f"item {i}: a polygon of {count} vertices is cut short", i)
        keep = Keep.IN if item.command == POLYGON_INCLUSION else Keep.OUT
        zones.append(Zone(name, keep, Polygon(tuple((v.lat_deg, v.lon_deg) for v in run))))
        i += count
    return tuple(zones)


def rally_items(points: Sequence[RallyPoint]) -> list[MissionItem]:
    """The rally items of ``points`` in order, numbered from 0."""
    return [MissionItem(i, _RELATIVE if p.relative else _AMSL, RALLY_POINT, x=lat_to_e7(p.lat),
                        y=lon_to_e7(p.lon), z=p.alt_m, mission_type=RALLY)
            for i, p in enumerate(points)]


def rally_points(items: Sequence[MissionItem]) -> tuple[RallyPoint, ...]:
    """The rally points of a rally list; FenceItemError on an item that is not one."""
    points = []
    for i, item in enumerate(items):
        if item.command != RALLY_POINT or item.frame not in (_AMSL, _RELATIVE):
            raise FenceItemError(f"item {i}: command {item.command} frame {item.frame} is not "
                                 "a rally point (NAV_RALLY_POINT, frame 0 or 3)", i)
        points.append(RallyPoint(e7_to_deg(item.x), e7_to_deg(item.y), item.z,
                                 item.frame == _RELATIVE))
    return tuple(points)
