"""Fleet planning time: ``missions/fleet.toml`` planned and deconflicted, per executor.

Each run plans every vehicle of the fleet (through ``open_executor(workers)``, the pool's
start-up included, as ``gcs-planner plan --workers N`` pays it) and then schedules the
departure holds (``FleetService.plan``). Prints the median of ``--runs`` runs per worker
count: planning, deconfliction and total seconds, the holds, and whether the results of every
executor are identical (paths and holds).

    python bench/fleet_plan.py [--runs 3] [--workers 1 2] [--request missions/fleet.toml]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from gcs_planner.app import FleetPlan, FleetService
from gcs_planner.executors import open_executor
from gcs_planner.fleet.request import load_fleet

ROOT = Path(__file__).resolve().parents[1]


def _run(request: Path, workers: int) -> tuple[float, FleetPlan]:
    started = time.perf_counter()
    with open_executor(workers) as executor:
        plan = FleetService(executor=executor).plan(load_fleet(request))
    return time.perf_counter() - started, plan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--request", type=Path, default=ROOT / "missions" / "fleet.toml")
    args = parser.parse_args()
    table = Table(title=f"Fleet planning + deconfliction: {args.request.name}, median of "
                        f"{args.runs}")
    for column in ("workers", "vehicles", "plan s", "deconflict s", "total s", "holds s",
                   "separated", "same result"):
        table.add_column(column, justify="right")
    reference: FleetPlan | None = None
    for workers in args.workers:
        runs = [_run(args.request, workers) for _ in range(args.runs)]
        plan = runs[-1][1]
        reference = reference or plan
        same = all(np.array_equal(a.path, b.path) for a, b in
                   zip(reference.results, plan.results, strict=True)) and (
            reference.schedule is not None and plan.schedule is not None
            and reference.schedule.delays_s == plan.schedule.delays_s)
        holds = "" if plan.schedule is None else ", ".join(f"{d:g}"
                                                            for d in plan.schedule.delays_s)
        table.add_row(str(workers), str(len(plan.results)),
                      f"{statistics.median(p.timing_s['plan'] for _, p in runs):.2f}",
                      f"{statistics.median(p.timing_s['deconflict'] for _, p in runs):.3f}",
                      f"{statistics.median(t for t, _ in runs):.2f}", holds,
                      "yes" if plan.feasible else f"NO: {plan.reason}",
                      "yes" if same else "NO")
    Console().print(table)


if __name__ == "__main__":
    main()
