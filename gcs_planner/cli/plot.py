"""``gcs-planner plot``: PNG views of a mission over terrain and of a Table 1 run."""

from __future__ import annotations

import argparse
from pathlib import Path

from gcs_planner.app.choices import DEFAULT_CLEARANCE_M
from gcs_planner.app.terrain import DemOption
from gcs_planner.cli.args import METRES
from gcs_planner.cli.ui import Ui

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    plot = subparsers.add_parser("plot", help="PNG plots of a mission over terrain or of "
                                 "'bench table1 --json' results (extra 'plot')")
    kinds = plot.add_subparsers(dest="plot_command", metavar="PLOT", required=True)
    mission = kinds.add_parser("mission", help="map (hillshade, legs coloured by clearance) "
                               "and vertical profile of a .waypoints/.plan mission")
    mission.add_argument("file", type=Path)
    mission.add_argument("--dem", type=Path, action=DemOption, required=True,
                         help="DEM file, folder or .vrt (repeat for the tiles of one mosaic)")
    mission.add_argument("--clearance", type=METRES, default=DEFAULT_CLEARANCE_M,
                         help="required clearance in metres, marked on both plots "
                              f"(default {DEFAULT_CLEARANCE_M:g}, as plan)")
    mission.add_argument("--map", type=Path, help="map image, .png, .jpg, .svg or .pdf "
                         "(default FILE-map.png)")
    mission.add_argument("--profile", type=Path, help="profile image (default "
                         "FILE-profile.png)")
    mission.set_defaults(func=run_plot_mission)
    for name, help_text in (("convergence", "mean best-so-far curves (the paper's Figs. 6, 8)"),
                            ("paths", "best paths over the paper's maps (Figs. 5, 7)")):
        kind = kinds.add_parser(name, help=help_text)
        kind.add_argument("table1", type=Path, help="JSON from 'bench table1 --json'")
        kind.add_argument("--out", type=Path, required=True,
                          help="image to write (.png, .jpg, .svg or .pdf)")
        kind.set_defaults(func=run_plot_table1)


def run_plot_mission(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.files import plot_mission

    stem = args.file.with_suffix("")
    outputs = (args.map or Path(f"{stem}-map.png"), args.profile or Path(f"{stem}-profile.png"))
    track = plot_mission(args.file, args.dem, args.clearance, *outputs)
    for out in outputs:
        ui.out.print(f"wrote {out}")
    verdict = track.verdict(args.clearance)
    if verdict.legs:
        bad, low = len(verdict.offending), verdict.min_clearance_m
        ui.out.print(f"lowest exact clearance {low:.2f} m on the en-route legs; "
                     f"{bad} of {len(verdict.legs)} legs below {args.clearance:g} m or without "
                     "data" if bad else f"lowest exact clearance {low:.2f} m: every "
                     f"en-route leg clears {args.clearance:g} m")
    return 0


def run_plot_table1(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.files import plot_table1

    plot_table1(args.table1, args.out, kind=args.plot_command)
    ui.out.print(f"wrote {args.out}")
    return 0
