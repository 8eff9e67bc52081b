"""Terrain: height grids, DEM tiles and the synthetic environments.

The public face is ``__all__``. The value types and the one bilinear interpolator load with
the package; the readers (tifffile), the exact clearance check (numba kernels) and the
synthetic maps load on first use of one of their names, so that importing a ``Dem`` costs
only numpy.
"""

from __future__ import annotations

import importlib
from typing import Any

from gcs_planner.terrain.dem import (
    Bounds,
    Dem,
    HeightSource,
    Terrain,
    TileSet,
    datum_warning,
    tile_key,
    tile_name,
)
from gcs_planner.terrain.grid import HeightGrid
from gcs_planner.terrain.interp import bilinear

# name -> module, loaded by ``__getattr__`` when the name is first used
_LAZY = {
    "load_dem": "io", "load_tiles": "io", "is_dem_file": "io", "SUFFIXES": "io",
    "PathClearance": "clearance", "LegClearance": "clearance", "segment_clearance": "clearance",
    "leg_clearance": "clearance", "sample_legs": "clearance", "terminal_legs": "clearance",
    "PaperEnvironment": "synthetic", "PAPER_ENVIRONMENTS": "synthetic",
    "paper_dem": "synthetic", "default_dem": "default_tile",
}

__all__ = ["Bounds", "Dem", "HeightGrid", "HeightSource", "Terrain", "TileSet", "bilinear",
           "datum_warning", "tile_key", "tile_name", *_LAZY]


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
