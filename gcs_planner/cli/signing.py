"""``signing setup|remove``: give a vehicle our signing key, or take its key away."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from gcs_planner.cli.ui import Ui

if TYPE_CHECKING:  # the app loads when a command runs
    from gcs_planner.app.keys import Signed

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Install ``signing setup`` and ``signing remove``."""
    from gcs_planner.cli.link import connect_args

    signing = subparsers.add_parser(
        "signing", help="MAVLink 2 signing on the vehicle: setup, remove",
        description="SETUP_SIGNING carries the key in clear: only over the vehicle's USB or "
                    "serial port (SITL: SERIAL0) unless --force.")
    sub = signing.add_subparsers(dest="signing_command", metavar="ACTION", required=True)
    setup = sub.add_parser("setup", help="give the vehicle a key (SETUP_SIGNING, re-sent "
                           "until it answers signed) and check signed traffic")
    connect_args(setup)
    setup.add_argument("--key", required=True, metavar="NAME", help="a key of 'key list'")
    setup.add_argument("--force", action="store_true",
                       help="send SETUP_SIGNING over a link that is not USB/serial")
    setup.set_defaults(func=run_setup)
    remove = sub.add_parser("remove", help="take the vehicle's key away (SETUP_SIGNING with "
                            "an all-zero key)")
    connect_args(remove)
    remove.add_argument("--key", metavar="NAME",
                        help="sign our packets with the vehicle's key (default unsigned, "
                             "which its USB port accepts)")
    remove.add_argument("--force", action="store_true",
                        help="send SETUP_SIGNING over a link that is not USB/serial")
    remove.set_defaults(func=run_remove)


def _show(ui: Ui, args: argparse.Namespace, signed: Signed, line: str) -> int:
    from gcs_planner.app.serialize.keys import signed_json

    if args.json:
        ui.print_json(signed_json(f"signing {args.signing_command}", signed))
    else:
        ui.out.print(line, soft_wrap=True)
    return 0


def run_setup(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.keys import setup_signing
    from gcs_planner.cli.link import connected, connection

    signed = setup_signing(connection(args), args.key, force=args.force,
                           on_vehicle=connected(ui))
    assert signed.key is not None
    return _show(ui, args, signed,
                 f"vehicle {signed.vehicle.peer} signs with key {signed.key.name} "
                 f"(fingerprint {signed.key.fingerprint}): signed traffic verified after "
                 f"{signed.report.sends} SETUP_SIGNING")


def run_remove(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app.keys import remove_signing
    from gcs_planner.cli.link import connected, connection

    signed = remove_signing(connection(args), args.key, force=args.force,
                            on_vehicle=connected(ui))
    return _show(ui, args, signed,
                 f"vehicle {signed.vehicle.peer} no longer signs (its HEARTBEATs arrive "
                 f"unsigned after {signed.report.sends} SETUP_SIGNING)")
