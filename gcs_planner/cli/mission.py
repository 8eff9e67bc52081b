"""``show``, ``check``, ``convert``: look at, check against terrain and convert mission files."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from rich import box
from rich.table import Table

from gcs_planner import mission_ops
from gcs_planner.cli.ui import METRES, Ui
from gcs_planner.mission.commands import command_name, frame_name
from gcs_planner.mission.model import Firmware
from gcs_planner.mission.profiles import mission_warnings
from gcs_planner.mission_lint import coverage_error
from gcs_planner.mission_ops import CheckResult, ItemView, MissionView, required_text
from gcs_planner.request import DEFAULT_CLEARANCE_M

__all__ = ["register", "mission_table", "legs_table", "mission_json", "check_json"]



def _firmware(text: str) -> Firmware:
    try:
        return Firmware.parse(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def register(subparsers: Any) -> None:
    """Install ``show``, ``check`` and ``convert``."""
    fw = {"type": _firmware, "default": None, "metavar": "{ardupilot,px4}",
          "help": "firmware profile (a .waypoints file does not say; default ardupilot)"}
    show = subparsers.add_parser("show", help="table of a .waypoints/.plan mission")
    show.add_argument("file", type=Path)
    show.add_argument("--dem", type=Path, help="DEM file or folder: adds AGL and leg clearance")
    show.add_argument("--firmware", **fw)
    show.add_argument("--json", action="store_true", help="print the items as JSON")
    show.set_defaults(func=run_show)
    check = subparsers.add_parser("check", help="check every leg's clearance above terrain; "
                                  "exit 1 when unsafe")
    check.add_argument("file", type=Path)
    check.add_argument("--dem", type=Path, required=True, help="DEM file or folder")
    check.add_argument("--clearance", type=METRES, default=DEFAULT_CLEARANCE_M, metavar="M",
                       help=f"required clearance in metres (default {DEFAULT_CLEARANCE_M:g})")
    check.add_argument("--vertical-error", type=METRES, default=0.0, metavar="M",
                       help="the DEM's vertical error, added to the clearance (default 0)")
    check.add_argument("--firmware", **fw)
    check.add_argument("--json", action="store_true",
                       help="print the verdict and per-leg clearance as JSON")
    check.set_defaults(func=run_check)
    convert = subparsers.add_parser("convert", help="convert a .waypoints/.plan file to "
                                    ".waypoints, .plan or .geojson (by suffix; GeoJSON is "
                                    "export-only)")
    convert.add_argument("input", type=Path)
    convert.add_argument("output", type=Path)
    convert.add_argument("--dem", type=Path, help="DEM for AGL in a GeoJSON export")
    convert.add_argument("--firmware", **fw)
    convert.add_argument("--json", action="store_true",
                         help="print the output file and item count as JSON")
    convert.set_defaults(func=run_convert)


_FRAME_LABELS = {0: "AMSL", 2: "MISSION", 3: "REL HOME", 10: "TERRAIN"}


def _frame_label(frame: int) -> str:
    """Frame number plus what its altitude means (the classic mix-up, NOTES 5.10)."""
    return f"{frame} {_FRAME_LABELS.get(frame, frame_name(frame))}"


def _fmt(value: float, digits: int = 1) -> str:
    """Unknown (NaN) and unbounded (a leg without ground data has -inf AGL) show as -."""
    return "-" if not math.isfinite(value) else f"{value:.{digits}f}"


def _param(value: float) -> str:
    """param1..4 as the item holds them, shortest exact-enough form; NaN ("unchanged") as -."""
    return "-" if math.isnan(value) else f"{value:.7g}"


def _num(value: float) -> float | None:
    return None if math.isnan(value) else value


def mission_table(view: MissionView, *, title: str = "") -> Table:
    """A rich table of the items as the vehicle numbers them (ArduPilot: home at seq 0),
    with param1..param4 (``p1..p4``, NaN as -), AMSL, and with a DEM the AGL of each item
    and the minimum clearance of the leg that ends there.
    """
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


def mission_json(view: MissionView) -> dict[str, Any]:
    """The items for scripts, numbered by wire seq; AMSL/AGL/leg clearance null if unknown."""
    home = view.mission.home
    items = [{
        "seq": v.wire_seq, "command": v.item.command,
        "command_name": command_name(v.item.command), "frame": v.item.frame,
        "params": [_num(p) for p in v.item.params],
        "lat_deg": v.item.lat_deg if v.item.positional else None,
        "lon_deg": v.item.lon_deg if v.item.positional else None,
        "z": v.item.z, "alt_amsl_m": _num(v.alt_amsl_m), "agl_m": _num(v.agl_m),
        "leg_min_clearance_m": None if v.leg_min_clearance_m is None
        else _num(v.leg_min_clearance_m)} for v in view.items]
    return {"firmware": view.mission.firmware.name,
            "home": None if home is None else {"lat_deg": home.lat_deg, "lon_deg": home.lon_deg,
                                               "alt_amsl_m": home.alt_amsl_m},
            "items": items, "warnings": list(mission_warnings(view.mission))}


def _leg_status(unknown: bool, bad: bool, terminal: bool) -> str:
    if unknown:
        return "NO DATA"
    if bad:
        return "BELOW GROUND" if terminal else "LOW"
    return "VERTICAL" if terminal else "OK"


def legs_table(result: CheckResult) -> Table:
    """One row per leg: its end items (wire seq; "jump" for a DO_JUMP's leg back), exact min
    clearance, where, highest AGL, length, and OK/LOW/NO DATA (VERTICAL for the takeoff and
    landing legs, which must only stay above ground).
    """
    from gcs_planner.planning.report import clearance_text

    table = Table(title=f"legs, required clearance {result.required_m:g} m (exact)",
                  box=box.SIMPLE_HEAD, padding=(0, 0, 0, 1), pad_edge=False)
    for name in ("leg", "from", "to", "min clr m", "at lat", "at lon", "max AGL m", "length m",
                 "status"):
        table.add_column(name, justify="right" if name != "status" else "left")
    legs, bad = result.legs, set(result.offending)
    for i, leg in enumerate(result.clearance.legs() if result.clearance else ()):
        jump = " jump" if legs[i].jump else ""
        table.add_row(str(i), str(legs[i].start.wire_seq), f"{legs[i].end.wire_seq}{jump}",
                      clearance_text(leg.min_clearance_m), _fmt(leg.min_lat, 6),
                      _fmt(leg.min_lon, 6),
                      _fmt(leg.max_agl_m), _fmt(leg.length_m, 0),
                      _leg_status(leg.unknown, i in bad, leg.terminal),
                      style="red" if i in bad else None)
    return table


def check_json(result: CheckResult) -> dict[str, Any]:
    """Verdict (``safe``/``unsafe``/``no legs``), required clearance (``clearance_m`` plus
    the DEM error), each leg's exact minimum clearance between wire seqs (null where
    unknown), whether it is a takeoff/landing leg (``terminal``) or a DO_JUMP's leg back
    (``jump``), and the offending legs.
    """
    legs, clearance, bad = result.legs, result.clearance, set(result.offending)
    head = {"required_clearance_m": result.required_m, "clearance_m": result.clearance_m,
            "vertical_error_m": result.vertical_error_m}
    if clearance is None:
        return {"verdict": result.verdict, **head, "min_clearance_m": None, "legs": [],
                "offending_legs": []}
    rows = [{"leg": i, "from_seq": legs[i].start.wire_seq, "to_seq": legs[i].end.wire_seq,
             "min_clearance_m": _num(leg.min_clearance_m), "at_lat": _num(leg.min_lat),
             "at_lon": _num(leg.min_lon), "at_fraction": _num(leg.min_fraction),
             "max_agl_m": None if not math.isfinite(leg.max_agl_m) else leg.max_agl_m,
             "length_m": _num(leg.length_m), "terminal": leg.terminal, "jump": legs[i].jump,
             "status": _leg_status(leg.unknown, i in bad, leg.terminal)}
            for i, leg in enumerate(clearance.legs())]
    return {"verdict": result.verdict, **head,
            "min_clearance_m": _num(clearance.min_clearance), "legs": rows,
            "offending_legs": [rows[i] for i in sorted(bad)]}


def _warn_all(ui: Ui, warnings: tuple[str, ...]) -> None:
    for warning in warnings:
        ui.warn(warning)


def run_show(args: argparse.Namespace, ui: Ui) -> int:
    view = mission_ops.show(args.file, firmware=args.firmware, dem=args.dem)
    if args.json:
        ui.print_json({"file": str(args.file), **mission_json(view)})
    else:
        title = f"{args.file.name}: {len(view.items)} items, {view.mission.firmware.name}"
        ui.out.print(mission_table(view, title=title))
    _warn_all(ui, view.warnings)
    return 0


def run_check(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.cli.outputs import zero_clearance_warning

    result = mission_ops.check(args.file, args.dem, clearance_m=args.clearance,
                               vertical_error_m=args.vertical_error, firmware=args.firmware)
    uncovered = coverage_error(result.legs, result.clearance, args.dem,
                               result.terrain)  # type: ignore[arg-type]
    if uncovered is not None:
        raise uncovered
    _warn_all(ui, (*result.warnings, *zero_clearance_warning(args.clearance, "--clearance")))
    if args.json:
        ui.print_json({"file": str(args.file), **check_json(result)})
    if result.clearance is None:
        ui.warn("fewer than two flight positions: no legs to check")
    elif not args.json:
        ui.out.print(legs_table(result))
    result.raise_if_unsafe()
    if not args.json and result.clearance is not None:
        ui.out.print(_ok_line(result))
    return 0


def _ok_line(result: CheckResult) -> str:
    from gcs_planner.planning.report import clearance_text

    clearance, legs = result.clearance, result.legs
    low = clearance.lowest_leg if clearance is not None else None
    if clearance is None or low is None:
        return "OK: no en-route legs; the takeoff and landing legs stay above ground"
    return (f"OK: every en-route leg clears the terrain by >= "
            f"{required_text(result.clearance_m, result.vertical_error_m)} (exact; lowest "
            f"{clearance_text(clearance.min_clearance)} m on leg {low} (seq "
            f"{legs[low].start.wire_seq}->{legs[low].end.wire_seq}) near "
            f"{clearance.min_lat[low]:.6f}, {clearance.min_lon[low]:.6f})")


def run_convert(args: argparse.Namespace, ui: Ui) -> int:
    done = mission_ops.convert(args.input, args.output, firmware=args.firmware, dem=args.dem)
    _warn_all(ui, done.warnings)
    if args.json:
        ui.print_json({"input": str(args.input), "output": str(args.output),
                       "items": len(done.mission.items), "firmware": done.mission.firmware.name})
    else:
        ui.out.print(f"wrote {args.output} ({len(done.mission.items)} items)")
    return 0
