"""``gcs-planner backups``: the vehicle missions saved before our uploads replaced them."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from gcs_planner.cli.ui import Ui

if TYPE_CHECKING:  # rich and the app load when the command runs
    from rich.table import Table

    from gcs_planner.app import BackupFile

__all__ = ["register", "backups_table"]


def register(subparsers: argparse._SubParsersAction) -> None:
    backups = subparsers.add_parser(
        "backups", help="list the vehicle missions saved before each upload (newest first)",
        description="Every upload first saves the vehicle's mission in the state folder "
                    "($XDG_STATE_HOME/gcs-planner/backups, default "
                    "~/.local/state/gcs-planner/backups); 'upload FILE' puts one back.")
    backups.add_argument("--json", action="store_true", help="print the list as JSON")
    backups.set_defaults(func=run_backups)


def _vehicle(backup: BackupFile) -> str:
    if backup.system is None:
        return "?"
    return f"sysid {backup.system}" + (f" ({backup.vehicle})" if backup.vehicle else "")


def backups_table(backups: list[BackupFile], *, title: str = "") -> Table:
    """File name (the folder is in the title), vehicle (system id, fleet name), UTC time
    and item count, one row each."""
    from rich import box
    from rich.table import Table

    table = Table(title=title or None, box=box.SIMPLE_HEAD, pad_edge=False)
    for name in ("file", "vehicle", "time (UTC)", "items"):
        table.add_column(name, justify="right" if name == "items" else "left",
                         no_wrap=name != "file", overflow="fold")
    for backup in backups:
        table.add_row(backup.path.name, _vehicle(backup),
                      backup.time.strftime("%Y-%m-%d %H:%M:%S"),
                      "unreadable" if backup.items is None else str(backup.items))
    return table


def run_backups(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import backup_folder, list_backups
    from gcs_planner.app.serialize import backups_json

    folder = backup_folder()
    found = list_backups(folder)
    if args.json:
        ui.print_json(backups_json(folder, found))
    elif not found:
        ui.out.print(f"no backups in {folder}")
    else:
        ui.out.print(backups_table(found, title=f"{len(found)} backups in {folder}"))
    return 0
