"""``sim``: be a simulated vehicle on a real MAVLink connection until Ctrl-C."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from gcs_planner import vehicle_ops
from gcs_planner.cli.link import FIRMWARE_CHOICES
from gcs_planner.cli.ui import PROBABILITY, SPEEDUP, Ui, int_at_least
from gcs_planner.errors import InputError
from gcs_planner.link import FaultConfig
from gcs_planner.link.sim import SimConfig, SimServer, SimVehicle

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
    sim.add_argument("--home", metavar="LAT,LON[,ALT]",
                     help="where the vehicle boots, degrees and metres AMSL (default "
                          f"{_DEFAULT.lat_deg:g},{_DEFAULT.lon_deg:g}); without ALT: the "
                          "ground height of --dem there, else 0 m")
    sim.add_argument("--dem", type=Path, metavar="PATH",
                     help="DEM file or folder: ground for --home without ALT, for landing "
                          "and for terrain-relative items")
    sim.set_defaults(func=run_sim)


_DEFAULT = SimConfig().home


def parse_home(text: str) -> tuple[float, float, float | None]:
    """``"LAT,LON[,ALT]"`` to degrees and metres (None: no ALT); InputError naming --home."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in (2, 3):
        raise InputError(f"expected LAT,LON or LAT,LON,ALT, got {text!r}", field="home")
    values: list[float] = []
    for name, part in zip(("latitude", "longitude", "altitude"), parts, strict=False):
        try:
            value = float(part)
        except ValueError:
            raise InputError(f"{name} is not a number: {part!r}", field="home") from None
        if not math.isfinite(value):
            raise InputError(f"{name} must be finite, got {part!r}", field="home")
        values.append(value)
    lat, lon = values[0], values[1]
    if not -90.0 <= lat <= 90.0:
        raise InputError(f"latitude {lat:g} is outside -90..90", field="home")
    if not -180.0 <= lon <= 180.0:
        raise InputError(f"longitude {lon:g} is outside -180..180", field="home")
    alt = values[2] if len(values) == 3 else None
    if alt is not None and not -1000.0 <= alt <= 10_000.0:
        raise InputError(f"altitude {alt:g} m is outside -1000..10000", field="home")
    return lat, lon, alt


def sim_config(args: argparse.Namespace) -> SimConfig:
    """The SimConfig of ``sim``'s options; InputError names --home or --dem when bad."""
    return vehicle_ops.sim_config(args.profile, home=None if args.home is None
                                  else parse_home(args.home), dem=args.dem,
                                  capacity=args.capacity, speedup=args.speedup)


def run_sim(args: argparse.Namespace, ui: Ui) -> int:
    faults = FaultConfig(loss=args.loss, duplicate=args.duplicate, reorder=args.reorder,
                         delay_s=args.delay / 1000.0)
    config = sim_config(args)
    h = config.home
    with SimServer(SimVehicle(config), args.listen, faults=faults, seed=args.seed) as server:
        ui.err.print(f"simulated {args.profile} vehicle on {args.listen} at "
                     f"{h.lat_deg:.7f},{h.lon_deg:.7f}, {h.alt_amsl_m:.2f} m AMSL "
                     "(Ctrl-C stops)", soft_wrap=True)
        server.serve_forever()  # OperationError (exit 1, one line) if the sim thread dies
    return 0
