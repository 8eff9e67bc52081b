"""``sim``: be a simulated vehicle on a real MAVLink connection until Ctrl-C."""

from __future__ import annotations

import argparse
from typing import Any

from gcs_planner.cli.link import FIRMWARE_CHOICES
from gcs_planner.cli.ui import PROBABILITY, SPEEDUP, Ui, int_at_least
from gcs_planner.link import FaultConfig
from gcs_planner.link.sim import SimConfig, SimServer, SimVehicle, vehicle_profile

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Install ``sim``."""
    sim = subparsers.add_parser("sim", help="run a simulated vehicle until Ctrl-C")
    sim.add_argument("--listen", required=True, metavar="CONNECTION",
                     help="e.g. udpin:127.0.0.1:14550 (GCS then uses udpout:...)")
    sim.add_argument("--profile", choices=FIRMWARE_CHOICES, default="ardupilot")
    for name in ("loss", "duplicate", "reorder"):
        sim.add_argument(f"--{name}", type=PROBABILITY, default=0.0, metavar="P",
                         help=f"{name} probability per packet, each direction")
    sim.add_argument("--delay", type=int_at_least(0), default=0, metavar="MS",
                     help="delay of every packet in milliseconds")
    sim.add_argument("--seed", type=int_at_least(0), default=0, help="seed of the fault shim")
    sim.add_argument("--capacity", type=int_at_least(1), default=None, metavar="N",
                     help="most items the vehicle stores (more: NO_SPACE)")
    sim.add_argument("--speedup", type=SPEEDUP, default=1.0, metavar="K",
                     help="simulated flight time runs K times faster")
    sim.set_defaults(func=run_sim)


def run_sim(args: argparse.Namespace, ui: Ui) -> int:
    faults = FaultConfig(loss=args.loss, duplicate=args.duplicate, reorder=args.reorder,
                         delay_s=args.delay / 1000.0)
    config = SimConfig(profile=vehicle_profile(args.profile), capacity=args.capacity,
                       speedup=args.speedup)
    with SimServer(SimVehicle(config), args.listen, faults=faults, seed=args.seed) as server:
        ui.err.print(f"simulated {args.profile} vehicle on {args.listen} (Ctrl-C stops)")
        server.serve_forever()  # OperationError (exit 1, one line) if the sim thread dies
    return 0
