"""``status``, ``mode``, ``arm``, ``disarm``: see and take over a vehicle; the pre-flight table.

Every command here and every command that acts on a vehicle shows the pre-flight checks it
judged (``preflight_table``, stderr) and puts them in ``--json`` (``Preflight.to_json``).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.app.terrain import DemOption
from gcs_planner.cli.args import SECONDS
from gcs_planner.cli.link import connect_args, connected, connection
from gcs_planner.cli.ui import Ui, stage_progress

if TYPE_CHECKING:  # rich and the app load when a command runs
    from rich.table import Table

    from gcs_planner.app import PlanResult, Preflight, VehicleState
    from gcs_planner.app.live_map import LatestState

__all__ = ["register", "preflight_table", "state_table", "preflight_shower", "map_args",
           "wants_map", "flight_map"]


def register(subparsers: Any) -> None:
    """Install ``status``, ``mode``, ``arm`` and ``disarm``."""
    status = subparsers.add_parser("status", help="the vehicle's state and pre-flight checks")
    connect_args(status)
    status.add_argument("--watch", type=SECONDS, nargs="?", const=1.0, metavar="S",
                        help="refresh every S seconds (default 1) until Ctrl-C")
    status.add_argument("--dem", type=Path, action=DemOption, metavar="DEM",
                        help="compare the vehicle's home with this DEM's ground (repeat "
                             "--dem for the tiles of one mosaic)")
    map_args(status, "until Ctrl-C")
    status.set_defaults(func=run_status)
    mode = subparsers.add_parser("mode", help="switch the flight mode (verified)")
    mode.add_argument("name", help="a mode of the vehicle's own table, e.g. RTL, LOITER, AUTO")
    connect_args(mode)
    mode.set_defaults(func=run_command, action="mode")
    arm = subparsers.add_parser("arm", help="arm after the pre-flight checks (verified)")
    connect_args(arm)
    _limits_args(arm)
    arm.set_defaults(func=run_command, action="arm")
    disarm = subparsers.add_parser("disarm", help="disarm (verified); in the air only with "
                                   "--force")
    connect_args(disarm)
    disarm.add_argument("--force", action="store_true",
                        help="disarm even in the air: the motors stop and it falls")
    disarm.set_defaults(func=run_command, action="disarm")


def map_args(parser: argparse.ArgumentParser, until: str) -> None:
    """``--map``, ``--map-port``, ``--map-host``: the live map page (docs/map.md)."""
    parser.add_argument("--map", action="store_true",
                        help="serve the live map (position, heading, altitude, mode, mission "
                             f"item) on http://127.0.0.1 {until}; prints its URL")
    parser.add_argument("--map-port", type=int, metavar="N",
                        help="the live map's port (default: a free one; implies --map)")
    parser.add_argument("--map-host", metavar="HOST",
                        help="listen on HOST instead of 127.0.0.1 (warned: others can see "
                             "where the vehicle is; implies --map)")


def wants_map(args: argparse.Namespace) -> bool:
    return bool(args.map or args.map_port is not None or args.map_host is not None)


def _url_printer(ui: Ui) -> Callable[[str], None]:
    def said(url: str) -> None:  # on stderr, so --json's stdout stays one document
        ui.err.print(f"live map: {url} (open it in a browser)", soft_wrap=True)

    return said


@contextmanager
def flight_map(args: argparse.Namespace, ui: Ui, result: PlanResult
               ) -> Iterator[LatestState | None]:
    """``fly --map``: the plan's live page served while the block runs (None without)."""
    if not wants_map(args):
        yield None
        return
    from gcs_planner.app.live_map import LatestState, fly_page, live_server

    state = LatestState()
    with live_server(fly_page(result), state, host=args.map_host, port=args.map_port,
                     warn=ui.warn, on_url=_url_printer(ui)):
        yield state


def _limits_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--dem", type=Path, action=DemOption, metavar="DEM",
                        help="refuse when the vehicle's home is farther than "
                             "--home-tolerance from this DEM's ground (repeatable: tiles)")
    parser.add_argument("--home-tolerance", type=float, default=30.0, metavar="M",
                        help="home vs DEM tolerance, metres (default 30)")
    parser.add_argument("--battery-min", type=float, default=30.0, metavar="PCT",
                        help="least battery charge to arm, percent (default 30)")


def preflight_table(pre: Preflight) -> Table:
    """One row per check: verdict, what the vehicle said, the rule."""
    from rich.table import Table
    from rich.text import Text

    from gcs_planner.app import Verdict

    styles = {Verdict.OK: "green", Verdict.WARN: "yellow", Verdict.FAIL: "bold red",
              Verdict.SKIP: "dim"}
    table = Table(title=f"Pre-flight ({pre.action.value}): system {pre.state.system}, "
                        f"{pre.state.autopilot} {pre.state.mav_type_name}", title_justify="left")
    for column in ("check", "verdict", "measured", "required"):
        table.add_column(column, overflow="fold")
    for c in pre.checks:
        if c.verdict is Verdict.SKIP:  # not judged for this action (in --json still)
            continue
        table.add_row(c.name, Text(c.verdict.value, style=styles[c.verdict]),
                      Text(c.measured), Text(c.required, style="dim"))
    return table


def state_table(state: VehicleState) -> Table:
    """The vehicle's state, a row per fact (what ``status`` prints)."""
    from rich.table import Table

    table = Table(show_header=False, title=f"Vehicle {state.system}/{state.component}",
                  title_justify="left")
    table.add_column("fact")
    table.add_column("value", overflow="fold")
    position = ("unknown" if state.lat_deg is None else
                f"{state.lat_deg:.6f}, {state.lon_deg:.6f}, {state.alt_amsl_m:.1f} m AMSL"
                + ("" if state.relative_alt_m is None
                   else f" ({state.relative_alt_m:.1f} m above home)"))
    home = ("unknown" if state.home is None
            else f"{state.home[0]:.6f}, {state.home[1]:.6f}, {state.home[2]:.1f} m AMSL")
    battery = ("unknown" if state.battery_pct is None else f"{state.battery_pct:g} %") + (
        "" if state.voltage_v is None else f", {state.voltage_v:.2f} V")
    item = ("-" if state.mission_current is None else str(state.mission_current)) + (
        "" if state.mission_total is None else f" of {state.mission_total}")
    for fact, value in (
            ("autopilot", f"{state.autopilot} {state.mav_type_name} ({state.airframe})"),
            ("armed", "ARMED" if state.armed else "disarmed"), ("mode", state.mode),
            ("state", state.system_status + ("" if state.landed_state is None
                                            else f", {state.landed_state}")),
            ("position", position), ("home", home),
            ("gps", "-" if state.gps_fix is None else f"fix_type {state.gps_fix}, "
             f"{state.satellites if state.satellites is not None else '?'} satellites"),
            ("ekf", state.ekf_note or "-"), ("battery", battery), ("mission item", item),
            ("ground stations", ", ".join(map(str, state.other_gcs)) or "none other")):
        table.add_row(fact, value)
    return table


def preflight_shower(ui: Ui, seen: list[Preflight] | None = None
                     ) -> Callable[[Preflight], None]:
    """An ``on_preflight``: print the table on stderr (not with --quiet; a refusal's table
    always, so the operator sees every failed check) and keep the result in ``seen``."""

    def show(pre: Preflight) -> None:
        if seen is not None:
            seen.append(pre)
        if not ui.quiet or pre.failures:
            ui.err.print(preflight_table(pre))
        for c in pre.warnings:  # said before anything is sent, even with --quiet
            ui.warn(f"pre-flight {c.name}: {c.measured}")

    return show


def run_status(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.serialize import status_json
    from gcs_planner.app.terrain import load_terrain
    from gcs_planner.app.vehicle import vehicle_state

    terrain = load_terrain(args.dem)
    if wants_map(args):
        from gcs_planner.app.live_map import serve_status_map

        serve_status_map(connection(args), terrain=terrain,
                         dem_name="" if args.dem is None else args.dem.name,
                         host=args.map_host, port=args.map_port, warn=ui.warn,
                         on_url=_url_printer(ui), on_vehicle=connected(ui))
        return 0
    if args.watch is None:
        pre = vehicle_state(connection(args), on_vehicle=connected(ui), terrain=terrain)
        if args.json:
            ui.print_json(status_json(pre))
        else:
            ui.out.print(state_table(pre.state))
            ui.out.print(preflight_table(pre))
        return 0

    def show(pre: Preflight) -> None:
        if args.json:  # per refresh the document status prints, and when it was read
            ui.print_json(status_json(pre, datetime.now(UTC)))
        else:
            ui.out.print(state_table(pre.state))

    vehicle_state(connection(args), on_vehicle=connected(ui), terrain=terrain,
                  watch_s=args.watch, on_state=show)
    return 0


def run_command(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import Action, GateOptions, PreflightLimits
    from gcs_planner.app.serialize import command_json
    from gcs_planner.app.terrain import load_terrain
    from gcs_planner.app.vehicle import command_vehicle

    action = Action(args.action)
    gate = GateOptions()
    if action is Action.ARM:
        gate = GateOptions(PreflightLimits(args.home_tolerance, args.battery_min),
                           terrain=load_terrain(args.dem))
    seen: list[Preflight] = []
    with stage_progress(ui) as progress:
        pre, switched = command_vehicle(
            connection(args), action, mode=getattr(args, "name", None),
            force=getattr(args, "force", False), gate=gate, on_vehicle=connected(ui),
            on_preflight=preflight_shower(ui, seen), progress=progress)
    what = {Action.MODE: "mode", Action.ARM: "arming", Action.DISARM: "arming"}[action]
    line = f"{what}: {switched.before} -> {switched.after} (verified by HEARTBEAT)"
    if args.json:
        ui.print_json(command_json(args.command, switched, pre))
    else:
        ui.out.print(line)
    return 0
