"""GeoJSON export (RFC 7946): the flight track as a LineString, the items as Points.

Positions are 2-D ``[lon, lat]``: RFC 7946 makes a third coordinate the height above the WGS84
ellipsoid, and ours are AMSL (tens of metres apart, the geoid offset), so heights travel as
properties instead: the LineString has per-vertex ``alt_amsl_m`` and ``agl_m`` arrays, each
Point its ``alt_amsl_m`` and ``agl_m`` (AGL null without a DEM or over a void). ``seq`` is the
wire seq (ArduPilot: home is 0, items from 1).

Every feature says what it is in ``properties.kind``: ``track``, ``item``, ``zone`` (a fence
zone: a Polygon with a closed ring, or a circle as a Point with ``radius_m``, plus ``name``,
``keep`` and any ``floor_m``/``ceiling_m``/``alt_ref``, as ``airspace.parse`` reads zones) or
``rally`` (a Point with ``alt_m`` and ``relative``: above home, else AMSL).

Export only: only positional items become Points, so items without a position (speed changes,
RTL, jumps), the firmware, autocontinue and the .plan header are not in the file, and a
mission read back from it would not be the mission written. Readers refuse it (``EXPORT_ONLY``).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from gcs_planner.airspace.model import Circle, Zone
from gcs_planner.fileio import write_text_atomic
from gcs_planner.mission.commands import command_name, frame_name
from gcs_planner.mission.fence import RallyPoint
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Mission
from gcs_planner.mission.track import flight_track, item_alt_amsl
from gcs_planner.terrain.dem import HeightSource
from gcs_planner.vehicles.lookup import profile_for

__all__ = ["mission_to_geojson", "format_geojson", "save_geojson", "EXPORT_ONLY",
           "zone_feature", "rally_feature", "zones_to_geojson"]

EXPORT_ONLY = "GeoJSON is export-only: convert from .waypoints or .plan"
"""The error for a GeoJSON file given where a mission is read."""


def _num(value: float) -> float | None:
    return None if math.isnan(value) else round(value, 3)


def _agl(terrain: HeightSource | None, lat: list[float], lon: list[float],
         alt: list[float]) -> list[float | None]:
    if terrain is None or not lat:
        return [None] * len(lat)
    ground = np.asarray(terrain.height(np.array(lat), np.array(lon)), dtype=np.float64)
    return [_num(a - g) for a, g in zip(alt, ground.tolist(), strict=True)]


def _item_feature(item: MissionItem, mission: Mission, terrain: HeightSource | None
                  ) -> dict[str, Any]:
    offset = profile_for(mission.firmware, mission.vehicle_type).seq_offset
    amsl = item_alt_amsl(item, mission.home, terrain, seq_offset=offset)
    agl = None
    if terrain is not None:
        agl = _num(amsl - terrain.height_at(item.lat_deg, item.lon_deg))
    props = {"kind": "item", "seq": item.seq + offset, "command": item.command,
             "command_name": command_name(item.command), "frame": item.frame,
             "frame_name": frame_name(item.frame), "z": item.z,
             "params": [_num(p) for p in item.params], "alt_amsl_m": _num(amsl), "agl_m": agl}
    return {"type": "Feature",
            "geometry": {"type": "Point", "coordinates": [item.lon_deg, item.lat_deg]},
            "properties": props}


def mission_to_geojson(mission: Mission, terrain: HeightSource | None = None) -> dict[str, Any]:
    """A FeatureCollection: the track (LineString) and each positional item with a real
    position (Point), all 2-D; AMSL and AGL heights are properties, AGL null without
    ``terrain``.
    """
    track = flight_track(mission, terrain)
    lat = [p.lat_deg for p in track]
    lon = [p.lon_deg for p in track]
    alt = [p.alt_amsl_m for p in track]
    line = {"type": "Feature",
            "geometry": {"type": "LineString",
                         "coordinates": [[lo, la] for la, lo in zip(lat, lon, strict=True)]},
            "properties": {"kind": "track", "name": "track", "seq": [p.wire_seq for p in track],
                           "alt_amsl_m": [_num(a) for a in alt],
                           "agl_m": _agl(terrain, lat, lon, alt)}}
    points = [_item_feature(item, mission, terrain) for item in mission.positional_items
              if not (item.x == 0 and item.y == 0)]
    features = ([line] if len(track) >= 2 else []) + points
    features += [zone_feature(zone) for zone in mission.fence]
    features += [rally_feature(point, i) for i, point in enumerate(mission.rally)]
    return {"type": "FeatureCollection", "features": features}


def zone_feature(zone: Zone) -> dict[str, Any]:
    """A zone as ``airspace.parse`` reads it back: a Polygon (the ring closed, vertices in
    the zone's order) or a Point with ``radius_m``; the vertical keys only when set."""
    props: dict[str, Any] = {"kind": "zone", "name": zone.name, "keep": str(zone.keep)}
    if zone.vertical:
        props.update({k: v for k, v in (("floor_m", zone.floor_m),
                                        ("ceiling_m", zone.ceiling_m)) if v is not None},
                     alt_ref=str(zone.alt_ref))
    geometry: dict[str, Any]
    if isinstance(zone.shape, Circle):
        props["radius_m"] = zone.shape.radius_m
        geometry = {"type": "Point", "coordinates": [zone.shape.lon, zone.shape.lat]}
    else:
        ring = [[lon, lat] for lat, lon in zone.shape.vertices]
        geometry = {"type": "Polygon", "coordinates": [[*ring, ring[0]]]}
    return {"type": "Feature", "geometry": geometry, "properties": props}


def rally_feature(point: RallyPoint, index: int) -> dict[str, Any]:
    """Rally point ``index`` (from 0) as a Point named ``rally <index + 1>``."""
    return {"type": "Feature", "geometry": {"type": "Point", "coordinates": [point.lon,
                                                                             point.lat]},
            "properties": {"kind": "rally", "name": f"rally {index + 1}",
                           "alt_m": point.alt_m, "relative": point.relative}}


def zones_to_geojson(zones: Sequence[Zone]) -> dict[str, Any]:
    """A FeatureCollection of ``zones`` only: a zones file for ``[airspace] geojson``."""
    return {"type": "FeatureCollection", "features": [zone_feature(z) for z in zones]}


def format_geojson(mission: Mission, terrain: HeightSource | None = None) -> str:
    """GeoJSON text (strict JSON: unknown values are null)."""
    return json.dumps(mission_to_geojson(mission, terrain), indent=1, allow_nan=False) + "\n"


def save_geojson(mission: Mission, path: str | os.PathLike[str],
                 terrain: HeightSource | None = None) -> None:
    """Write the GeoJSON export atomically."""
    write_text_atomic(path, format_geojson(mission, terrain))
