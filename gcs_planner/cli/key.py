"""``key new|list|remove|import``: the MAVLink 2 signing keys (docs/safety.md, Signing)."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from gcs_planner.cli.ui import Ui
from gcs_planner.errors import InputError

if TYPE_CHECKING:  # the app loads when a command runs
    from gcs_planner.app.keys import KeyInfo

__all__ = ["register", "read_passphrase"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Install ``key`` and its subcommands."""
    key = subparsers.add_parser(
        "key", help="MAVLink 2 signing keys: new, list, remove, import",
        description="Keys live in $XDG_CONFIG_HOME/gcs-planner/keys (default ~/.config), one "
                    "0600 file each in a 0700 folder; their bytes are never printed.")
    sub = key.add_subparsers(dest="key_command", metavar="ACTION", required=True)
    new = sub.add_parser("new", help="a new key of 32 random bytes")
    new.add_argument("name")
    new.add_argument("--json", action="store_true", help="print the key's entry as JSON")
    new.set_defaults(func=run_new)
    listed = sub.add_parser("list", help="name, created and fingerprint of every key")
    listed.add_argument("--json", action="store_true", help="print the list as JSON")
    listed.set_defaults(func=run_list)
    remove = sub.add_parser("remove", help="delete a key (a vehicle set up with it keeps "
                            "it until 'signing remove')")
    remove.add_argument("name")
    remove.set_defaults(func=run_remove)
    imported = sub.add_parser("import", help="the key MAVProxy and Mission Planner derive "
                              "from a passphrase (SHA-256 of it)")
    imported.add_argument("name")
    imported.add_argument("--passphrase", action="store_true", required=True,
                          help="read the passphrase from a prompt (or one line of stdin), "
                               "never from the command line")
    imported.add_argument("--json", action="store_true", help="print the key's entry as JSON")
    imported.set_defaults(func=run_import)


def _line(info: KeyInfo) -> str:
    return (f"{info.name}  {info.created.strftime('%Y-%m-%d %H:%M:%S')} UTC  "
            f"fingerprint {info.fingerprint}")


def _show(ui: Ui, args: argparse.Namespace, verb: str, info: KeyInfo) -> int:
    from gcs_planner.app.serialize.keys import key_json

    if args.json:
        ui.print_json(key_json(info))
    else:
        ui.out.print(f"{verb} key {_line(info)}", soft_wrap=True)
    return 0


def run_new(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.keys import new_key

    return _show(ui, args, "new", new_key(args.name))


def read_passphrase() -> str:
    """The passphrase from a prompt without echo on a terminal, else one line of stdin."""
    if sys.stdin.isatty():
        import getpass

        return getpass.getpass("passphrase: ")
    line = sys.stdin.readline()
    if not line:
        raise InputError("no passphrase on stdin", field="--passphrase")
    return line.rstrip("\r\n")


def run_import(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.keys import import_passphrase

    return _show(ui, args, "imported", import_passphrase(args.name, read_passphrase()))


def run_list(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.keys import keys_folder, list_keys
    from gcs_planner.app.serialize.keys import key_list_json

    folder, found = keys_folder(), list_keys()
    if args.json:
        ui.print_json(key_list_json(folder, found))
    elif not found:
        ui.out.print(f"no keys in {folder} ('key new NAME' makes one)", soft_wrap=True)
    else:
        for info in found:
            ui.out.print(_line(info), soft_wrap=True)
    return 0


def run_remove(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.keys import remove_key

    path = remove_key(args.name)
    ui.out.print(f"removed key {args.name} ({path})", soft_wrap=True)
    return 0
