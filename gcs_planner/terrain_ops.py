"""DEM files for the CLI and library users: what a tile holds (``info``) and the ground
height at a point (``height``), as JSON-ready dicts."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from gcs_planner.terrain.dem import Dem, TileSet, tile_key, tile_name
from gcs_planner.terrain.io import load_dem

__all__ = ["dem_summary", "height_answer", "info", "height"]


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


def dem_summary(dem: Dem) -> dict[str, Any]:
    """JSON-ready facts about one tile (bounds are post centres, degrees; spacing metres)."""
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


def height_answer(terrain: Dem | TileSet, lat: float, lon: float) -> dict[str, Any]:
    """``{"lat", "lon", "height_m", "status"}`` with status ``ok``, ``void`` or ``outside``."""
    height = terrain.height_at(lat, lon)
    if not bool(terrain.contains(lat, lon)):
        status = "outside"
    elif math.isnan(height):
        status = "void"
    else:
        status = "ok"
    return {"lat": lat, "lon": lon, "height_m": height if status == "ok" else None,
            "status": status}


def info(path: str | Path) -> list[dict[str, Any]]:
    """``dem_summary`` of each tile of the DEM file or folder at ``path``."""
    terrain = load_dem(path)
    return [dem_summary(d) for d in (terrain.tiles if isinstance(terrain, TileSet)
                                     else (terrain,))]


def height(path: str | Path, lat: float, lon: float) -> dict[str, Any]:
    """``height_answer`` of the DEM file or folder at ``path``."""
    return height_answer(load_dem(path), lat, lon)
