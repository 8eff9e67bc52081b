"""Route planning on the DEM tiles: feasibility, exact clearance of the exported mission, time.

For the embedded default tile and each tile in ``../shared/terrain-samples``, ``--routes``
seeded 2-8 km routes over high relief are drawn by ``random_routes`` (kept 3 km from the
edges, ground data on the whole line). Each is planned through ``PlannerService`` (default
settings, ``--clearance``), so the mission judged is the one ``export`` would write; its
flown legs are checked on the DEM by ``check_mission`` (``mission_clearance``; terminal legs,
the vertical takeoff climb over home, only have to stay above ground). Per tile: the
feasible rate (refusals with an input error counted apart, reasons listed), the lowest
clearance over the judged legs of all exported missions and how many legs fall below the
requested clearance (beside the service's own ``PlanResult.min_clearance_m``), and the
planning time per 5 km (median of seconds * 5000 / route length, the service's whole
``plan`` call after a warm-up). A second table times one 5 km route per tile ``--runs``
times. ``--de`` adds the old cost-gap table: ``plan_route`` against the best of two long
``scipy.optimize.differential_evolution`` runs (slow).

    python bench/terrain_routes.py [--routes 10] [--seed 2026] [--clearance 30]
        [--tiles NAME ...] [--runs 5] [--no-timing] [--de [--repeats 3] [--de-iter 1000]]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table
from scipy.optimize import differential_evolution

from gcs_planner.app import PlannerService
from gcs_planner.errors import InputError
from gcs_planner.geo import RouteFrame
from gcs_planner.mission.legs import judge, planned_legs
from gcs_planner.mission.track import mission_clearance
from gcs_planner.planning.limits import Limits
from gcs_planner.planning.planner import plan_route, route_sampler
from gcs_planner.planning.problem import PathProblem
from gcs_planner.planning.random_routes import random_routes
from gcs_planner.planning.route import Endpoint, RouteRequest, route_problem
from gcs_planner.request import parse_request
from gcs_planner.terrain.default_tile import DEFAULT_TILE_NAME, default_dem
from gcs_planner.terrain.dem import Terrain
from gcs_planner.terrain.io import load_dem

SAMPLES = Path(__file__).resolve().parents[1].parent / "shared" / "terrain-samples"
SHARED_TILES = ("N44W072.hgt", "N43E006.hgt", "N43E006.tiff",
                "Copernicus_DSM_10_N45_00_E005_00_DEM.tif")
TILES = (DEFAULT_TILE_NAME, *SHARED_TILES)  # a tile's index seeds its routes


@dataclass
class Outcome:
    """One route planned through the service; ``lowest_m``/``low`` only for exported plans."""

    length_m: float
    seconds: float
    feasible: bool
    refused: bool  # InputError before any mission
    reason: str
    reported_min_m: float = math.nan  # PlanResult.min_clearance_m
    lowest_m: float = math.nan
    low: int = 0
    judged: int = 0
    terminal_low: int = 0


def tiles(names: list[str], console: Console) -> Iterator[tuple[str, Path | None, Terrain]]:
    """(name, file or None for the embedded tile, terrain) for each tile that is available."""
    for name in names:
        if name == DEFAULT_TILE_NAME:
            yield name, None, default_dem()
            continue
        path = SAMPLES / name
        if not path.is_file():
            console.print(f"[yellow]skipped {name}: not found in {SAMPLES}[/]")
            continue
        yield name, path, load_dem(path)


def mission_request(start: Endpoint, goal: Endpoint, dem: Path | None, clearance_m: float,
                    seed: int):
    route = {key: {"lat": p.lat, "lon": p.lon, "alt_m": p.alt_m, "alt_ref": p.alt_ref}
             for key, p in (("start", start), ("goal", goal))}
    data = {"route": route, "constraints": {"clearance_m": clearance_m},
            "planner": {"seed": seed}}
    if dem is not None:
        data["terrain"] = {"dem": str(dem)}
    return parse_request(data)


def plan_one(service: PlannerService, start: Endpoint, goal: Endpoint, dem: Path | None,
             clearance_m: float, seed: int) -> Outcome:
    length = RouteFrame.from_endpoints(start.lat, start.lon, goal.lat, goal.lon).length_m
    t0 = time.perf_counter()
    try:
        result = service.plan(mission_request(start, goal, dem, clearance_m, seed))
    except InputError as err:
        return Outcome(length, time.perf_counter() - t0, False, True, str(err))
    seconds = time.perf_counter() - t0
    out = Outcome(length, seconds, result.feasible, False, result.reason,
                  reported_min_m=result.min_clearance_m)
    if result.feasible:  # only these are exported
        _, clear = mission_clearance(result.mission, result.terrain)
        bad = clear.violations(clearance_m)
        out.lowest_m, out.low = clear.min_clearance, int((bad & ~clear.terminal).sum())
        out.judged, out.terminal_low = int((~clear.terminal).sum()), int(
            (bad & clear.terminal).sum())
    return out


def _fmt(value: float, spec: str = ".2f") -> str:
    return "-" if math.isnan(value) else format(value, spec)


def route_table(rows: dict[str, list[Outcome]], clearance_m: float) -> Table:
    table = Table(title=f"Routes through PlannerService, clearance {clearance_m:g} m: the "
                        "exported missions' flown legs on the DEM")
    table.add_column("tile", no_wrap=True, min_width=max(map(len, rows)))
    for col in ("routes", "km", "feasible", "infeasible", "refused",
                "lowest clear m", "legs < clear", "result min m", "s / 5 km (median)",
                "s max"):
        table.add_column(col, justify="right")
    for name, outs in rows.items():
        planned = [o for o in outs if not o.refused]
        ok = [o for o in planned if o.feasible]
        lowest = min((o.lowest_m for o in ok if not math.isnan(o.lowest_m)), default=math.nan)
        reported = min((o.reported_min_m for o in ok), default=math.nan)
        per5 = [o.seconds * 5000.0 / o.length_m for o in outs]
        km = [o.length_m / 1000 for o in outs]
        low = sum(o.low for o in ok)
        terminal = sum(o.terminal_low for o in ok)
        legs = f"{low}/{sum(o.judged for o in ok)}"
        legs += f" (+{terminal} terminal < 0)" if terminal else ""
        table.add_row(
            name, str(len(outs)), f"{min(km):.1f}-{max(km):.1f}", f"{len(ok)}/{len(planned)}",
            str(len(planned) - len(ok)), str(len(outs) - len(planned)), _fmt(lowest),
            legs, _fmt(reported), f"{statistics.median(per5):.2f}",
            f"{max(o.seconds for o in outs):.2f}")
    return table


def reasons_table(rows: dict[str, list[Outcome]]) -> Table | None:
    counts = Counter((name, "refused" if o.refused else "infeasible", o.reason)
                     for name, outs in rows.items() for o in outs if not o.feasible)
    if not counts:
        return None
    table = Table(title="Routes not planned (refused: input error) or infeasible, by reason")
    for col in ("tile", "kind", "count", "reason"):
        table.add_column(col, justify="left")
    for (name, kind, reason), n in sorted(counts.items()):
        table.add_row(name, kind, str(n), reason)
    return table


def timing_table(terrains: list[tuple[str, Terrain]], seed: int, runs: int) -> Table:
    """Median planning time of one 5 km route (drawn by ``random_routes``) on each tile."""
    table = Table(title=f"5 km route, default settings: plan_route seconds (median of {runs})")
    for col in ("tile", "median s", "min s", "max s", "feasible"):
        table.add_column(col, justify="right")
    for name, terrain in terrains:
        rng = np.random.default_rng([seed, TILES.index(name), 5000])
        start, goal = next(random_routes(terrain, rng, 1, min_m=5000.0, max_m=5000.0))
        request = RouteRequest(start, goal, terrain, terrain_name=name)
        times, ok = [], 0
        for k in range(runs):
            t0 = time.perf_counter()
            plan = plan_route(request, rng=np.random.default_rng([seed, k]))
            ok += judge(planned_legs(plan), plan.limits).feasible
            times.append(time.perf_counter() - t0)
        table.add_row(name, f"{statistics.median(times):.2f}", f"{min(times):.2f}",
                      f"{max(times):.2f}", f"{ok}/{runs}")
    return table


@dataclass
class GapRow:
    length_m: float
    feasible: int
    runs: int
    min_clearance_m: float
    mean_cost: float
    de_cost: float
    seconds: float


def de_reference(problem: PathProblem, seeds: np.ndarray, iterations: int, seed: int) -> float:
    """Best cost of two long DE runs (Latin hypercube; and with the seed paths added)."""
    dim = problem.dimension
    popsize = 10
    rng = np.random.default_rng(seed)
    init = problem.lower + (problem.upper - problem.lower) * rng.random((popsize * dim, dim))
    init[: len(seeds)] = seeds
    best = np.inf
    for start in ("latinhypercube", init):
        r = differential_evolution(lambda X: problem.cost(X.T), list(zip(problem.lower,
                                   problem.upper, strict=True)), vectorized=True,
                                   updating="deferred", maxiter=iterations, popsize=popsize,
                                   tol=0.0, polish=False, init=start, rng=seed)
        best = min(best, float(r.fun))
    return best


def gap_row(terrain: Terrain, name: str, start: Endpoint, goal: Endpoint, repeats: int,
            de_iter: int, seed: int, clearance_m: float) -> GapRow:
    request = RouteRequest(start, goal, terrain, Limits(clearance_m), terrain_name=name)
    problem, _, settings = route_problem(request)
    costs, times, clear, ok = [], [], [], 0
    for k in range(repeats):
        t0 = time.perf_counter()
        plan = plan_route(request, rng=np.random.default_rng([seed, k]))
        times.append(time.perf_counter() - t0)
        costs.append(plan.cost["F"])
        clear.append(plan.min_clearance_m)
        ok += judge(planned_legs(plan), plan.limits).feasible
    _, seeds = route_sampler(problem, "terrain")
    de = de_reference(problem, seeds, de_iter, seed)
    return GapRow(settings.length_m, ok, repeats, min(clear), float(np.mean(costs)), de,
                  statistics.median(times))


def gap_table(routes: dict[str, tuple[Terrain, list[tuple[Endpoint, Endpoint]]]],
              args: argparse.Namespace, console: Console) -> Table:
    """Cost of ``plan_route`` (mean of ``--repeats`` seeds) against the DE reference."""
    table = Table(title=f"Cost against a long DE run (clearance {args.clearance:g} m)")
    for col in ("tile", "route", "km", "feasible", "min clear m", "mean cost", "DE best",
                "gap %", "plan s (median)"):
        table.add_column(col, justify="right")
    for name, (terrain, pairs) in routes.items():
        for i, (start, goal) in enumerate(pairs):
            try:
                row = gap_row(terrain, name, start, goal, args.repeats, args.de_iter,
                              args.seed + i, args.clearance)
            except InputError as err:
                console.print(f"{name} route {i}: refused: {err}", highlight=False)
                continue
            gap = 100.0 * (row.mean_cost / row.de_cost - 1.0)
            table.add_row(name, str(i), f"{row.length_m / 1000:.2f}",
                          f"{row.feasible}/{row.runs}", f"{row.min_clearance_m:.1f}",
                          f"{row.mean_cost:.1f}", f"{row.de_cost:.1f}", f"{gap:+.2f}",
                          f"{row.seconds:.2f}")
            console.print(f"{name} route {i}: gap {gap:+.2f} %", highlight=False)
    return table


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--routes", type=int, default=10, help="routes per tile")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--tiles", nargs="*", default=list(TILES), choices=TILES,
                        metavar="NAME", help=f"tile names (default: all of {', '.join(TILES)})")
    parser.add_argument("--clearance", type=float, default=30.0, help="required clearance m")
    parser.add_argument("--runs", type=int, default=5, help="runs of the 5 km timing route")
    parser.add_argument("--no-timing", action="store_true", help="skip the 5 km timing table")
    parser.add_argument("--de", action="store_true", help="add the cost gap table (slow)")
    parser.add_argument("--repeats", type=int, default=3, help="--de: planner seeds per route")
    parser.add_argument("--de-iter", type=int, default=1000, help="--de: DE iterations")
    args = parser.parse_args()
    console = Console()
    if not console.is_terminal:  # piped or redirected: wide enough for the tables
        console = Console(width=160)
    service = PlannerService()
    available = list(tiles(args.tiles, console))
    t0 = time.perf_counter()  # warm-up: the compiled kernels load on the first plan
    warm = random_routes(available[0][2], np.random.default_rng(0), 1) if available else ()
    for start, goal in warm:
        plan_one(service, start, goal, available[0][1], args.clearance, 0)
        console.print(f"warm-up plan (kernel load): {time.perf_counter() - t0:.2f} s")
    rows: dict[str, list[Outcome]] = {}
    routes: dict[str, tuple[Terrain, list[tuple[Endpoint, Endpoint]]]] = {}
    for name, path, terrain in available:
        rng = np.random.default_rng([args.seed, TILES.index(name)])
        pairs = list(random_routes(terrain, rng, args.routes))
        routes[name] = (terrain, pairs)
        rows[name] = []
        for i, (start, goal) in enumerate(pairs):
            out = plan_one(service, start, goal, path, args.clearance, args.seed + i)
            rows[name].append(out)
            verdict = "refused" if out.refused else ("feasible" if out.feasible else
                                                    "infeasible")
            console.print(f"{name} route {i}: {out.length_m / 1000:.2f} km, {verdict} "
                          f"({out.reason}), lowest {_fmt(out.lowest_m)} m, {out.low} low "
                          f"legs, {out.seconds:.2f} s", highlight=False)
    if rows:
        console.print(route_table(rows, args.clearance))
        reasons = reasons_table(rows)
        if reasons is not None:
            console.print(reasons)
    if not args.no_timing and available:
        console.print(timing_table([(n, t) for n, _, t in available], args.seed, args.runs))
    if args.de and routes:
        console.print(gap_table(routes, args, console))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
