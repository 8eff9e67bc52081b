"""``upload``, ``download`` and ``clear``: talk to a vehicle."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.app.choices import FIRMWARES, RESTORES
from gcs_planner.app.terrain import DemOption
from gcs_planner.cli.args import SECONDS, int_at_least, sign_args
from gcs_planner.cli.ui import Ui, items_text, mission_count_text, stage_progress

if TYPE_CHECKING:  # the app loads when a command runs
    from gcs_planner.app import Connection, GateOptions, Mission, Preflight, UploadReport, Vehicle

__all__ = ["register", "connection", "connection_args", "connect_args", "takeover_arg",
           "connected"]


def connect_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--connect", required=True, metavar="CONN",
                        help="mavutil connection: udpin:HOST:PORT, udpout:HOST:PORT, "
                             "tcp:HOST:PORT, tcpin:HOST:PORT or a serial device")
    parser.add_argument("--timeout", type=SECONDS, default=10.0, metavar="S",
                        help="seconds to wait for the vehicle's heartbeat and the base of "
                             "each transfer's deadline (default 10)")
    connection_args(parser)
    parser.add_argument("--firmware", choices=FIRMWARES,
                        help="mission profile to use whatever the HEARTBEAT says (warned)")
    parser.add_argument("--json", action="store_true",
                        help="print the result as one JSON object instead of a line")


def register(subparsers: Any) -> None:
    """Install ``upload``, ``download`` and ``clear``."""
    up = subparsers.add_parser("upload", help="upload a mission file and verify it")
    up.add_argument("file", type=Path)
    connect_args(up)
    up.add_argument("--verify", action=argparse.BooleanOptionalAction, default=True,
                    help="read the mission back and compare item by item (default on)")
    up.add_argument("--retries", type=int_at_least(0, 20), default=3, metavar="N",
                    help="attempts after a failed transfer, each from the start (default 3)")
    up.add_argument("--backup", type=Path, metavar="FILE",
                    help="where the vehicle's mission is saved before it is replaced "
                         "(.waypoints; default out/backup-SYSID-UTCTIME.waypoints)")
    up.add_argument("--restore", choices=RESTORES, default="backup",
                    help="if the upload fails or is interrupted: upload the backup again "
                         "(default) or clear the vehicle's mission; either is verified")
    up.add_argument("--dem", type=Path, action=DemOption, metavar="DEM",
                    help="serve this DEM to the vehicle's terrain requests while connected "
                         "(ArduPilot terrain-frame missions; repeatable: tiles)")
    takeover_arg(up)
    up.set_defaults(func=run_upload)
    down = subparsers.add_parser("download", help="download the vehicle's mission to a file")
    connect_args(down)
    down.add_argument("--out", type=Path, required=True, help=".waypoints or .plan file")
    down.set_defaults(func=run_download)
    clear = subparsers.add_parser("clear", help="delete the vehicle's mission")
    connect_args(clear)
    takeover_arg(clear)
    clear.set_defaults(func=run_clear)


def takeover_arg(parser: argparse.ArgumentParser) -> None:
    """``--takeover N``: the one way to change the mission of an armed or flying vehicle."""
    parser.add_argument("--takeover", type=int_at_least(0), metavar="ITEM",
                        help="act on a vehicle that is armed or flying (another ground "
                             "station's flight): only when it is flying item ITEM")


def _gate(args: argparse.Namespace) -> GateOptions:
    from gcs_planner.app import GateOptions

    return GateOptions(takeover_item=args.takeover)


def connection_args(parser: argparse.ArgumentParser) -> None:
    """``--baud``, ``--heartbeat-timeout`` and the MAVLink ids, for every command that
    reaches a vehicle."""
    parser.add_argument("--baud", type=int_at_least(1), default=57600, help="serial baud")
    parser.add_argument("--heartbeat-timeout", type=SECONDS, metavar="S",
                        help="seconds to wait for the heartbeat (default --timeout)")
    parser.add_argument("--target-system", type=int_at_least(1, 255), metavar="ID",
                        help="the vehicle's system id on a shared link (default: the first "
                             "vehicle heard)")
    parser.add_argument("--target-component", type=int_at_least(1, 255), metavar="ID",
                        help="the vehicle's component id (default: the autopilot heard)")
    parser.add_argument("--gcs-sysid", type=int_at_least(1, 255), default=255, metavar="ID",
                        help="our own system id (default 255); refused when another ground "
                             "station on the link uses it")
    sign_args(parser)


def connection(args: argparse.Namespace, url: str | None = None) -> Connection:
    """The ``Connection`` of ``url`` (default ``--connect``), ``--baud``, the timeouts and
    ``--firmware``: the one way every command reaches a vehicle."""
    from gcs_planner.app import Connection, Firmware

    heartbeat = args.timeout if args.heartbeat_timeout is None else args.heartbeat_timeout
    return Connection(url or args.connect, baud=args.baud, heartbeat_s=heartbeat,
                      transfer_s=args.timeout,
                      firmware=None if args.firmware is None else Firmware.parse(args.firmware),
                      target_system=args.target_system,
                      target_component=args.target_component, gcs_sysid=args.gcs_sysid,
                      sign=getattr(args, "sign", None))


def connected(ui: Ui) -> Callable[[Vehicle], None]:
    """Say which vehicle answered (and warn when its profile was overridden or guessed)."""

    def note(vehicle: Vehicle) -> None:
        if vehicle.note:
            ui.warn(vehicle.note)
        if not ui.quiet:
            ui.err.print(f"vehicle {vehicle.peer}: {vehicle.firmware.name}")

    return note


def _result(ui: Ui, args: argparse.Namespace, line: str, data: Callable[[], dict[str, Any]]
            ) -> None:
    """The line, or with ``--json`` the document ``data`` builds (``app.serialize``)."""
    if args.json:
        ui.print_json(data())
    else:
        ui.out.print(line)


def _backup_note(ui: Ui) -> Callable[[Path, Mission], None]:
    """Say where the vehicle's mission was saved."""

    def note(path: Path, backup: Mission) -> None:
        if not ui.quiet:
            ui.err.print(f"backup of the vehicle's mission ({mission_count_text(backup)}) "
                         f"saved to {path}")

    return note


def _upload_line(report: UploadReport) -> str:
    state = "verified" if report.verified else "accepted, not verified"
    split = f"backup {report.backup_s:.2f} s, upload {report.upload_s:.2f} s"
    if report.verify_s:
        split += f", verify {report.verify_s:.2f} s"
    if report.retries:
        split += f"; {report.retries} {'retry' if report.retries == 1 else 'retries'}"
    return (f"uploaded {items_text(report.mission_items, report.home_row)} to "
            f"{report.firmware.name}: {state} in {report.elapsed_s:.2f} s ({split})")


def run_upload(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import serialize
    from gcs_planner.app.terrain import load_terrain
    from gcs_planner.app.vehicle import upload_file
    from gcs_planner.cli.vehicle import preflight_shower

    seen: list[Preflight] = []
    with stage_progress(ui) as progress:
        done = upload_file(
            args.file, connection(args), verify=args.verify, retries=args.retries,
            restore=args.restore, backup_path=args.backup, progress=progress, warn=ui.warn,
            on_vehicle=connected(ui), on_backup=_backup_note(ui),
            terrain=load_terrain(args.dem), gate=_gate(args),
            on_preflight=preflight_shower(ui, seen))
    _result(ui, args, _upload_line(done.report), lambda: serialize.upload_json(
        args.command, args.file, done, seen[-1] if seen else None))
    return 0


def run_download(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import serialize
    from gcs_planner.app.vehicle import download

    with ui.progress("Download", 0) as progress:
        done = download(connection(args), args.out, progress=progress,
                        on_vehicle=connected(ui))
    _result(ui, args, f"downloaded {mission_count_text(done.mission)} to {args.out}",
            lambda: serialize.download_json(args.command, done))
    return 0


def run_clear(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import serialize
    from gcs_planner.app.vehicle import clear
    from gcs_planner.cli.vehicle import preflight_shower

    seen: list[Preflight] = []
    firmware = clear(connection(args), on_vehicle=connected(ui), gate=_gate(args),
                     on_preflight=preflight_shower(ui, seen))
    _result(ui, args, "vehicle mission cleared", lambda: serialize.clear_json(
        args.command, firmware, seen[-1] if seen else None))
    return 0
