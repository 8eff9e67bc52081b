"""``upload``, ``download`` and ``clear``: talk to a vehicle."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

from gcs_planner.cli.ui import (
    SECONDS,
    Ui,
    int_at_least,
    items_text,
    mission_count_text,
    stage_progress,
)
from gcs_planner.errors import InputError, Interrupted
from gcs_planner.fileio import require_folder
from gcs_planner.link import (
    Timeouts,
    UploadReport,
    VehicleLink,
    clear_mission,
    download_mission,
    upload_mission,
)
from gcs_planner.link.backup import backup_saver
from gcs_planner.mission import Firmware, Mission, mission_warnings
from gcs_planner.mission.files import load_mission, save_mission
from gcs_planner.mission.profiles import PROFILES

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
    up.add_argument("--retries", type=int_at_least(0, 20), default=3, metavar="N",
                    help="attempts after a failed transfer, each from the start (default 3)")
    up.add_argument("--backup", type=Path, metavar="FILE",
                    help="where the vehicle's mission is saved before it is replaced "
                         "(.waypoints; default out/backup-SYSID-UTCTIME.waypoints)")
    up.add_argument("--restore", choices=("backup", "clear"), default="backup",
                    help="if the upload fails or is interrupted: upload the backup again "
                         "(default) or clear the vehicle's mission; either is verified")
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


def _check_backup(path: Path | None) -> None:
    if path is None:
        return
    if path.suffix.lower() not in (".waypoints", ".txt"):
        raise InputError("a backup is written as .waypoints", path=str(path), field="backup")
    require_folder(path, field="backup")


def _backup_note(ui: Ui, written: list[Path]) -> Callable[[Path, Mission], None]:
    """Say where the vehicle's mission was saved (and remember it for ``--json``)."""

    def note(path: Path, backup: Mission) -> None:
        written.append(path)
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
    mission = load_mission(args.file)  # a bad file fails before any connection opens
    _check_backup(args.backup)
    for warning in mission_warnings(mission):
        ui.warn(warning)
    timeouts = Timeouts(base_s=args.timeout)
    written: list[Path] = []
    with _open(args, ui) as link, stage_progress(ui) as progress:
        report = upload_mission(
            link, mission, verify=args.verify, timeouts=timeouts, progress=progress,
            retries=args.retries, restore=args.restore,
            on_backup=backup_saver(args.backup, link.require_vehicle().peer.system,
                                    _backup_note(ui, written)))
    _result(ui, args, _upload_line(report), {
        "file": str(args.file), "count": report.mission_items, "home_row": report.home_row,
        "firmware": report.firmware.name, "acked": report.acked, "verified": report.verified,
        "retries": report.retries, "backup": str(written[0]) if written else None,
        "backup_count": None if report.backup is None else len(report.backup.items),
        "elapsed_s": report.elapsed_s, "backup_s": report.backup_s,
        "upload_s": report.upload_s, "verify_s": report.verify_s})
    return 0


def _check_out(path: Path) -> None:
    if path.suffix.lower() not in OUT_SUFFIXES:
        raise InputError("expected a .waypoints or .plan file", path=str(path), field="out")
    require_folder(path, field="out")


def run_download(args: argparse.Namespace, ui: Ui) -> int:
    _check_out(args.out)  # before connecting: never download what cannot be written
    with _open(args, ui) as link, ui.progress("Download", 0) as progress:
        try:
            mission = download_mission(link, timeouts=Timeouts(base_s=args.timeout),
                                       progress=progress)
        except Interrupted as err:
            raise Interrupted(f"{err}; no file written") from None
    save_mission(mission, args.out)
    home_row = PROFILES[mission.firmware].home_item and bool(mission.items or mission.home)
    _result(ui, args, f"downloaded {mission_count_text(mission)} to {args.out}",
            {"file": str(args.out), "count": len(mission.items), "home_row": home_row,
             "firmware": mission.firmware.name})
    return 0


def run_clear(args: argparse.Namespace, ui: Ui) -> int:
    with _open(args, ui) as link:
        clear_mission(link, timeouts=Timeouts(base_s=args.timeout))
        firmware = link.require_vehicle().firmware
    _result(ui, args, "vehicle mission cleared", {"cleared": True, "firmware": firmware.name})
    return 0
