"""DEM files for the CLI and library users: load one, what its tiles hold (``info``), the
ground height at a point (``height``), and serving it to a vehicle (``serve_terrain``)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.app.vehicle import Connection, VehicleFn, open_vehicle
from gcs_planner.errors import InputError
from gcs_planner.progress import ProgressFn

if TYPE_CHECKING:
    from gcs_planner.link.terrain_server import TerrainServing, TerrainStats
    from gcs_planner.terrain.dem import Terrain

__all__ = ["load_terrain", "info", "height", "serve_terrain"]


def load_terrain(path: Path | None, *, field: str | None = None) -> Terrain | None:
    """The DEM file or folder at ``path`` (None: none given). ``field`` names the option
    that gave it in the InputError of a file that cannot be read."""
    if path is None:
        return None
    from gcs_planner.terrain.io import load_dem

    if field is None:
        return load_dem(path)
    try:
        return load_dem(path)
    except InputError as err:  # names the file; say which option gave it
        raise InputError(err.message, path=err.path, line=err.line, field=field) from None


def info(path: str | Path) -> list[dict[str, Any]]:
    """``serialize.dem_json`` of each tile of the DEM file or folder at ``path``."""
    from gcs_planner.app.serialize import dem_json
    from gcs_planner.terrain.dem import TileSet
    from gcs_planner.terrain.io import load_dem

    terrain = load_dem(path)
    return [dem_json(d) for d in (terrain.tiles if isinstance(terrain, TileSet)
                                  else (terrain,))]


def height(path: str | Path, lat: float, lon: float) -> dict[str, Any]:
    """``serialize.height_json`` of the DEM file or folder at ``path``: the height there
    and whether it is ``ok``, ``void`` or ``outside``."""
    from gcs_planner.app.serialize import height_json
    from gcs_planner.terrain.io import load_dem

    return height_json(load_dem(path), lat, lon)


def serve_terrain(connection: Connection, dem: Path | None = None, *,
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
