"""GeoJSON export (RFC 7946): the flight track as a LineString, the items as Points."""

from __future__ import annotations

import json
import math
import os
from typing import Any

import numpy as np

from gcs_planner.fileio import write_text_atomic
from gcs_planner.mission.builder import HeightSource
from gcs_planner.mission.commands import command_name, frame_name
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Mission
from gcs_planner.mission.track import flight_track, item_alt_amsl

__all__ = ["mission_to_geojson", "format_geojson", "save_geojson"]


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
    amsl = item_alt_amsl(item, mission.home, terrain)
    agl = _agl(terrain, [item.lat_deg], [item.lon_deg], [amsl])[0]
    props = {"seq": item.seq, "command": item.command, "command_name": command_name(item.command),
             "frame": item.frame, "frame_name": frame_name(item.frame), "z": item.z,
             "params": [_num(p) for p in item.params], "alt_amsl_m": _num(amsl), "agl_m": agl}
    # GeoJSON positions are [lon, lat, alt]; the third value is AMSL when we know it.
    coords = [item.lon_deg, item.lat_deg] + ([] if math.isnan(amsl) else [round(amsl, 3)])
    return {"type": "Feature", "geometry": {"type": "Point", "coordinates": coords},
            "properties": props}


def mission_to_geojson(mission: Mission, terrain: HeightSource | None = None) -> dict[str, Any]:
    """A FeatureCollection: the track (LineString, with AMSL and AGL per vertex) and each
    positional item with a real position (Point). AGL is null without ``terrain``.
    """
    track = flight_track(mission, terrain)
    lat = [p.lat_deg for p in track]
    lon = [p.lon_deg for p in track]
    alt = [p.alt_amsl_m for p in track]
    line = {"type": "Feature",
            "geometry": {"type": "LineString",
                         "coordinates": [[lo, la] + ([] if math.isnan(a) else [round(a, 3)])
                                         for la, lo, a in zip(lat, lon, alt, strict=True)]},
            "properties": {"name": "track", "seq": [p.seq for p in track],
                           "alt_amsl_m": [_num(a) for a in alt],
                           "agl_m": _agl(terrain, lat, lon, alt)}}
    points = [_item_feature(item, mission, terrain) for item in mission.positional_items
              if not (item.x == 0 and item.y == 0)]
    features = ([line] if len(track) >= 2 else []) + points
    return {"type": "FeatureCollection", "features": features}


def format_geojson(mission: Mission, terrain: HeightSource | None = None) -> str:
    """GeoJSON text (strict JSON: unknown values are null)."""
    return json.dumps(mission_to_geojson(mission, terrain), indent=1, allow_nan=False) + "\n"


def save_geojson(mission: Mission, path: str | os.PathLike[str],
                 terrain: HeightSource | None = None) -> None:
    """Write the GeoJSON export atomically."""
    write_text_atomic(path, format_geojson(mission, terrain))
