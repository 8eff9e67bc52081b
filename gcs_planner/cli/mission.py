"""``show``, ``check``, ``convert``: look at, check against terrain and convert mission files."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from rich import box
from rich.table import Table

from gcs_planner.cli.ui import METRES, Ui, required_text
from gcs_planner.errors import InputError
from gcs_planner.mission.commands import command_name, frame_name
from gcs_planner.mission.files import load_mission, save_mission
from gcs_planner.mission.model import Firmware, Mission
from gcs_planner.mission.profiles import PROFILES, mission_warnings
from gcs_planner.mission.track import TrackLeg, item_alt_amsl, mission_clearance
from gcs_planner.planning.report import clearance_text
from gcs_planner.request import DEFAULT_CLEARANCE_M
from gcs_planner.terrain.clearance import PathClearance
from gcs_planner.terrain.dem import datum_warning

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


def _load_dem(path: Path | None) -> Any:
    if path is None:
        return None
    from gcs_planner.terrain.io import load_dem

    return load_dem(path)



_FRAME_LABELS = {0: "AMSL", 2: "MISSION", 3: "REL HOME", 10: "TERRAIN"}


def _frame_label(frame: int) -> str:
    """Frame number plus what its altitude means (the classic mix-up, NOTES 5.10)."""
    return f"{frame} {_FRAME_LABELS.get(frame, frame_name(frame))}"


def _fmt(value: float, digits: int = 1) -> str:
    return "-" if math.isnan(value) else f"{value:.{digits}f}"


def _param(value: float) -> str:
    """param1..4 as the item holds them, shortest exact-enough form; NaN ("unchanged") as -."""
    return "-" if math.isnan(value) else f"{value:.7g}"


def _num(value: float) -> float | None:
    return None if math.isnan(value) else value


def _leg_by_seq(legs: tuple[TrackLeg, ...], clearance: PathClearance | None
                ) -> dict[int, float]:
    """The lowest clearance of the track leg that ends at each item (DO_JUMP legs aside)."""
    if clearance is None:
        return {}
    return {leg.end.seq: float(clearance.min_clearance_m[i])
            for i, leg in enumerate(legs) if not leg.jump}


def _item_heights(item: Any, mission: Mission, terrain: Any) -> tuple[float, float]:
    """(AMSL, AGL) of an item, NaN where unknown (AGL also for items "here" at 0/0)."""
    if not item.positional:
        return math.nan, math.nan
    amsl = item_alt_amsl(item, mission.home, terrain,
                         seq_offset=PROFILES[mission.firmware].seq_offset)
    agl = math.nan
    if terrain is not None and not math.isnan(amsl) and (item.x or item.y):
        agl = amsl - terrain.height_at(item.lat_deg, item.lon_deg)
    return amsl, agl


def mission_table(mission: Mission, *, terrain: Any = None, title: str = "") -> Table:
    """A rich table of the items as the vehicle numbers them (ArduPilot: home at seq 0),
    with param1..param4 (``p1..p4``, NaN as -), AMSL, and given ``terrain`` the AGL of each
    item and the minimum clearance of the leg that ends there.
    """
    legs = _leg_by_seq(*mission_clearance(mission, terrain)) if terrain is not None else {}
    table = Table(title=title or None, box=box.SIMPLE_HEAD, padding=(0, 0, 0, 1),
                  pad_edge=False)
    for name in ("seq", "command", "frame", "p1..p4", "lat", "lon", "alt", "AMSL"):
        left = name in ("command", "frame", "p1..p4")
        # On a narrow terminal only the command name folds; numbers are never cut.
        table.add_column(name, justify="left" if left else "right", no_wrap=name != "command",
                         overflow="fold")
    if terrain is not None:
        table.add_column("AGL", justify="right")
        table.add_column("leg min clr", justify="right")
    offset = PROFILES[mission.firmware].seq_offset
    home = mission.home
    if offset:
        lat, lon, alt = (home.lat_deg, home.lon_deg, home.alt_amsl_m) if home else (0, 0, 0)
        row = ["0", "HOME", _frame_label(0), "", f"{lat:.7f}", f"{lon:.7f}", f"{alt:.2f}",
               f"{alt:.1f}"]
        table.add_row(*row, *(["", ""] if terrain is not None else []))
    for item in mission.items:
        table.add_row(*_item_row(item, mission, terrain, legs, offset))
    return table


def _item_row(item: Any, mission: Mission, terrain: Any, legs: dict[int, float],
              offset: int) -> list[str]:
    amsl, agl = _item_heights(item, mission, terrain)
    pos = ["", "", "", ""]
    if item.positional:
        pos = [f"{item.lat_deg:.7f}", f"{item.lon_deg:.7f}", f"{item.z:.2f}", _fmt(amsl)]
    row = [str(item.seq + offset), command_name(item.command), _frame_label(item.frame),
           " ".join(_param(p) for p in item.params), *pos]
    if terrain is not None:
        leg = legs.get(item.seq)
        row += [_fmt(agl) if item.positional else "", "" if leg is None else _fmt(leg)]
    return row


def mission_json(mission: Mission, *, terrain: Any = None) -> dict[str, Any]:
    """The items for scripts, numbered by wire seq; AMSL/AGL/leg clearance null if unknown."""
    offset = PROFILES[mission.firmware].seq_offset
    legs = _leg_by_seq(*mission_clearance(mission, terrain)) if terrain is not None else {}
    home = mission.home
    items = []
    for item in mission.items:
        amsl, agl = _item_heights(item, mission, terrain)
        leg = legs.get(item.seq)
        items.append({
            "seq": item.seq + offset, "command": item.command,
            "command_name": command_name(item.command), "frame": item.frame,
            "params": [_num(p) for p in item.params],
            "lat_deg": item.lat_deg if item.positional else None,
            "lon_deg": item.lon_deg if item.positional else None,
            "z": item.z, "alt_amsl_m": _num(amsl), "agl_m": _num(agl),
            "leg_min_clearance_m": None if leg is None else _num(leg)})
    return {"firmware": mission.firmware.name,
            "home": None if home is None else {"lat_deg": home.lat_deg, "lon_deg": home.lon_deg,
                                               "alt_amsl_m": home.alt_amsl_m},
            "items": items, "warnings": list(mission_warnings(mission))}


def _leg_status(unknown: bool, bad: bool, terminal: bool) -> str:
    if unknown:
        return "NO DATA"
    if bad:
        return "BELOW GROUND" if terminal else "LOW"
    return "VERTICAL" if terminal else "OK"


def legs_table(legs: tuple[TrackLeg, ...], clearance: PathClearance,
               required_m: float) -> Table:
    """One row per leg: its end items (wire seq; "jump" for a DO_JUMP's leg back), exact min
    clearance, where, highest AGL, length, and OK/LOW/NO DATA (VERTICAL for the takeoff and
    landing legs, which must only stay above ground).
    """
    table = Table(title=f"legs, required clearance {required_m:g} m (exact)",
                  box=box.SIMPLE_HEAD, padding=(0, 0, 0, 1), pad_edge=False)
    for name in ("leg", "from", "to", "min clr m", "at lat", "at lon", "max AGL m", "length m",
                 "status"):
        table.add_column(name, justify="right" if name != "status" else "left")
    bad = clearance.violations(required_m)
    for i, leg in enumerate(clearance.legs()):
        style = "red" if bad[i] else None
        jump = " jump" if legs[i].jump else ""
        table.add_row(str(i), str(legs[i].start.wire_seq), f"{legs[i].end.wire_seq}{jump}",
                      clearance_text(leg.min_clearance_m), _fmt(leg.min_lat, 6),
                      _fmt(leg.min_lon, 6),
                      _fmt(leg.max_agl_m), _fmt(leg.length_m, 0),
                      _leg_status(leg.unknown, bool(bad[i]), leg.terminal), style=style)
    return table


def check_json(legs: tuple[TrackLeg, ...], clearance: PathClearance | None,
               clearance_m: float, vertical_error_m: float = 0.0) -> dict[str, Any]:
    """Verdict (``safe``/``unsafe``/``no legs``), required clearance (``clearance_m`` plus
    the DEM error), each leg's exact minimum clearance between wire seqs (null where
    unknown), whether it is a takeoff/landing leg (``terminal``) or a DO_JUMP's leg back
    (``jump``), and the offending legs.
    """
    required = clearance_m + vertical_error_m
    head = {"required_clearance_m": required, "clearance_m": clearance_m,
            "vertical_error_m": vertical_error_m}
    if clearance is None:
        return {"verdict": "no legs", **head, "min_clearance_m": None, "legs": [],
                "offending_legs": []}
    bad = clearance.violations(required)
    rows = [{"leg": i, "from_seq": legs[i].start.wire_seq, "to_seq": legs[i].end.wire_seq,
             "min_clearance_m": _num(leg.min_clearance_m), "at_lat": _num(leg.min_lat),
             "at_lon": _num(leg.min_lon), "at_fraction": _num(leg.min_fraction),
             "max_agl_m": None if not math.isfinite(leg.max_agl_m) else leg.max_agl_m,
             "length_m": _num(leg.length_m), "terminal": leg.terminal, "jump": legs[i].jump,
             "status": _leg_status(leg.unknown, bool(bad[i]), leg.terminal)}
            for i, leg in enumerate(clearance.legs())]
    return {"verdict": "unsafe" if bad.any() else "safe", **head,
            "min_clearance_m": _num(clearance.min_clearance), "legs": rows,
            "offending_legs": [row for row, flag in zip(rows, bad, strict=True) if flag]}


def _print_json(ui: Ui, data: dict[str, Any]) -> None:
    ui.print_json(data)


def _warn_all(ui: Ui, mission: Mission, terrain: Any = None) -> None:
    for warning in mission_warnings(mission):
        ui.warn(warning)
    datum = datum_warning(terrain)
    if datum is not None:
        ui.warn(datum)


def run_show(args: argparse.Namespace, ui: Ui) -> int:
    mission = load_mission(args.file, firmware=args.firmware)
    terrain = _load_dem(args.dem)
    if args.json:
        _print_json(ui, {"file": str(args.file), **mission_json(mission, terrain=terrain)})
    else:
        title = f"{args.file.name}: {len(mission.items)} items, {mission.firmware.name}"
        ui.out.print(mission_table(mission, terrain=terrain, title=title))
    _warn_all(ui, mission, terrain)
    return 0


def run_check(args: argparse.Namespace, ui: Ui) -> int:
    mission = load_mission(args.file, firmware=args.firmware)
    terrain = _load_dem(args.dem)
    _warn_all(ui, mission, terrain)
    legs, clearance = mission_clearance(mission, terrain)
    required = args.clearance + args.vertical_error
    if args.json:
        _print_json(ui, {"file": str(args.file), **check_json(legs, clearance, args.clearance,
                                                              args.vertical_error)})
    if clearance is None:
        ui.warn("fewer than two flight positions: no legs to check")
        return 0
    if not args.json:
        ui.out.print(legs_table(legs, clearance, required))
    bad = [i for i, flag in enumerate(clearance.violations(required)) if flag]
    if bad:
        named = ", ".join(f"{i} (seq {legs[i].start.wire_seq}->{legs[i].end.wire_seq}"
                          f"{', DO_JUMP' if legs[i].jump else ''}, "
                          f"{clearance_text(float(clearance.min_clearance_m[i]))} m)" for i in bad)
        ui.error(f"{args.file}: unsafe: {len(bad)} of {clearance.n_legs} legs below "
                 f"{required_text(args.clearance, args.vertical_error)} clearance (takeoff and "
                 f"landing verticals: below ground) or without DEM data: legs {named}")
        return 1
    if not args.json:
        low = clearance.lowest_leg
        if low is None:
            ui.out.print("OK: no en-route legs; the takeoff and landing legs stay above ground")
            return 0
        ui.out.print(f"OK: every en-route leg clears the terrain by >= "
                     f"{required_text(args.clearance, args.vertical_error)} (exact; lowest "
                     f"{clearance_text(clearance.min_clearance)} m on leg {low} (seq "
                     f"{legs[low].start.wire_seq}->{legs[low].end.wire_seq}) near "
                     f"{clearance.min_lat[low]:.6f}, {clearance.min_lon[low]:.6f})")
    return 0


def run_convert(args: argparse.Namespace, ui: Ui) -> int:
    mission = load_mission(args.input, firmware=args.firmware)
    terrain = _load_dem(args.dem)
    if args.output.resolve() == args.input.resolve():
        raise InputError("output is the input file; choose another name", path=str(args.output))
    save_mission(mission, args.output, terrain=terrain)
    _warn_all(ui, mission)
    if args.json:
        _print_json(ui, {"input": str(args.input), "output": str(args.output),
                         "items": len(mission.items), "firmware": mission.firmware.name})
    else:
        ui.out.print(f"wrote {args.output} ({len(mission.items)} items)")
    return 0
