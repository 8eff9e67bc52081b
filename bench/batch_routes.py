"""Planning throughput: seeded 5 km routes on the default tile through 1, 2, ... workers.

``--routes`` seeded 5 km routes over high relief on the embedded default tile (drawn by
``random_routes``, as ``bench/terrain_routes.py`` does) become mission requests (default
settings, route i seeded ``--seed + i``) and are planned by ``batch.plan_requests`` through
``open_executor(N)`` for each N of ``--workers`` (and a Dask cluster with ``--scheduler``).
Per executor: wall time (pool start included), routes per second, the start-up cost alone
(the same pool planning one tiny route per worker: spawn, imports, compiled kernels loaded
from numba's cache) and whether every path and cost equals the first executor's, bit for
bit. This process plans one route first, so 1 worker (in this process) starts warm.

    python bench/batch_routes.py [--routes 100] [--workers 1 2] [--seed 2026]
        [--scheduler tcp://HOST:8786]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
from rich.console import Console
from rich.table import Table

from gcs_planner.app import PlanResult, plan_requests
from gcs_planner.executors import open_executor
from gcs_planner.planning.random_routes import random_routes
from gcs_planner.request import MissionRequest, parse_request
from gcs_planner.terrain.default_tile import default_dem

ROUTE_M = 5000.0
TINY = {"agents": 10, "iterations": 5}


@dataclass
class Row:
    name: str
    wall_s: float
    startup_s: float
    results: list[PlanResult]


def route_requests(count: int, seed: int, planner: dict | None = None) -> list[MissionRequest]:
    """``count`` seeded 5 km routes on the default tile as requests, route i seeded seed + i."""
    pairs = random_routes(default_dem(), np.random.default_rng([seed, 5000]), count,
                          min_m=ROUTE_M, max_m=ROUTE_M)
    requests = []
    for i, (start, goal) in enumerate(pairs):
        route = {key: {"lat": p.lat, "lon": p.lon, "alt_m": p.alt_m, "alt_ref": p.alt_ref}
                 for key, p in (("start", start), ("goal", goal))}
        requests.append(parse_request({"route": route,
                                       "planner": {"seed": seed + i, **(planner or {})}}))
    return requests


def measure(name: str, requests: list[MissionRequest], tiny: list[MissionRequest],
            workers: int | None, scheduler: str | None, console: Console) -> Row:
    started = time.perf_counter()
    with open_executor(workers, scheduler) as executor:
        plan_requests(tiny, executor)
    startup = time.perf_counter() - started

    def tick(event) -> None:
        if event.done and event.done % 10 == 0:
            console.print(f"  {name}: {event.done}/{event.total} routes, "
                          f"{time.perf_counter() - started:.1f} s", highlight=False)

    started = time.perf_counter()
    with open_executor(workers, scheduler) as executor:
        results = plan_requests(requests, executor, progress=tick)
    return Row(name, time.perf_counter() - started, startup, results)


def identical(a: list[PlanResult], b: list[PlanResult]) -> bool:
    return all(np.array_equal(x.path, y.path) and dict(x.cost) == dict(y.cost)
               for x, y in zip(a, b, strict=True))


def table(rows: list[Row]) -> Table:
    out = Table(title=f"{len(rows[0].results)} seeded {ROUTE_M / 1000:g} km routes on the "
                      "default tile through plan_requests (default planner settings)")
    for col in ("executor", "routes", "feasible", "wall s", "routes / s", "speed-up",
                "start-up s", "same as first"):
        out.add_column(col, justify="left" if col == "executor" else "right")
    for row in rows:
        n = len(row.results)
        out.add_row(row.name, str(n), str(sum(r.feasible for r in row.results)),
                    f"{row.wall_s:.1f}", f"{n / row.wall_s:.3f}",
                    f"{rows[0].wall_s / row.wall_s:.2f}", f"{row.startup_s:.2f}",
                    "yes" if identical(rows[0].results, row.results) else "NO")
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--routes", type=int, default=100)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--scheduler", metavar="ADDRESS", help="add a Dask cluster's row")
    args = parser.parse_args()
    console = Console()
    if not console.is_terminal:
        console = Console(width=160)
    requests = route_requests(args.routes, args.seed)
    started = time.perf_counter()
    plan_requests(route_requests(1, args.seed + 1, TINY))  # compiled kernels, here
    console.print(f"warm-up (kernel load, this process): {time.perf_counter() - started:.2f} s")
    executors = [(f"{n} worker{'s' if n > 1 else ''}", n, None) for n in args.workers]
    if args.scheduler:
        executors.append((f"dask {args.scheduler}", None, args.scheduler))
    rows = []
    for name, workers, scheduler in executors:
        tiny = route_requests(max(workers or 1, 1), args.seed + 1, TINY)
        rows.append(measure(name, requests, tiny, workers, scheduler, console))
        console.print(f"{name}: {rows[-1].wall_s:.1f} s", highlight=False)
    console.print(table(rows))
    return 0 if all(identical(rows[0].results, row.results) for row in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
