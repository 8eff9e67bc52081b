"""Planning time of a plane against a copter on the same routes (issue 22: plane <= 1.5x).

Each route is requested twice through ``PlannerService().plan`` (the whole call: terrain,
planning, mission build and both verdicts), once as the default copter and once with
``[mission] vehicle = "plane"``; everything else is the request defaults (``--iterations``
and ``--seed`` overriding the planner's). Routes: the demo route of ``missions/demo.toml``
and two more over the hills of the embedded default tile (46.00..46.25 N, 30.00..29.75 W),
and one over the Presidential Range on ``N44W072.hgt`` from ``../shared/terrain-samples``
(skipped, with the reason printed, when that folder or tile is absent). Per route and
airframe: one warm-up run (numba compile, terrain load), then the median of ``--repeats``
runs; with it the plan's verdict (``PlanResult.feasible``) and its lowest en-route clearance
(``PlanResult.min_clearance_m``, the judged mission's). A plan that raises is reported in
its row and the bench carries on (the plane code is still moving).

    python bench/plane_planning.py [--repeats 3] [--iterations N] [--seed 1]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from gcs_planner.app import PlannerService
from gcs_planner.geo import RouteFrame
from gcs_planner.request import parse_request

SAMPLES = Path(__file__).resolve().parents[1].parent / "shared" / "terrain-samples"
GOAL_RATIO = 1.5  # issue 22: a plane plan no slower than 1.5x the copter plan
ALT_AGL_M = 40.0  # as missions/demo.toml


@dataclass(frozen=True)
class Route:
    name: str
    start: tuple[float, float]
    goal: tuple[float, float]
    dem: str | None = None  # a file in SAMPLES; None: the embedded default tile


ROUTES = (
    Route("demo (default tile)", (46.06, -29.94), (46.10, -29.90)),
    Route("east ridges (default tile)", (46.12, -29.88), (46.155, -29.84)),
    Route("north-west hills (default tile)", (46.19, -29.96), (46.225, -29.925)),
    Route("Presidential Range (N44W072.hgt)", (44.25, -71.34), (44.28, -71.30),
          "N44W072.hgt"),
)


@dataclass
class Timed:
    """One airframe on one route: median/min/max seconds and the last run's verdict."""

    median_s: float = math.nan
    min_s: float = math.nan
    max_s: float = math.nan
    feasible: bool | None = None
    reason: str = ""
    min_clearance_m: float = math.nan
    error: str = ""


def request_data(route: Route, plane: bool, iterations: int | None, seed: int
                 ) -> dict[str, Any]:
    ends = {key: {"lat": lat, "lon": lon, "alt_m": ALT_AGL_M, "alt_ref": "agl"}
            for key, (lat, lon) in (("start", route.start), ("goal", route.goal))}
    planner: dict[str, Any] = {"seed": seed}
    if iterations is not None:
        planner["iterations"] = iterations
    data: dict[str, Any] = {"route": ends, "planner": planner}
    if route.dem is not None:
        data["terrain"] = {"dem": str(SAMPLES / route.dem)}
    if plane:
        data["mission"] = {"vehicle": "plane"}
    return data


def time_plans(data: dict[str, Any], repeats: int) -> Timed:
    """Warm-up, then ``repeats`` timed ``PlannerService().plan`` calls; errors reported."""
    try:
        request = parse_request(data)
        PlannerService().plan(request)  # warm-up: compile, load the terrain
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            result = PlannerService().plan(request)
            times.append(time.perf_counter() - t0)
    except Exception as err:  # noqa: BLE001 - a bench row, not a crash
        return Timed(error=f"{type(err).__name__}: {err}")
    return Timed(statistics.median(times), min(times), max(times), result.feasible,
                 result.reason, result.min_clearance_m)


def _verdict(t: Timed) -> str:
    if t.error:
        return "[red]error[/]"
    return "yes" if t.feasible else "NO"


def _num(x: float, spec: str) -> str:
    return "-" if math.isnan(x) else format(x, spec)


def table(rows: list[tuple[Route, float, Timed, Timed]], repeats: int,
          iterations: int | None, seed: int) -> Table:
    its = "default iterations" if iterations is None else f"{iterations} iterations"
    out = Table(title=f"PlannerService().plan wall time, copter vs plane: median of {repeats} "
                      f"after a warm-up ({its}, seed {seed})")
    out.add_column("route", no_wrap=True)
    for col in ("km", "copter s", "plane s", "plane/copter", f"<= {GOAL_RATIO:g}x",
                "copter feasible", "copter min clear m", "plane feasible",
                "plane min clear m"):
        out.add_column(col, justify="right")
    for route, km, copter, plane in rows:
        ratio = plane.median_s / copter.median_s
        meets = "-" if math.isnan(ratio) else ("yes" if ratio <= GOAL_RATIO else "[red]NO[/]")
        out.add_row(route.name, f"{km:.2f}",
                    _num(copter.median_s, ".2f"), _num(plane.median_s, ".2f"),
                    _num(ratio, ".2f"), meets, _verdict(copter),
                    _num(copter.min_clearance_m, ".1f"), _verdict(plane),
                    _num(plane.min_clearance_m, ".1f"))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per airframe")
    parser.add_argument("--iterations", type=int, default=None,
                        help="planner.iterations (default: the request default)")
    parser.add_argument("--seed", type=int, default=1, help="planner.seed")
    args = parser.parse_args()
    console = Console(width=200)
    rows = []
    for route in ROUTES:
        if route.dem is not None and not (SAMPLES / route.dem).is_file():
            where = SAMPLES if SAMPLES.is_dir() else f"{SAMPLES} (folder absent)"
            console.print(f"[yellow]skipped {route.name}: {route.dem} not found in {where}[/]")
            continue
        km = RouteFrame.from_endpoints(*route.start, *route.goal).length_m / 1000.0
        timed = []
        for is_plane in (False, True):
            t = time_plans(request_data(route, is_plane, args.iterations, args.seed),
                           args.repeats)
            airframe = "plane" if is_plane else "copter"
            status = t.error or f"{t.median_s:.2f} s, feasible {t.feasible}"
            console.print(f"{route.name}, {airframe}: {status}", highlight=False)
            timed.append(t)
        rows.append((route, km, timed[0], timed[1]))
    console.print(table(rows, args.repeats, args.iterations, args.seed))
    for route, _, copter, plane in rows:  # why a row says NO or error
        for airframe, t in (("copter", copter), ("plane", plane)):
            if t.error:
                console.print(f"{route.name}, {airframe} raised: {t.error}", highlight=False)
            elif not t.feasible:
                console.print(f"{route.name}, {airframe} infeasible: {t.reason}",
                              highlight=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
