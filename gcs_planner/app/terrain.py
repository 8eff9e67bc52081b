"""DEM files for the CLI and library users: load one, what its tiles hold (``info``), the
ground height at a point (``height``), and serving it to a vehicle (``serve_terrain``)."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.errors import InputError

if TYPE_CHECKING:  # the CLI's parser uses ``DemOption``: this module imports nothing heavy
    from gcs_planner.app.vehicle import Connection, VehicleFn
    from gcs_planner.link.terrain_server import TerrainServing, TerrainStats
    from gcs_planner.progress import ProgressFn
    from gcs_planner.terrain.dem import Terrain
    from gcs_planner.terrain.io import DemPaths
    from gcs_planner.terrain.projected import ProjectedDem

__all__ = ["DemOption", "load_terrain", "info", "height", "projected_json", "serve_terrain"]


class DemOption(argparse.Action):
    """``--dem PATH``, repeatable: once, the path (a file, folder or ``.vrt``); repeated, a
    ``terrain.io.DemFiles`` of every path given, the tiles of one mosaic. Repeating the
    option, not splitting one value on commas, keeps any file name (commas included) valid
    and lets the shell's globbing be written ``--dem a.tif --dem b.tif``."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: str | Sequence[Any] | None, option_string: str | None = None
                 ) -> None:
        path = Path(str(values))
        given = getattr(namespace, self.dest, None)
        if given is None:
            setattr(namespace, self.dest, path)
        else:
            from gcs_planner.terrain.io import DemFiles

            before = tuple(given) if isinstance(given, tuple) else (given,)
            setattr(namespace, self.dest, DemFiles(dict.fromkeys((*before, path))))


def load_terrain(path: DemPaths | None, *, field: str | None = None) -> Terrain | None:
    """The DEM file, folder or list of them at ``path`` (None: none given). ``field`` names
    the option that gave it in the InputError of a file that cannot be read."""
    if path is None:
        return None
    from gcs_planner.terrain.io import load_dem

    if field is None:
        return load_dem(path)
    try:
        return load_dem(path)
    except InputError as err:  # names the file; say which option gave it
        raise InputError(err.message, path=err.path, line=err.line, field=field) from None


def info(path: DemPaths) -> list[dict[str, Any]]:
    """``serialize.dem_json`` of each tile of the DEM file or folder at ``path``, or
    :func:`projected_json` of a projected DEM."""
    from gcs_planner.app.serialize import dem_json
    from gcs_planner.terrain.dem import TileSet
    from gcs_planner.terrain.io import load_dem
    from gcs_planner.terrain.projected import ProjectedDem

    terrain = load_dem(path)
    if isinstance(terrain, ProjectedDem):
        return [projected_json(terrain)]
    return [dem_json(d) for d in (terrain.tiles if isinstance(terrain, TileSet)
                                  else (terrain,))]


def projected_json(dem: ProjectedDem) -> dict[str, Any]:
    """One projected DEM (``terrain info``): ``file``; ``crs`` with ``epsg`` (the code the file
    states, null for a user-defined CRS), ``identified_epsg`` (the EPSG CRS PROJ finds it
    equal to, or null), ``name``, ``unit`` and ``unit_m`` (metres per grid unit); ``rows``,
    ``cols``; ``bounds`` (lat/lon box of the post centres, degrees, on the CRS's own datum);
    ``grid_extent`` (x/y of the outer post centres, grid units); ``spacing_grid`` (``dx``,
    ``dy``, grid units); ``spacing_m``; ``resolution``; ``height_min_m``/``height_max_m``
    (null: all NODATA); ``voids`` (NODATA posts) and ``void_fraction``; ``vertical_datum``;
    for a mosaic (``terrain.mosaic``) also ``tiles`` (its files) and ``uncovered`` (posts no
    tile gives, counted in ``voids`` too)."""
    import numpy as np

    from gcs_planner.terrain.mosaic import ProjectedMosaic

    crs, h = dem.crs, dem.heights
    stated = crs.to_json_dict().get("id") or {}
    valid = h[~np.isnan(h)]
    ns_m, ew_m = dem.spacing_m
    rows, cols = dem.shape
    b = dem.bounds
    mosaic = ({"tiles": list(dem.tiles), "uncovered": int(np.count_nonzero(~dem.covered))}
              if isinstance(dem, ProjectedMosaic) else {})
    return {
        "file": dem.source,
        "crs": {"epsg": int(stated["code"]) if stated.get("authority") == "EPSG" else None,
                "identified_epsg": crs.to_epsg(), "name": crs.name,
                "unit": crs.axis_info[0].unit_name, "unit_m": dem.unit_m},
        "rows": rows,
        "cols": cols,
        "bounds": {"south": b.south, "west": b.west, "north": b.north, "east": b.east},
        "grid_extent": {"x_min": dem.x0, "x_max": dem.x0 + (cols - 1) * dem.dx,
                        "y_min": dem.y0 - (rows - 1) * dem.dy, "y_max": dem.y0},
        "spacing_grid": {"dx": dem.dx, "dy": dem.dy},
        "spacing_m": {"north_south": ns_m, "east_west": ew_m},
        "resolution": dem.resolution,
        "height_min_m": float(valid.min()) if valid.size else None,
        "height_max_m": float(valid.max()) if valid.size else None,
        "voids": dem.void_count,
        "void_fraction": dem.void_count / h.size,
        "vertical_datum": dem.vertical_datum,
        **mosaic,
    }


def height(path: DemPaths, lat: float, lon: float) -> dict[str, Any]:
    """``serialize.height_json`` of the DEM file or folder at ``path``: the height there
    and whether it is ``ok``, ``void`` or ``outside``."""
    from gcs_planner.app.serialize import height_json
    from gcs_planner.terrain.io import load_dem

    return height_json(load_dem(path), lat, lon)


def serve_terrain(connection: Connection, dem: DemPaths | None = None, *,
                  duration_s: float | None = None, on_vehicle: VehicleFn | None = None,
                  warn: Callable[[str], None] | None = None,
                  progress: ProgressFn | None = None) -> TerrainStats:
    """Serve ``dem`` (default: the embedded default tile) to the vehicle's terrain requests
    until ``duration_s`` passes or Ctrl-C, which is this command's normal end; returns what
    was served. For a vehicle flown from another ground station (QGroundControl serves no
    terrain): connect to a second port of the vehicle or of a router beside it.

    ``progress`` hears the counts every half second (stage ``terrain``: blocks sent of the
    blocks asked for, the vehicle's last TERRAIN_REPORT in ``info``).
    """
    import threading

    from gcs_planner.app.vehicle import open_vehicle
    from gcs_planner.progress import ProgressEvent, report
    from gcs_planner.terrain.default_tile import default_dem

    terrain = load_terrain(dem, field="dem")
    running: list[TerrainServing] = []
    with open_vehicle(connection, on_vehicle=on_vehicle, warn=warn, on_terrain=running.append,
                      terrain=default_dem() if terrain is None else terrain) as link:
        end = None if duration_s is None else link.clock() + duration_s
        pause = threading.Event()
        try:
            while end is None or link.clock() < end:
                link.check_alive()
                s = running[0].stats()
                vehicle = ("no TERRAIN_REPORT yet" if s.pending is None
                           else f"vehicle: {s.pending} pending, {s.loaded} loaded")
                report(progress, ProgressEvent("terrain", s.sent, s.sent + s.queued,
                                               info=vehicle))
                pause.wait(0.5)
        except KeyboardInterrupt:
            pass
        return running[0].stats()
