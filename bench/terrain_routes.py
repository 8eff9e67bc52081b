"""Route planning on the real DEM tiles: feasibility, clearance, cost vs a long DE run, time.

For each tile in ``../shared/terrain-samples``, 10 routes of 2-8 km are drawn from a seed
(start and bearing uniform inside the tile, kept away from its edges, no voids on the line).
Each route is planned with the default settings (``plan_route``) ``--repeats`` times with
different seeds; planning time is the median. The reference is the best cost of two long
``scipy.optimize.differential_evolution`` runs on the same ``PathProblem`` (vectorized): one
from a Latin hypercube, one whose initial population also holds the planner's two seed paths.

    python bench/terrain_routes.py [--routes 10] [--repeats 3] [--de-iter 1000] [--tiles ...]
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pymap3d
from rich.console import Console
from rich.table import Table
from scipy.optimize import differential_evolution

from gcs_planner.planning.planner import plan_route, route_sampler
from gcs_planner.planning.problem import PathProblem
from gcs_planner.planning.route import Endpoint, RouteRequest, route_problem
from gcs_planner.terrain.dem import Terrain
from gcs_planner.terrain.io import load_dem

SAMPLES = Path(__file__).resolve().parents[1].parent / "shared" / "terrain-samples"
TILES = ("N44W072.hgt", "N43E006.hgt", "Copernicus_DSM_10_N45_00_E005_00_DEM.tif")
EDGE_M = 3000.0


@dataclass
class RouteRow:
    length_m: float
    feasible: int
    runs: int
    min_clearance_m: float
    mean_cost: float
    de_cost: float
    seconds: float


def pick_route(terrain: Terrain, rng: np.random.Generator) -> tuple[Endpoint, Endpoint]:
    """A 2-8 km route inside the tile, EDGE_M from its edges, with ground under the line."""
    b = terrain.bounds
    while True:
        lat = rng.uniform(b.south + 0.04, b.north - 0.04)
        lon = rng.uniform(b.west + 0.06, b.east - 0.06)
        length = rng.uniform(2000.0, 8000.0)
        bearing = rng.uniform(0.0, 2 * np.pi)
        e, n = length * np.sin(bearing), length * np.cos(bearing)
        lat1, lon1, _ = pymap3d.enu2geodetic(e, n, 0.0, lat, lon, 0.0)
        f = np.linspace(0.0, 1.0, 200)
        la, lo = lat + f * (lat1 - lat), lon + f * (lon1 - lon)
        if np.isnan(terrain.height(la, lo)).any():
            continue
        return Endpoint(float(lat), float(lon)), Endpoint(float(lat1), float(lon1))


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


def bench_route(terrain: Terrain, name: str, start: Endpoint, goal: Endpoint, repeats: int,
                de_iter: int, seed: int) -> RouteRow:
    request = RouteRequest(start, goal, terrain, terrain_name=name)
    problem, _, settings = route_problem(request)
    costs, times, clear, ok = [], [], [], 0
    for k in range(repeats):
        t0 = time.perf_counter()
        plan = plan_route(request, rng=np.random.default_rng([seed, k]))
        times.append(time.perf_counter() - t0)
        costs.append(plan.cost["F"])
        clear.append(plan.min_clearance_m)
        ok += plan.feasible
    _, seeds = route_sampler(problem, "terrain")
    de = de_reference(problem, seeds, de_iter, seed)
    return RouteRow(settings.length_m, ok, repeats, min(clear), float(np.mean(costs)), de,
                    statistics.median(times))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--routes", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--de-iter", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--tiles", nargs="*", default=list(TILES), help="tile file names")
    parser.add_argument("--no-timing", action="store_true", help="skip the 5 km timing table")
    args = parser.parse_args()
    console = Console()
    if not SAMPLES.is_dir():
        console.print(f"no terrain samples at {SAMPLES}; nothing to benchmark")
        return 0
    table = Table(title="Route planning on real tiles (default settings, clearance 30 m)")
    for col in ("tile", "route", "km", "feasible", "min clear m", "mean cost", "DE best",
                "gap %", "plan s (median)"):
        table.add_column(col, justify="right")
    for tile in args.tiles:
        path = SAMPLES / tile
        if not path.is_file():
            continue
        terrain = load_dem(path)
        rng = np.random.default_rng([args.seed, TILES.index(tile)])
        for i in range(args.routes):
            start, goal = pick_route(terrain, rng)
            row = bench_route(terrain, tile, start, goal, args.repeats, args.de_iter,
                              args.seed + i)
            gap = 100.0 * (row.mean_cost / row.de_cost - 1.0)
            table.add_row(tile, str(i), f"{row.length_m / 1000:.2f}",
                          f"{row.feasible}/{row.runs}", f"{row.min_clearance_m:.1f}",
                          f"{row.mean_cost:.1f}", f"{row.de_cost:.1f}", f"{gap:+.2f}",
                          f"{row.seconds:.2f}")
            console.print(f"{tile} route {i}: gap {gap:+.2f} %, {row.feasible}/{row.runs} "
                          f"feasible, {row.seconds:.2f} s", highlight=False)
    console.print(table)
    if not args.no_timing:
        console.print(timing_table(args.seed))
    return 0


def timing_table(seed: int, runs: int = 5) -> Table:
    """Median planning time of a 5 km route (default settings) on each tile."""
    from gcs_planner.terrain.default_tile import default_dem

    table = Table(title=f"5 km route, default settings: planning seconds (median of {runs})")
    for col in ("tile", "median s", "min s", "max s", "feasible"):
        table.add_column(col, justify="right")
    tiles = [("default_N46W030.tif", default_dem(), (46.1, -29.95))]
    tiles += [(t, load_dem(SAMPLES / t), None) for t in TILES if (SAMPLES / t).is_file()]
    for name, terrain, at in tiles:
        b = terrain.bounds
        lat, lon = at or (0.5 * (b.south + b.north), 0.5 * (b.west + b.east))
        lat1, lon1, _ = pymap3d.enu2geodetic(3000.0, 4000.0, 0.0, lat, lon, 0.0)
        request = RouteRequest(Endpoint(lat, lon), Endpoint(float(lat1), float(lon1)), terrain)
        times, ok = [], 0
        for k in range(runs):
            t0 = time.perf_counter()
            ok += plan_route(request, rng=np.random.default_rng([seed, k])).feasible
            times.append(time.perf_counter() - t0)
        table.add_row(name, f"{statistics.median(times):.2f}", f"{min(times):.2f}",
                      f"{max(times):.2f}", f"{ok}/{runs}")
    return table


if __name__ == "__main__":
    raise SystemExit(main())
