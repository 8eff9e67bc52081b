"""The ``--json`` schemas of terrain: ``terrain info``, ``terrain height``,
``terrain serve``."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from gcs_planner.app.serialize.text import JsonObject

if TYPE_CHECKING:
    from gcs_planner.link.terrain_server import TerrainStats
    from gcs_planner.terrain.dem import Dem, Terrain

__all__ = ["dem_json", "height_json", "served_json"]


def dem_json(dem: Dem) -> JsonObject:
    """One tile (``terrain info``): ``file``, ``cell``, ``rows``, ``cols``, ``bounds``
    (post centres, degrees), ``spacing_deg``, ``spacing_m``, ``resolution``,
    ``height_min_m``/``height_max_m`` (null: all void), ``voids``, ``void_fraction``,
    ``vertical_datum``."""
    import numpy as np

    from gcs_planner.terrain.dem import tile_key, tile_name

    b = dem.bounds
    h = dem.heights
    valid = h[~np.isnan(h)]
    ns_m, ew_m = dem.spacing_m
    key = tile_key((b.south + b.north) / 2, (b.west + b.east) / 2)
    return {
        "file": dem.source,
        "cell": tile_name(int(key[0]), int(key[1])),
        "rows": dem.shape[0],
        "cols": dem.shape[1],
        "bounds": {"south": b.south, "west": b.west, "north": b.north, "east": b.east},
        "spacing_deg": {"lat": dem.dlat, "lon": dem.dlon},
        "spacing_m": {"north_south": ns_m, "east_west": ew_m},
        "resolution": dem.resolution,
        "height_min_m": _finite_or_none(float(valid.min())) if valid.size else None,
        "height_max_m": _finite_or_none(float(valid.max())) if valid.size else None,
        "voids": dem.void_count,
        "void_fraction": dem.void_count / h.size,
        "vertical_datum": dem.vertical_datum,
    }


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


def height_json(terrain: Terrain, lat: float, lon: float) -> JsonObject:
    """``terrain height``: ``lat``, ``lon``, ``height_m`` (null unless ok) and ``status``:
    ``ok``, ``void`` (a hole in the DEM) or ``outside`` (not covered)."""
    height = terrain.height_at(lat, lon)
    if not bool(terrain.contains(lat, lon)):
        status = "outside"
    elif math.isnan(height):
        status = "void"
    else:
        status = "ok"
    return {"lat": lat, "lon": lon, "height_m": height if status == "ok" else None,
            "status": status}


def served_json(stats: TerrainStats) -> JsonObject:
    """``terrain serve``: TERRAIN_REQUESTs heard, TERRAIN_DATA ``sent``, ``blocks``,
    ``unavailable`` in the DEM, and the vehicle's last ``pending``/``loaded`` (null: no
    TERRAIN_REPORT)."""
    return {"command": "terrain serve", "requests": stats.requests, "sent": stats.sent,
            "blocks": stats.blocks, "unavailable": stats.unavailable,
            "pending": stats.pending, "loaded": stats.loaded}
