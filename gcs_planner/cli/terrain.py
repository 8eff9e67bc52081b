"""``gcs-planner terrain``: look inside DEM files (``info``), query a height (``height``) and
serve a DEM to a vehicle over MAVLink (``serve``)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.app.terrain import DemOption
from gcs_planner.cli.args import SECONDS, float_in
from gcs_planner.cli.link import connection, connection_args
from gcs_planner.cli.ui import Ui, stage_progress

if TYPE_CHECKING:  # rich and the app load when a command runs
    from rich.table import Table

    from gcs_planner.app import TerrainStats, Vehicle

__all__ = ["register", "info_table", "tiles_table", "served_line", "crs_label"]

LATITUDE = float_in(-90.0, 90.0, what="a latitude in degrees")
LONGITUDE = float_in(-180.0, 180.0, what="a longitude in degrees")
EXIT_OK, EXIT_NO_HEIGHT = 0, 1  # no height at the point: a failed lookup, not bad input


def _metres(value: float | None) -> str:
    return "-" if value is None else f"{value:.0f}"


def _rows(s: dict[str, Any]) -> list[tuple[str, str]]:
    b, sp, deg = s["bounds"], s["spacing_m"], s["spacing_deg"]
    return [
        ("file", s["file"]),
        ("cell", s["cell"]),
        ("size", f"{s['rows']} rows x {s['cols']} columns"),
        ("latitude", f"{b['south']:.6f} .. {b['north']:.6f} (post centres)"),
        ("longitude", f"{b['west']:.6f} .. {b['east']:.6f} (post centres)"),
        ("spacing", f"{deg['lat'] * 3600:.4g}\" x {deg['lon'] * 3600:.4g}\" = "
                    f"{sp['north_south']:.1f} m N-S x {sp['east_west']:.1f} m E-W"),
        ("resolution", s["resolution"]),
        ("height", f"{_metres(s['height_min_m'])} .. {_metres(s['height_max_m'])} m"),
        ("voids", f"{s['voids']} ({100 * s['void_fraction']:.2f} %)"),
        ("vertical datum", s["vertical_datum"]),
    ]


def crs_label(crs: dict[str, Any]) -> str:
    """'EPSG:32633 WGS 84 / UTM zone 33N', or a user-defined CRS's name (and the EPSG CRS
    PROJ finds it equal to)."""
    if crs["epsg"] is not None:
        return f"EPSG:{crs['epsg']} {crs['name']}"
    same = (f"; PROJ finds it equal to EPSG:{crs['identified_epsg']}"
            if crs["identified_epsg"] else "")
    return f"{crs['name']} (user-defined in the file{same})"


def _projected_rows(s: dict[str, Any]) -> list[tuple[str, str]]:
    b, g, sp, grid = s["bounds"], s["grid_extent"], s["spacing_m"], s["spacing_grid"]
    unit = s["crs"]["unit"]
    return [
        ("file", s["file"]),
        ("CRS", crs_label(s["crs"])),
        ("size", f"{s['rows']} rows x {s['cols']} columns"),
        ("grid x", f"{g['x_min']:.3f} .. {g['x_max']:.3f} {unit} (post centres)"),
        ("grid y", f"{g['y_min']:.3f} .. {g['y_max']:.3f} {unit} (post centres)"),
        ("latitude", f"{b['south']:.7f} .. {b['north']:.7f}"),
        ("longitude", f"{b['west']:.7f} .. {b['east']:.7f}"),
        ("pixel size", f"{grid['dx']:g} x {grid['dy']:g} {unit} = {sp['east_west']:.3f} m E-W "
                       f"x {sp['north_south']:.3f} m N-S"),
        ("resolution", s["resolution"]),
        ("height", f"{_metres(s['height_min_m'])} .. {_metres(s['height_max_m'])} m"),
        ("NODATA", f"{s['voids']} posts ({100 * s['void_fraction']:.2f} %)"),
        ("vertical datum", s["vertical_datum"]),
    ]


def info_table(summary: dict[str, Any]) -> Table:
    """One tile as a two-column table (of ``serialize.dem_json``, or ``app.terrain.
    projected_json`` for a projected DEM): where it is, how fine, heights, voids, datum."""
    from rich.table import Table

    projected = "crs" in summary
    table = Table(title="projected DEM" if projected else "DEM tile", show_header=False)
    table.add_column("field", style="bold")
    table.add_column("value", overflow="fold")
    for name, value in (_projected_rows(summary) if projected else _rows(summary)):
        table.add_row(name, value)
    return table


def tiles_table(summaries: list[dict[str, Any]]) -> Table:
    """A tile set: one row per tile (cell, size, spacing, heights, voids, datum)."""
    from rich.table import Table

    table = Table(title=f"{len(summaries)} DEM tiles")
    for name in ("cell", "file", "size", "spacing (m)", "height (m)", "voids", "datum"):
        table.add_column(name, justify="left" if name in ("cell", "file", "datum") else "right")
    for s in summaries:
        sp = s["spacing_m"]
        table.add_row(
            s["cell"], s["file"].rsplit("/", 1)[-1], f"{s['rows']}x{s['cols']}",
            f"{sp['north_south']:.1f} x {sp['east_west']:.1f}",
            f"{_metres(s['height_min_m'])}..{_metres(s['height_max_m'])}", str(s["voids"]),
            s["vertical_datum"],
        )
    return table


def _info(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.terrain import info

    summaries = info(args.file)
    if args.json:
        data: Any = summaries if len(summaries) > 1 else summaries[0]
        ui.print_json(data)
    elif len(summaries) == 1:
        ui.out.print(info_table(summaries[0]))
    else:
        ui.out.print(tiles_table(summaries))
    return EXIT_OK


def _height(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.terrain import height

    answer = height(args.file, args.lat, args.lon)
    if args.json:
        ui.print_json(answer)
    elif answer["status"] == "ok":
        ui.out.print(f"{answer['height_m']:.1f} m")
    elif answer["status"] == "void":
        ui.out.print(f"void: no height at {args.lat}, {args.lon} (void in the DEM)")
    else:
        ui.out.print(f"outside: {args.lat}, {args.lon} is not covered by {args.file}")
    return EXIT_OK if answer["status"] == "ok" else EXIT_NO_HEIGHT


def served_line(stats: TerrainStats) -> str:
    """What ``terrain serve`` did, in one line."""
    vehicle = ("the vehicle sent no TERRAIN_REPORT" if stats.pending is None
               else f"the vehicle last reported {stats.pending} pending, {stats.loaded} loaded")
    missing = f", {stats.unavailable} not available in the DEM" if stats.unavailable else ""
    return (f"served {stats.blocks} terrain blocks ({stats.sent} TERRAIN_DATA for "
            f"{stats.requests} TERRAIN_REQUEST{missing}); {vehicle}")


def _serve(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.serialize import served_json
    from gcs_planner.app.terrain import serve_terrain

    def connected(vehicle: Vehicle) -> None:
        if not ui.quiet:
            ui.err.print(f"vehicle {vehicle.peer}: serving terrain until Ctrl-C")

    with stage_progress(ui) as progress:
        stats = serve_terrain(connection(args), args.dem, duration_s=args.duration,
                              on_vehicle=connected, warn=ui.warn, progress=progress)
    if args.json:
        ui.print_json(served_json(stats))
    else:
        ui.out.print(served_line(stats))
    return EXIT_OK


def register(subparsers: argparse._SubParsersAction) -> None:
    """Install ``terrain info``, ``terrain height`` and ``terrain serve``."""
    group = subparsers.add_parser("terrain", help="inspect DEM tiles and query heights")
    commands = group.add_subparsers(dest="terrain_command", metavar="COMMAND", required=True)
    info = commands.add_parser(
        "info", help="CRS, bounds, size, spacing, heights, voids (NODATA), vertical datum")
    info.add_argument("file", help="DEM file (.hgt, .hgt.zip, .tif in EPSG:4326 or a projected "
                                   "CRS, .npz) or folder of tiles")
    info.add_argument("--json", action="store_true", help="print JSON instead of a table")
    info.set_defaults(func=_info)
    height = commands.add_parser(
        "height", help="bilinear height (m) at a point; exit 1 if void or outside")
    height.add_argument("file", help="DEM file or folder of tiles")
    height.add_argument("lat", type=LATITUDE, help="latitude, degrees (south negative)")
    height.add_argument("lon", type=LONGITUDE, help="longitude, degrees (west negative)")
    height.add_argument("--json", action="store_true", help="print JSON")
    height.set_defaults(func=_height)
    serve = commands.add_parser(
        "serve", help="answer a vehicle's TERRAIN_REQUESTs from a DEM until Ctrl-C")
    serve.add_argument("--connect", required=True, metavar="CONN",
                       help="mavutil connection to the vehicle (a second port beside the "
                            "ground station that flies it, e.g. tcp:HOST:5762)")
    serve.add_argument("--dem", type=Path, action=DemOption, metavar="DEM",
                       help="DEM file, folder or .vrt; repeat for tiles (default: the "
                            "embedded default tile)")
    serve.add_argument("--timeout", type=SECONDS, default=10.0, metavar="S",
                       help="seconds to wait for the vehicle's heartbeat (default 10)")
    serve.add_argument("--duration", type=SECONDS, metavar="S",
                       help="stop after S seconds instead of at Ctrl-C")
    connection_args(serve)
    serve.add_argument("--json", action="store_true", help="print the counts as JSON")
    serve.set_defaults(func=_serve, firmware=None)  # terrain is the same for every profile
