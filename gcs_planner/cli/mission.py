"""``show``, ``check``, ``convert``: look at, check against terrain and convert mission files."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.app.choices import DEFAULT_CLEARANCE_M
from gcs_planner.app.terrain import DemOption
from gcs_planner.cli.args import METRES
from gcs_planner.cli.ui import Ui

if TYPE_CHECKING:  # rich and the app load when a command runs
    from rich.table import Table

    from gcs_planner.app import Firmware
    from gcs_planner.app.files import CheckResult, ItemView, MissionView

__all__ = ["register", "mission_table", "legs_table"]


def _firmware(text: str) -> Firmware:
    from gcs_planner.app import Firmware

    try:
        return Firmware.parse(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _home_arg(text: str) -> tuple[float, float, float | None]:
    """``LAT,LON[,ALT]``: degrees, and metres AMSL (omitted: the DEM's ground there)."""
    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) not in (2, 3) or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected LAT,LON or LAT,LON,ALT, got {text!r}")
    if not (-90 <= values[0] <= 90 and -180 <= values[1] <= 180):
        raise argparse.ArgumentTypeError(f"latitude or longitude out of range: {text!r}")
    return values[0], values[1], values[2] if len(values) == 3 else None


def register(subparsers: Any) -> None:
    """Install ``show``, ``check`` and ``convert``."""
    fw = {"type": _firmware, "default": None, "metavar": "{ardupilot,px4}",
          "help": "firmware profile (a .waypoints file does not say; default ardupilot)"}
    show = subparsers.add_parser("show", help="table of a .waypoints/.plan mission")
    show.add_argument("file", type=Path)
    show.add_argument("--dem", type=Path, action=DemOption,
                      help="DEM file, folder or .vrt (repeat for tiles): adds AGL and leg "
                           "clearance")
    show.add_argument("--zones", type=Path, metavar="FILE",
                      help="with --dem: each leg's least distance to these zones (default: a "
                           ".plan's own geoFence)")
    show.add_argument("--zone-margin", type=METRES, metavar="M",
                      help="least distance from a zone (default: the request's, else 25 m)")
    show.add_argument("--firmware", **fw)
    show.add_argument("--json", action="store_true", help="print the items as JSON")
    show.set_defaults(func=run_show)
    check = subparsers.add_parser("check", help="check every leg's clearance above terrain; "
                                  "exit 1 when unsafe")
    check.add_argument("file", type=Path)
    check.add_argument("--dem", type=Path, action=DemOption, required=True,
                       help="DEM file, folder or .vrt (repeat for the tiles of one mosaic)")
    check.add_argument("--clearance", type=METRES, default=DEFAULT_CLEARANCE_M, metavar="M",
                       help=f"required clearance in metres (default {DEFAULT_CLEARANCE_M:g})")
    check.add_argument("--vertical-error", type=METRES, default=0.0, metavar="M",
                       help="the DEM's vertical error, added to the clearance (default 0)")
    check.add_argument("--zones", type=Path, metavar="FILE",
                       help="also judge every leg against these zones (a request, .geojson "
                            "or fence file; default: a .plan's own geoFence)")
    check.add_argument("--zone-margin", type=METRES, metavar="M",
                       help="least distance from a zone (default: the request's, else 25 m)")
    check.add_argument("--home", type=_home_arg, metavar="LAT,LON[,ALT]",
                       help="the vehicle's home (where it will arm; ALT omitted: the DEM's "
                            "ground there): replaces the file's, so items relative to home "
                            "are checked; without it a zero home row leaves them unchecked")
    check.add_argument("--firmware", **fw)
    check.add_argument("--json", action="store_true",
                       help="print the verdict and per-leg clearance as JSON")
    check.set_defaults(func=run_check)
    convert = subparsers.add_parser("convert", help="convert a .waypoints/.plan file to "
                                    ".waypoints, .plan or .geojson (by suffix; GeoJSON is "
                                    "export-only)")
    convert.add_argument("input", type=Path)
    convert.add_argument("output", type=Path)
    convert.add_argument("--dem", type=Path, action=DemOption,
                         help="DEM for AGL in a GeoJSON export (repeatable: tiles)")
    convert.add_argument("--firmware", **fw)
    convert.add_argument("--json", action="store_true",
                         help="print the output file and item count as JSON")
    convert.set_defaults(func=run_convert)


_FRAME_LABELS = {0: "AMSL", 2: "MISSION", 3: "REL HOME", 10: "TERRAIN"}


def _frame_label(frame: int) -> str:
    """Frame number plus what its altitude means (the classic mix-up, NOTES 5.10)."""
    from gcs_planner.app.files import frame_name

    return f"{frame} {_FRAME_LABELS.get(frame, frame_name(frame))}"


def _fmt(value: float, digits: int = 1) -> str:
    """Unknown (NaN) and unbounded (a leg without ground data has -inf AGL) show as -."""
    return "-" if not math.isfinite(value) else f"{value:.{digits}f}"


def _param(value: float) -> str:
    """param1..4 as the item holds them, shortest exact-enough form; NaN ("unchanged") as -."""
    return "-" if math.isnan(value) else f"{value:.7g}"


def mission_table(view: MissionView, *, title: str = "") -> Table:
    """A rich table of the items as the vehicle numbers them (ArduPilot: home at seq 0),
    with param1..param4 (``p1..p4``, NaN as -), AMSL, and with a DEM the AGL of each item
    and the minimum clearance of the leg that ends there.
    """
    from rich import box
    from rich.table import Table

    dem = view.terrain is not None
    table = Table(title=title or None, box=box.SIMPLE_HEAD, padding=(0, 0, 0, 1),
                  pad_edge=False)
    for name in ("seq", "command", "frame", "p1..p4", "lat", "lon", "alt", "AMSL"):
        left = name in ("command", "frame", "p1..p4")
        # On a narrow terminal only the command name folds; numbers are never cut.
        table.add_column(name, justify="left" if left else "right", no_wrap=name != "command",
                         overflow="fold")
    if dem:
        table.add_column("AGL", justify="right")
        table.add_column("leg min clr", justify="right")
    home = view.mission.home
    if view.seq_offset:
        lat, lon, alt = (home.lat_deg, home.lon_deg, home.alt_amsl_m) if home else (0, 0, 0)
        row = ["0", "HOME", _frame_label(0), "", f"{lat:.7f}", f"{lon:.7f}", f"{alt:.2f}",
               f"{alt:.1f}"]
        table.add_row(*row, *(["", ""] if dem else []))
    for item in view.items:
        table.add_row(*_item_row(item, dem))
    return table


def _item_row(view: ItemView, dem: bool) -> list[str]:
    from gcs_planner.app.files import command_name

    item = view.item
    pos = ["", "", "", ""]
    if item.positional:
        pos = [f"{item.lat_deg:.7f}", f"{item.lon_deg:.7f}", f"{item.z:.2f}",
               _fmt(view.alt_amsl_m)]
    row = [str(view.wire_seq), command_name(item.command), _frame_label(item.frame),
           " ".join(_param(p) for p in item.params), *pos]
    if dem:
        leg = view.leg_min_clearance_m
        row += [_fmt(view.agl_m) if item.positional else "", "" if leg is None else _fmt(leg)]
    return row


def unchecked_table(items: tuple[Any, ...]) -> Table:
    """The items the verdict does not judge (``UncheckedItem``): seq, command, whether the
    flown path depends on it, and why."""
    from rich import box
    from rich.table import Table

    from gcs_planner.app.files import command_name

    table = Table(title="unchecked items", box=box.SIMPLE_HEAD, padding=(0, 0, 0, 1),
                  pad_edge=False)
    for name in ("seq", "command", "flown", "why"):
        table.add_column(name, justify="right" if name == "seq" else "left",
                         overflow="fold")
    for item in items:
        table.add_row(str(item.wire_seq), command_name(item.command),
                      "yes" if item.flown else "no", item.reason,
                      style="yellow" if item.flown else None)
    return table


def legs_table(result: CheckResult) -> Table:
    """One row per leg of the verdict: its end items (wire seq; "jump" for a DO_JUMP's leg
    back), exact min clearance, where, highest AGL, length, and its status (OK/LOW/NO DATA;
    VERTICAL for the takeoff and landing legs, which must only stay above ground).
    """
    from rich import box
    from rich.table import Table

    from gcs_planner.app.files import clearance_text

    required = result.required_m
    table = Table(title=f"legs, required clearance {required:g} m (exact)",
                  box=box.SIMPLE_HEAD, padding=(0, 0, 0, 1), pad_edge=False)
    for name in ("leg", "from", "to", "min clr m", "at lat", "at lon", "max AGL m", "length m",
                 "status"):
        table.add_column(name, justify="right" if name != "status" else "left")
    for leg in result.legs:
        jump = " jump" if leg.jump else ""
        table.add_row(str(leg.index), str(leg.from_seq), f"{leg.to_seq}{jump}",
                      clearance_text(leg.min_clearance_m), _fmt(leg.min_lat, 6),
                      _fmt(leg.min_lon, 6), _fmt(leg.max_agl_m), _fmt(leg.length_m, 0),
                      leg.status(required).value,
                      style=None if leg.keeps(required) else "red")
    return table


def _warn_all(ui: Ui, warnings: tuple[str, ...]) -> None:
    for warning in warnings:
        ui.warn(warning)


def run_show(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import files, serialize

    view = files.show(args.file, firmware=args.firmware, dem=args.dem, zones=args.zones,
                      zone_margin_m=args.zone_margin)
    if args.json:
        doc = serialize.show_json(args.file, view)
        doc["warnings"] = [*view.notes, *doc["warnings"]]
        doc["unchecked"] = [u.to_json() for u in view.unchecked]
        doc["complex_items"] = files.pattern_json(view.complex_items, view.seq_offset)
        ui.print_json(doc)
    else:
        title = f"{args.file.name}: {len(view.items)} items, {view.mission.firmware.name}"
        ui.out.print(mission_table(view, title=title))
        for line in zone_lines(view):
            ui.out.print(line)
        for group in view.complex_items:
            first = group.first + view.seq_offset
            ui.out.print(f"{group.kind}: seq {first}-{first + group.count - 1} "
                         f"({group.count} items as QGC uploads them)")
    _warn_all(ui, view.warnings)
    return 0


def run_check(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import files, serialize
    from gcs_planner.app.outputs import zero_clearance_warning

    result = files.check(args.file, args.dem, clearance_m=args.clearance,
                         vertical_error_m=args.vertical_error, firmware=args.firmware,
                         zones=args.zones, zone_margin_m=args.zone_margin, home=args.home)
    if not files.needs_home(result.mission):  # else the legs without home are judged alone
        uncovered = files.coverage_error(result.mission, result.legs, args.dem,
                                         result.terrain)  # type: ignore[arg-type]
        if uncovered is not None:
            raise uncovered
    _warn_all(ui, (*result.warnings, *zero_clearance_warning(args.clearance, "--clearance")))
    if args.json:
        doc = serialize.check_json(args.file, result)
        doc["unchecked"] = [u.to_json() for u in result.unchecked]
        doc["complex_items"] = files.pattern_json(result.complex_items, result.seq_offset)
        if result.unproven and doc["verdict"] == "safe":
            doc.update(verdict="unproven", feasible=False,
                       reason=f"{len(result.unproven)} flown items not checked")
        ui.print_json(doc)
    if not result.legs:
        ui.warn("fewer than two flight positions: no legs to check")
    elif not args.json:
        ui.out.print(legs_table(result))
    if result.unchecked and not args.json:
        ui.out.print(unchecked_table(result.unchecked))
    if result.zones and not args.json:
        for line in zone_lines(result):
            ui.out.print(line)
    result.raise_if_unsafe()
    result.raise_if_unproven()
    if not args.json and result.legs:
        ui.out.print(_ok_line(result))
    return 0


def zone_lines(view: CheckResult | MissionView) -> list[str]:
    """One line per zone checked: the least distance of any leg from it, and where."""
    lines = []
    for name in dict.fromkeys(d.zone for d in view.zones):
        mine = [d for d in view.zones if d.zone == name]
        least = min(mine, key=lambda d: d.horizontal_m)
        state = "OK" if all(d.ok for d in mine) else "TOO CLOSE"
        over = " (passes over or under it)" if least.vertical_clear else ""
        lines.append(f"zone {name!r} (keep {least.keep.value}): least {least.horizontal_m:.1f} m "
                     f"from its edge on leg {least.leg} near {least.lat:.6f}, {least.lon:.6f}"
                     f"{over}; margin {least.margin_m:g} m: {state}")
    return lines


def _ok_line(result: CheckResult) -> str:
    from gcs_planner.app.files import clearance_text, required_text

    low = result.judged.lowest
    if low is None:
        return "OK: no en-route legs; the takeoff and landing legs stay above ground"
    return (f"OK: every en-route leg clears the terrain by >= "
            f"{required_text(result.clearance_m, result.vertical_error_m)} (exact; lowest "
            f"{clearance_text(low.min_clearance_m)} m on leg {low.index} (seq "
            f"{low.from_seq}->{low.to_seq}) near {low.min_lat:.6f}, {low.min_lon:.6f})")


def run_convert(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import files, serialize

    done = files.convert(args.input, args.output, firmware=args.firmware, dem=args.dem)
    _warn_all(ui, done.warnings)
    if args.json:
        ui.print_json(serialize.convert_json(args.input, done))
    else:
        ui.out.print(f"wrote {args.output} ({len(done.mission.items)} items)")
    return 0
