"""``gcs-planner plot``: PNG views of a mission over terrain and of a Table 1 run."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from gcs_planner.cli.ui import METRES, Ui
from gcs_planner.errors import InputError
from gcs_planner.fileio import all_or_nothing, check_outputs
from gcs_planner.mission_ops import plot_track
from gcs_planner.request import DEFAULT_CLEARANCE_M

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    plot = subparsers.add_parser("plot", help="PNG plots of a mission over terrain or of "
                                 "'bench table1 --json' results (extra 'plot')")
    kinds = plot.add_subparsers(dest="plot_command", metavar="PLOT", required=True)
    mission = kinds.add_parser("mission", help="map (hillshade, legs coloured by clearance) "
                               "and vertical profile of a .waypoints/.plan mission")
    mission.add_argument("file", type=Path)
    mission.add_argument("--dem", type=Path, required=True, help="DEM file or folder")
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
    from gcs_planner.plot import IMAGE_SUFFIXES, save_profile, save_route_map

    stem = args.file.with_suffix("")
    outputs = (args.map or Path(f"{stem}-map.png"), args.profile or Path(f"{stem}-profile.png"))
    check_outputs({"--map": outputs[0], "--profile": outputs[1]},
                  suffixes={"--map": IMAGE_SUFFIXES, "--profile": IMAGE_SUFFIXES})
    track = plot_track(args.file, args.dem)
    title = f"{args.file.name} over {args.dem.name}"
    try:
        with all_or_nothing(outputs) as temps:  # both plots, or neither
            save_route_map(track.terrain, track.points, args.clearance, temps[0], title=title)
            save_profile(track.terrain, track.points, args.clearance, temps[1], title=title)
    except ValueError as err:  # the leg check refuses the track (e.g. antimeridian)
        raise InputError(f"cannot plot the mission's legs: {err}", path=str(args.file)) from None
    for out in outputs:
        ui.out.print(f"wrote {out}")
    clear = track.clearance()
    if clear is not None:
        bad = int(clear.violations(args.clearance).sum())
        ui.out.print(f"lowest exact clearance {clear.min_clearance:.2f} m on the en-route legs; "
                     f"{bad} of {clear.n_legs} legs below {args.clearance:g} m or without data"
                     if bad else f"lowest exact clearance {clear.min_clearance:.2f} m: every "
                     f"en-route leg clears {args.clearance:g} m")
    return 0


def run_plot_table1(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.plot import IMAGE_SUFFIXES, save_convergence, save_paper_paths

    check_outputs({"--out": args.out}, suffixes={"--out": IMAGE_SUFFIXES})
    try:
        table1 = json.loads(args.table1.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(f"cannot read JSON: {err}", path=str(args.table1)) from None
    save = save_convergence if args.plot_command == "convergence" else save_paper_paths
    try:
        save(table1, args.out)
    except (KeyError, TypeError, ValueError) as err:
        raise InputError(f"not a 'bench table1 --json' file: {err}",
                         path=str(args.table1)) from None
    ui.out.print(f"wrote {args.out}")
    return 0
