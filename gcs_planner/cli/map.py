"""``gcs-planner map``: the operator's offline map page of a .waypoints/.plan mission."""

from __future__ import annotations

import argparse
from pathlib import Path

from gcs_planner.app.choices import DEFAULT_CLEARANCE_M
from gcs_planner.app.terrain import DemOption
from gcs_planner.cli.args import METRES
from gcs_planner.cli.ui import Ui

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    page = subparsers.add_parser("map", help="one self-contained HTML map of a .waypoints/"
                                 ".plan mission over the DEM's hillshade (works offline)")
    page.add_argument("file", type=Path)
    page.add_argument("--out", type=Path, required=True, metavar="PAGE.html")
    page.add_argument("--dem", type=Path, action=DemOption,
                      help="DEM file, folder or .vrt (repeat for tiles): hillshade, AGL, "
                           "every leg's exact clearance and the profile")
    page.add_argument("--zones", type=Path, metavar="FILE",
                      help="zones to show (a request, .geojson or fence file; default: a "
                           ".plan's own geoFence)")
    page.add_argument("--zone-margin", type=METRES, metavar="M",
                      help="least distance from a zone (default: the request's, else 25 m)")
    page.add_argument("--clearance", type=METRES, default=DEFAULT_CLEARANCE_M, metavar="M",
                      help=f"required clearance in metres (default {DEFAULT_CLEARANCE_M:g})")
    page.add_argument("--vertical-error", type=METRES, default=0.0, metavar="M",
                      help="the DEM's vertical error, added to the clearance (default 0)")
    page.add_argument("--firmware", choices=("ardupilot", "px4"), default=None,
                      help="firmware profile (a .waypoints file does not say; default "
                           "ardupilot)")
    page.add_argument("--tiles", metavar="URL",
                      help="also offer online map tiles from this {z}/{x}/{y} URL (the "
                           "page then fetches them; without it nothing is fetched)")
    page.set_defaults(func=run_map)


def run_map(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import map as page

    page.check_page_output(args.out, tiles=args.tiles)
    firmware = None
    if args.firmware is not None:
        from gcs_planner.app import Firmware

        firmware = Firmware.parse(args.firmware)
    view = page.file_view(args.file, dem=args.dem, zones=args.zones,
                          zone_margin_m=args.zone_margin, clearance_m=args.clearance,
                          vertical_error_m=args.vertical_error, firmware=firmware,
                          tiles=args.tiles)
    page.write_page(view, args.out)
    ui.out.print(f"wrote {args.out}")
    return 0
