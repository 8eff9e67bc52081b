"""Seconds to upload and verify 10, 100 and 700 items at 0, 10 and 30 % loss, on loopback UDP.

The simulator runs behind the seeded fault shim (loss in both directions, so a request and
its item each may be lost). Which timers a table used is in its title:

- default: loopback-speed timers. The simulator re-requests a missing item after
  ``--rerequest-ms`` (20 ms) and the GCS re-requests during the verify download as often;
  GCS ``ack_s`` 0.1 s, ``idle_s`` 2 s. This measures the protocol and our code, not the radio.
- ``--real-timers``: the profiles' own re-request timers (ArduPilot 1 s, PX4 0.25 s) and the
  GCS's default ``Timeouts()`` (item re-request 0.25 s, ``ack_s`` 1.5 s, ``idle_s`` 3 s), with
  only the overall deadline widened (``per_item_s`` 3 s) so slow runs are timed, not cut.
  On a lossy link each lost request or item then costs about one re-request interval.

Prints a rich table of medians over the runs that succeeded; a cell also says how many runs
failed and at which stage with which result (e.g. ``upload TIMEOUT``).

A second table (``--transactions N``, default 100; 0 skips it) runs N seeded transactional
uploads (``upload_mission``: backup, upload, verify, retries, cancel and restore) of 300 new
items over a 300-item mission to the ArduPilot profile at 30 % loss with ``--retries`` 3.
Its timers are ArduPilot's (1 s re-request, 8 s abort after the last item received) scaled
down 80 times, so the odds of the vehicle giving up are the real ones in a fraction of the
time. Each run ends verified, with the backup restored and verified, or mixed: the last
is judged from what the simulated vehicle really stores, not from what the GCS says.

    python bench/link_throughput.py [--runs 3] [--profile px4 ardupilot] [--sizes 10 100 700]
                                    [--rerequest-ms 20 | --real-timers] [--transactions 100]
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import statistics
import time

from rich.console import Console
from rich.table import Table

from gcs_planner.errors import OperationError
from gcs_planner.link import (
    FaultConfig,
    Timeouts,
    TransferError,
    VehicleLink,
    free_udp_port,
    upload_mission,
)
from gcs_planner.link.sim import ARDUPILOT, SimConfig, SimServer, SimVehicle, vehicle_profile
from gcs_planner.link.sim.profiles import VehicleProfile
from gcs_planner.mission import Firmware, Home, Mission
from gcs_planner.mission.items import MissionItem

SIZES = (10, 100, 700)
LOSSES = (0.0, 0.1, 0.3)
logger = logging.getLogger(__name__)
REAL_TIMEOUTS = Timeouts(per_item_s=3.0)
"""GCS defaults; only the overall deadline is wider (the slowest real-timer runs need it)."""


def _mission(n: int, firmware: Firmware) -> Mission:
    items = tuple(MissionItem(seq=i, frame=0, command=16, x=461_000_000 + 100 * i,
                              y=-299_000_000 - 100 * i, z=500.0 + i) for i in range(n))
    return Mission(items, Home.from_deg(46.1, -29.9, 420.0), firmware)


def timers(profile: str, rerequest_s: float | None) -> tuple[VehicleProfile, Timeouts]:
    """Simulator profile and GCS timeouts: real ones when ``rerequest_s`` is None."""
    prof = vehicle_profile(profile)
    if rerequest_s is None:
        return prof, REAL_TIMEOUTS
    return (prof.with_timing(rerequest_s=rerequest_s),
            Timeouts(ack_s=0.1, item_retry_s=rerequest_s, idle_s=2.0, per_item_s=0.2))


def one_run(n: int, loss: float, *, profile: str, rerequest_s: float | None,
            seed: int) -> float:
    """Seconds for one verified upload of ``n`` items at ``loss``; OperationError if failed."""
    prof, timeouts = timers(profile, rerequest_s)
    port = free_udp_port()
    vehicle = SimVehicle(SimConfig(profile=prof))
    with SimServer(vehicle, f"udpin:127.0.0.1:{port}", faults=FaultConfig(loss=loss),
                   seed=seed), VehicleLink.open(f"udpout:127.0.0.1:{port}") as link:
        link.wait_vehicle(5.0)
        t0 = time.perf_counter()
        report = upload_mission(link, _mission(n, prof.firmware), timeouts=timeouts)
        elapsed = time.perf_counter() - t0
    if not report.verified:
        raise OperationError("upload was not verified", stage="bench")
    return elapsed


def cell(n: int, loss: float, *, runs: int, profile: str, rerequest_s: float | None) -> str:
    """Median seconds over the runs that succeeded, and how many failed and why."""
    times, failures = [], []
    for seed in range(runs):
        try:
            times.append(one_run(n, loss, profile=profile, rerequest_s=rerequest_s,
                                 seed=seed))
        except OperationError as err:
            failures.append(f"{err.stage} {err.result}")
    text = f"{statistics.median(times):.3f}" if times else "-"
    why = ", ".join(sorted(set(failures)))
    return text + (f" ({len(failures)} failed: {why})" if failures else "")


SCALE = 80.0
SCALED_AP = ARDUPILOT.with_timing(rerequest_s=1.0 / SCALE, abort_s=8.0 / SCALE)
SCALED_TIMEOUTS = Timeouts(ack_s=1.5 / SCALE, idle_s=8.5 / SCALE * 1.5, item_retry_s=0.25 / SCALE,
                           item_retry_min_s=0.004, error_grace_s=1.2 / SCALE * 2, base_s=5.0,
                           per_item_s=0.1)
"""GCS timeouts scaled like the vehicle's (idle and grace with a margin for thread jitter)."""


def _stored(vehicle: SimVehicle, server: SimServer, mission: Mission) -> bool:
    with server.lock:
        body = vehicle.mission[1:]
    return [(i.x, i.y, round(i.z, 2)) for i in body] == [
        (i.x, i.y, round(i.z, 2)) for i in mission.items]


def transaction_run(seed: int, *, n: int = 300, loss: float = 0.3, retries: int = 3
                    ) -> tuple[str, float, int]:
    """One transactional upload over an ``n``-item mission: (outcome, seconds, retries)."""
    old = _mission(n, Firmware.ARDUPILOT)
    new = dataclasses.replace(old, items=tuple(dataclasses.replace(i, z=i.z + 400.0)
                                               for i in old.items))
    port = free_udp_port()
    vehicle = SimVehicle(SimConfig(profile=SCALED_AP))
    with SimServer(vehicle, f"udpin:127.0.0.1:{port}", seed=seed) as server, \
            VehicleLink.open(f"udpout:127.0.0.1:{port}") as link:
        link.wait_vehicle(5.0)
        upload_mission(link, old, timeouts=SCALED_TIMEOUTS, backup=False, restore="clear")
        server.ingress.config = server.egress.config = FaultConfig(loss=loss)
        t0 = time.perf_counter()
        used = retries
        try:
            used = upload_mission(link, new, timeouts=SCALED_TIMEOUTS, retries=retries).retries
        except TransferError as err:
            logger.info("seed %d: %s", seed, err)
        elapsed = time.perf_counter() - t0
        if _stored(vehicle, server, new):
            return "verified", elapsed, used
        return ("restored" if _stored(vehicle, server, old) else "mixed"), elapsed, used


def transaction_table(runs: int, retries: int) -> Table:
    """Outcomes and times of ``runs`` seeded transactional uploads (see the module doc)."""
    outcomes: dict[str, list[float]] = {"verified": [], "restored": [], "mixed": []}
    used = []
    for seed in range(runs):
        outcome, seconds, tries = transaction_run(seed, retries=retries)
        outcomes[outcome].append(seconds)
        used.append(tries)
    every = sorted(t for times in outcomes.values() for t in times)
    table = Table(title=f"{runs} transactional uploads: 300 items over 300, ArduPilot profile, "
                        f"30 % loss, --retries {retries}, ArduPilot timers / {SCALE:g}")
    for name in ("runs", "verified", "restored + verified", "mixed", "retries used (mean)",
                 "median s", "p90 s"):
        table.add_column(name, justify="right")
    table.add_row(str(runs), str(len(outcomes["verified"])), str(len(outcomes["restored"])),
                  str(len(outcomes["mixed"])), f"{statistics.fmean(used):.2f}",
                  f"{statistics.median(every):.2f}",
                  f"{every[min(len(every) - 1, int(0.9 * len(every)))]:.2f}")
    return table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--profile", choices=("px4", "ardupilot"), nargs="+",
                        default=["px4"])
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--rerequest-ms", type=float, default=20.0)
    group.add_argument("--real-timers", action="store_true",
                       help="the profiles' re-request timers and the GCS default Timeouts")
    parser.add_argument("--transactions", type=int, default=100,
                        help="seeded transactional uploads to run (0: skip that table)")
    parser.add_argument("--retries", type=int, default=3)
    parser.add_argument("--only-transactions", action="store_true")
    args = parser.parse_args()
    console = Console(width=120)
    if args.transactions:
        console.print(transaction_table(args.transactions, args.retries))
    if args.only_transactions:
        return
    rerequest_s = None if args.real_timers else args.rerequest_ms / 1e3
    used = ("real timers: ArduPilot 1 s, PX4 0.25 s; GCS default Timeouts"
            if rerequest_s is None else f"re-request {args.rerequest_ms:g} ms, loopback timers")
    table = Table(title=f"upload + verify, seconds (median of {args.runs}; {used}; "
                        "loopback UDP)")
    table.add_column("sim")
    table.add_column("items", justify="right")
    for loss in LOSSES:
        table.add_column(f"{loss:.0%} loss", justify="right")
    for profile in args.profile:
        for n in args.sizes:
            table.add_row(profile, str(n), *(cell(n, loss, runs=args.runs, profile=profile,
                                                  rerequest_s=rerequest_s)
                                             for loss in LOSSES))
    console.print(table)


if __name__ == "__main__":
    main()
