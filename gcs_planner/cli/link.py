"""``upload``, ``download`` and ``clear``: talk to a vehicle."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from gcs_planner.cli.ui import SECONDS, Ui, int_at_least
from gcs_planner.errors import InputError
from gcs_planner.link import (
    Timeouts,
    VehicleLink,
    clear_mission,
    download_mission,
    upload_mission,
)
from gcs_planner.mission import Firmware, mission_warnings
from gcs_planner.mission.files import load_mission, save_mission

__all__ = ["register"]

OUT_SUFFIXES = (".waypoints", ".txt", ".mission", ".plan")
FIRMWARE_CHOICES = tuple(f.name.lower() for f in Firmware)


def _connect_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--connect", required=True, metavar="CONN",
                        help="mavutil connection: udpin:HOST:PORT, udpout:HOST:PORT, "
                             "tcp:HOST:PORT, tcpin:HOST:PORT or a serial device")
    parser.add_argument("--baud", type=int_at_least(1), default=57600, help="serial baud")
    parser.add_argument("--timeout", type=SECONDS, default=10.0, metavar="S",
                        help="seconds to wait for the vehicle's heartbeat and the base of "
                             "each transfer's deadline (default 10)")
    parser.add_argument("--firmware", choices=FIRMWARE_CHOICES,
                        help="mission profile to use whatever the HEARTBEAT says (warned)")
    parser.add_argument("--json", action="store_true",
                        help="print the result as one JSON object instead of a line")


def register(subparsers: Any) -> None:
    """Install ``upload``, ``download`` and ``clear``."""
    up = subparsers.add_parser("upload", help="upload a mission file and verify it")
    up.add_argument("file", type=Path)
    _connect_args(up)
    up.add_argument("--verify", action=argparse.BooleanOptionalAction, default=True,
                    help="read the mission back and compare item by item (default on)")
    up.set_defaults(func=run_upload)
    down = subparsers.add_parser("download", help="download the vehicle's mission to a file")
    _connect_args(down)
    down.add_argument("--out", type=Path, required=True, help=".waypoints or .plan file")
    down.set_defaults(func=run_download)
    clear = subparsers.add_parser("clear", help="delete the vehicle's mission")
    _connect_args(clear)
    clear.set_defaults(func=run_clear)


def _open(args: argparse.Namespace, ui: Ui) -> VehicleLink:
    link = VehicleLink.open(args.connect, baud=args.baud)
    override = None if args.firmware is None else Firmware.parse(args.firmware)
    try:
        vehicle = link.wait_vehicle(args.timeout, firmware=override)
    except BaseException:
        link.close()
        raise
    if vehicle.note:
        ui.warn(vehicle.note)
    if not ui.quiet:
        ui.err.print(f"vehicle {vehicle.peer}: {vehicle.firmware.name}")
    return link


def _result(ui: Ui, args: argparse.Namespace, line: str, data: dict[str, Any]) -> None:
    if args.json:
        ui.print_json({"command": args.command, **data})
    else:
        ui.out.print(line)


def run_upload(args: argparse.Namespace, ui: Ui) -> int:
    mission = load_mission(args.file)  # a bad file fails before any connection opens
    for warning in mission_warnings(mission):
        ui.warn(warning)
    timeouts = Timeouts(base_s=args.timeout)
    with _open(args, ui) as link, ui.progress("Upload", len(mission.items)) as progress:
        report = upload_mission(link, mission, verify=args.verify, timeouts=timeouts,
                                progress=progress)
    state = "verified" if report.verified else "accepted, not verified"
    _result(ui, args, f"uploaded {report.count} items to {report.firmware.name}: {state}",
            {"file": str(args.file), "count": report.count, "firmware": report.firmware.name,
             "acked": report.acked, "verified": report.verified})
    return 0


def _check_out(path: Path) -> None:
    if path.suffix.lower() not in OUT_SUFFIXES:
        raise InputError("expected a .waypoints or .plan file", path=str(path), field="out")
    folder = path.parent
    if not folder.is_dir():
        problem = "is not a folder" if folder.exists() else "does not exist"
        raise InputError(f"folder {str(folder)!r} {problem}", path=str(path), field="out")


def run_download(args: argparse.Namespace, ui: Ui) -> int:
    _check_out(args.out)  # before connecting: never download what cannot be written
    with _open(args, ui) as link, ui.progress("Download", 0) as progress:
        mission = download_mission(link, timeouts=Timeouts(base_s=args.timeout),
                                   progress=progress)
    save_mission(mission, args.out)
    _result(ui, args, f"downloaded {len(mission.items)} items to {args.out}",
            {"file": str(args.out), "count": len(mission.items),
             "firmware": mission.firmware.name})
    return 0


def run_clear(args: argparse.Namespace, ui: Ui) -> int:
    with _open(args, ui) as link:
        clear_mission(link, timeouts=Timeouts(base_s=args.timeout))
        firmware = link.require_vehicle().firmware
    _result(ui, args, "vehicle mission cleared", {"cleared": True, "firmware": firmware.name})
    return 0
