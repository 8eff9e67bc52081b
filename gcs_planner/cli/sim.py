"""``sim``: be a simulated vehicle on one or more MAVLink connections until Ctrl-C (exit 0);
with ``--key`` it enforces MAVLink 2 signing as ArduPilot does (docs/simulator.md)."""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.app.choices import AIRFRAMES, FIRMWARES, GPS_FIXES, SIM_HOME_DEG
from gcs_planner.app.terrain import DemOption
from gcs_planner.cli.args import PROBABILITY, SPEEDUP, int_at_least
from gcs_planner.cli.ui import Ui
from gcs_planner.errors import InputError

if TYPE_CHECKING:  # the simulator loads when the command runs
    from gcs_planner.app import SimConfig

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Install ``sim``."""
    sim = subparsers.add_parser("sim", help="run a simulated vehicle until Ctrl-C")
    sim.add_argument("--listen", required=True, metavar="CONNECTION", action="append",
                     help="e.g. udpin:127.0.0.1:14550 (GCS then uses udpout:...); repeat it "
                          "for more ground station ports, like SITL's SERIAL0..2")
    sim.add_argument("--profile", choices=FIRMWARES, default="ardupilot")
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
                          f"{SIM_HOME_DEG[0]:g},{SIM_HOME_DEG[1]:g}); without ALT: the "
                          "ground height of --dem there, else 0 m")
    sim.add_argument("--dem", type=Path, action=DemOption, metavar="PATH",
                     help="DEM file, folder or .vrt (repeat for tiles): ground for --home "
                          "without ALT, for landing and for terrain-relative items")
    sim.add_argument("--airframe", choices=AIRFRAMES, default="quadrotor",
                     metavar="TYPE", help="MAV_TYPE the HEARTBEAT reports (quadrotor, "
                                          "hexarotor, fixed_wing, ...; default quadrotor); "
                                          "on the ArduPilot profile a fixed wing flies as "
                                          "ArduPlane")
    sim.add_argument("--gps-fix", choices=GPS_FIXES, default="3d",
                     help="the best fix the GPS ever reaches; below 3d the vehicle never has "
                          "a position and refuses to arm (default 3d)")
    sim.add_argument("--battery", type=_percent, default=100.0, metavar="PCT",
                     help="battery charge at boot, percent (default 100); drains slowly "
                          "while armed")
    sim.add_argument("--key", metavar="NAME",
                     help="boot with signing key NAME ('gcs-planner key list'): unsigned and "
                          "wrongly signed packets are dropped except on the USB ports, and "
                          "everything the vehicle sends is signed; without it the vehicle "
                          "has no key until a SETUP_SIGNING gives it one")
    sim.add_argument("--usb", type=_ports, default=(0,), metavar="N[,N...]|none",
                     help="the --listen ports (0 = the first) that are USB for signing, as "
                          "SITL's SERIAL0 (default 0); 'none' for none")
    sim.set_defaults(func=run_sim)


def _ports(text: str) -> tuple[int, ...]:
    if text.strip().lower() == "none":
        return ()
    try:
        ports = tuple(int(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected port indexes like 0 or 0,2, or 'none'; "
                                         f"got {text!r}") from None
    if any(p < 0 for p in ports):
        raise argparse.ArgumentTypeError(f"port indexes are >= 0, got {text!r}")
    return ports


def _percent(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and 0.0 <= value <= 100.0):
        raise argparse.ArgumentTypeError(f"must be a percentage in 0..100, got {text!r}")
    return value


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
    from gcs_planner.app.keys import load_key
    from gcs_planner.app.simulate import sim_config as config

    usb = getattr(args, "usb", (0,))
    listen = getattr(args, "listen", None) or [""]
    if any(p >= len(listen) for p in usb):
        raise InputError(f"--usb {','.join(map(str, usb))}: there are {len(listen)} --listen "
                         f"ports, numbered from 0", field="usb")
    built = config(args.profile, home=None if args.home is None else parse_home(args.home),
                   dem=args.dem, capacity=args.capacity, speedup=args.speedup,
                   airframe=args.airframe, gps_fix=args.gps_fix, battery_pct=args.battery)
    name = getattr(args, "key", None)
    key = None if name is None else load_key(name).secret
    return dataclasses.replace(built, signing_key=key, usb_ports=usb)


def run_sim(args: argparse.Namespace, ui: Ui) -> int:
    """Serve until Ctrl-C, which is how a simulator is meant to stop: exit 0."""
    from gcs_planner.app.simulate import simulator

    config = sim_config(args)
    h = config.home
    ports = ", ".join(args.listen)
    try:
        with simulator(config, args.listen, loss=args.loss, duplicate=args.duplicate,
                       reorder=args.reorder, delay_s=args.delay / 1000.0,
                       seed=args.seed) as server:
            ui.err.print(f"simulated {args.profile} vehicle on {ports} at "
                         f"{h.lat_deg:.7f},{h.lon_deg:.7f}, {h.alt_amsl_m:.2f} m AMSL "
                         "(Ctrl-C stops)", soft_wrap=True)
            ui.err.print(_signing_note(args, server.signing.stats()), soft_wrap=True)
            try:
                server.serve_forever()  # OperationError (exit 1, one line) if it dies
            finally:
                ui.err.print(server.signing.stats().line(), soft_wrap=True)
    except KeyboardInterrupt:  # the sockets are closed by the with block on its way out
        ui.err.print("simulated vehicle stopped")
    return 0


def _signing_note(args: argparse.Namespace, stats: Any) -> str:
    usb = ", ".join(args.listen[p] for p in args.usb) or "none"
    if stats.signing:
        return (f"signing with key {args.key} (fingerprint {stats.fingerprint}); USB "
                f"ports, which accept unsigned packets: {usb}")
    return f"no signing key (a SETUP_SIGNING gives one); USB ports: {usb}"
