"""Seconds to upload and verify 10, 100 and 700 items at 0, 10 and 30 % loss, on loopback UDP.

The simulator runs behind the seeded fault shim (loss in both directions, so a request and
its item each may be lost) with loopback-speed re-requests; real autopilots re-request every
0.25 s (PX4) or 1 s (ArduPilot), which on a lossy radio adds about
``items * p / (1 - p) * interval`` seconds. Prints a rich table of medians.

    python bench/link_throughput.py [--runs 3] [--profile px4|ardupilot] [--rerequest-ms 20]
"""

from __future__ import annotations

import argparse
import socket
import statistics
import time

from rich.console import Console
from rich.table import Table

from gcs_planner.link import FaultConfig, Timeouts, VehicleLink, upload_mission
from gcs_planner.link.sim import SimConfig, SimServer, SimVehicle, vehicle_profile
from gcs_planner.mission import Home, Mission
from gcs_planner.mission.items import MissionItem

SIZES = (10, 100, 700)
LOSSES = (0.0, 0.1, 0.3)


def _mission(n: int, firmware) -> Mission:
    items = tuple(MissionItem(seq=i, frame=0, command=16, x=461_000_000 + 100 * i,
                              y=-299_000_000 - 100 * i, z=500.0 + i) for i in range(n))
    return Mission(items, Home.from_deg(46.1, -29.9, 420.0), firmware)


def _port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def one_run(n: int, loss: float, *, profile: str, rerequest_s: float, seed: int) -> float:
    """Seconds for one verified upload of ``n`` items at ``loss``."""
    prof = vehicle_profile(profile).with_timing(rerequest_s=rerequest_s)
    port = _port()
    faults = FaultConfig(loss=loss)
    timeouts = Timeouts(ack_s=0.1, item_retry_s=rerequest_s, idle_s=2.0, per_item_s=0.2)
    vehicle = SimVehicle(SimConfig(profile=prof))
    with SimServer(vehicle, f"udpin:127.0.0.1:{port}", faults=faults, seed=seed), \
            VehicleLink.open(f"udpout:127.0.0.1:{port}") as link:
        link.wait_vehicle(5.0)
        t0 = time.perf_counter()
        report = upload_mission(link, _mission(n, prof.firmware), timeouts=timeouts)
        elapsed = time.perf_counter() - t0
    assert report.verified
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--profile", choices=("px4", "ardupilot"), default="px4")
    parser.add_argument("--rerequest-ms", type=float, default=20.0)
    args = parser.parse_args()
    table = Table(title=f"upload + verify, seconds (median of {args.runs}; {args.profile} "
                        f"sim, re-request {args.rerequest_ms:g} ms, loopback UDP)")
    table.add_column("items", justify="right")
    for loss in LOSSES:
        table.add_column(f"{loss:.0%} loss", justify="right")
    for n in SIZES:
        row = [str(n)]
        for loss in LOSSES:
            times = [one_run(n, loss, profile=args.profile, rerequest_s=args.rerequest_ms / 1e3,
                             seed=run) for run in range(args.runs)]
            row.append(f"{statistics.median(times):.3f}")
        table.add_row(*row)
    Console().print(table)


if __name__ == "__main__":
    main()
