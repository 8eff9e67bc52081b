"""Planning among keep-out zones (issue 23): time with 0, 1, 10 and 50 zones on one route,
and how much longer the planned path is than the visibility-graph shortest path.

Per DEM (the embedded default tile and each tile of ``../shared/terrain-samples`` found) one
seeded 5 km route over high relief (``random_routes``). Per ``--seeds`` seed, a layout of 50
keep-out zones drawn by a seeded RNG in the route frame: the first a circle across the
straight line near its middle (radius 8-15 % of the route), the others circles and irregular
hexagons (60-200 m) anywhere within 10-90 % of the route's length and 30 % of it either side,
none within the margin plus 150 m of the start or goal. The 1-, 10- and 50-zone requests take
the first 1, 10, 50 of that layout, so each adds zones to the last; the request is the
defaults plus ``zones``, ``[airspace] margin_m`` and ``[planner] seed``.

Timing: the whole ``PlannerService().plan`` call (terrain, planning, mission build, both
verdicts and the zone verdict) and ``PlanResult.timing_s["plan"]``, then the planner's own
stages, ``RoutePlan.timing_s`` of ``plan_route`` on the same request (same seed, same path),
each the median over seeds x ``--runs`` runs after a warm-up; the ratio is to the 0-zone
median on the same DEM (goal: 10 zones <= 1.5x). Length: the planned path's horizontal
length (``PlanResult.path`` in the route frame) over the visibility-graph shortest path
among the zones inflated by the margin (``airspace.visibility``, which ignores terrain and
floors/ceilings; with no zones, the straight line), over the feasible plans (goal: within
3 %). That ratio is split into three factors (their product): ``buffer``, the shortest path
kept at the planner's own wider margin (``planning.zones``' need) over the one at the
margin; ``side``, the shortest path within 200 m of the planned track over the one anywhere
at that margin (which side of the zones the plan took: lane seeding, or the terrain the
yardstick ignores); ``local``, the planned path over the one near its track (plane spacing,
optimizer). Paths more than 3 % longer are listed with these factors. Beside it the least
distance of the written mission to a zone (the exact verdict,
``PlanResult.zones``) and the corridor width the plan had.

    python bench/airspace_planning.py [--seeds 3] [--runs 5] [--margin 25] [--seed 2026]
        [--tiles NAME ...] [--counts 0 1 10 50]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from rich.console import Console
from rich.table import Table

from gcs_planner.airspace.model import Airspace, Keep, Polygon, Zone
from gcs_planner.airspace.visibility import ShortestPath, shortest_path
from gcs_planner.app import PlannerService
from gcs_planner.app.plan import request_terrain, route_request
from gcs_planner.errors import InputError
from gcs_planner.geo import RouteFrame, geodetic_to_route, route_to_geodetic
from gcs_planner.planning.planner import plan_route
from gcs_planner.planning.random_routes import random_routes
from gcs_planner.planning.route import Endpoint, RouteSettings
from gcs_planner.planning.zones import BOW_M, ROW_M
from gcs_planner.request import parse_request
from gcs_planner.terrain.default_tile import DEFAULT_TILE_NAME, default_dem
from gcs_planner.terrain.io import load_dem

SAMPLES = Path(__file__).resolve().parents[1].parent / "shared" / "terrain-samples"
TILES = (DEFAULT_TILE_NAME, "N44W072.hgt", "N43E006.hgt",
         "Copernicus_DSM_10_N45_00_E005_00_DEM.tif")  # N43E006.tiff: the same ground again
ROUTE_M = 5000.0
END_CLEAR_M = 150.0  # zones keep the margin plus this from the start and goal
MAX_ZONES = 50
SHORT = {"Copernicus_DSM_10_N45_00_E005_00_DEM.tif": "Copernicus N45E005"}  # table labels
TRACK_M = 200.0  # "near the track": within this (plus the margin) of the planned path


@dataclass
class Case:
    """One (DEM, zone count) over the seeds and runs."""

    wall_s: list[float] = field(default_factory=list)
    plan_s: list[float] = field(default_factory=list)      # PlanResult.timing_s["plan"]
    planner_s: list[float] = field(default_factory=list)   # RoutePlan.timing_s["total"]
    problem_s: list[float] = field(default_factory=list)   # RoutePlan.timing_s["problem"]
    optimize_s: list[float] = field(default_factory=list)  # RoutePlan.timing_s["optimize"]
    tried: int = 0
    planned: int = 0
    ratios: list[float] = field(default_factory=list)
    buffer: list[float] = field(default_factory=list)  # vis at the planner's need / vis
    side: list[float] = field(default_factory=list)    # vis near the track / vis at need
    local: list[float] = field(default_factory=list)   # planned / vis near the track
    detours: list[float] = field(default_factory=list)  # visibility path / straight line
    bends: list[float] = field(default_factory=list)    # the visibility path's bends
    least_m: list[float] = field(default_factory=list)
    corridor_m: list[float] = field(default_factory=list)
    no_way: int = 0
    notes: list[str] = field(default_factory=list)


def tiles(names: list[str], console: Console) -> list[tuple[str, Path | None]]:
    out: list[tuple[str, Path | None]] = []
    for name in names:
        if name == DEFAULT_TILE_NAME:
            out.append((name, None))
        elif (SAMPLES / name).is_file():
            out.append((name, SAMPLES / name))
        else:
            console.print(f"[yellow]skipped {name}: not found in {SAMPLES}[/]")
    return out


def _edge_distance(shape: shapely.Geometry, x: float, y: float) -> float:
    return float(shapely.distance(shape, shapely.Point(x, y)))


def zone_layout(frame: RouteFrame, rng: np.random.Generator, margin_m: float
                ) -> list[dict[str, Any]]:
    """``MAX_ZONES`` keep-out zone tables (the request's ``[[zones]]``), the first across
    the straight line (see the module docstring)."""
    length = frame.length_m
    zones: list[dict[str, Any]] = []
    while len(zones) < MAX_ZONES:
        k = len(zones)
        if k == 0:
            cx, cy = length * rng.uniform(0.4, 0.6), length * rng.uniform(-0.05, 0.05)
            radius = length * rng.uniform(0.08, 0.15)
        else:
            cx, cy = length * rng.uniform(0.1, 0.9), length * rng.uniform(-0.3, 0.3)
            radius = rng.uniform(60.0, 200.0)
        if k % 2 == 0:
            shape = shapely.Point(cx, cy).buffer(radius, quad_segs=32)
            lat, lon, _ = route_to_geodetic(cx, cy, 0.0, frame)
            table: dict[str, Any] = {"circle": {"lat": float(lat), "lon": float(lon),
                                                "radius_m": float(radius)}}
        else:
            turn = 2.0 * math.pi * np.arange(6) / 6 + 0.5 * rng.random(6)
            r = radius * (0.6 + 0.6 * rng.random(6))
            xs, ys = cx + r * np.cos(turn), cy + r * np.sin(turn)
            shape = shapely.Polygon(np.column_stack([xs, ys]))
            lat, lon, _ = route_to_geodetic(xs, ys, 0.0, frame)
            table = {"polygon": [[float(a), float(b)] for a, b in zip(lat, lon, strict=True)]}
        if min(_edge_distance(shape, 0.0, 0.0),
               _edge_distance(shape, length, 0.0)) < margin_m + END_CLEAR_M:
            continue  # on (or too near) the start or goal: draw again
        zones.append({"name": f"z{k}", **table})
    return zones


def request_data(start: Endpoint, goal: Endpoint, dem: Path | None,
                 zones: list[dict[str, Any]], margin_m: float, seed: int) -> dict[str, Any]:
    route = {key: {"lat": p.lat, "lon": p.lon, "alt_m": p.alt_m, "alt_ref": p.alt_ref}
             for key, p in (("start", start), ("goal", goal))}
    data: dict[str, Any] = {"route": route, "planner": {"seed": seed}}
    if zones:
        data["zones"] = zones
        data["airspace"] = {"margin_m": margin_m}
    if dem is not None:
        data["terrain"] = {"dem": str(dem)}
    return data


def horizontal_m(path: np.ndarray, frame: RouteFrame) -> float:
    """Length of the (n, >= 2) lat/lon path in ``frame``, metres."""
    x, y, _ = geodetic_to_route(path[:, 0], path[:, 1], 0.0, frame)
    return float(np.sum(np.hypot(np.diff(x), np.diff(y))))


def run_case(service: PlannerService, data: dict[str, Any],
             ends: tuple[tuple[float, float], tuple[float, float]], runs: int, case: Case,
             label: str) -> float:
    """Plan ``data`` ``runs`` times (timings), judge the path against the visibility path;
    the length ratio (NaN: not planned, or no visibility path)."""
    request = parse_request(data)
    try:
        best: ShortestPath | None = shortest_path(*ends, request.airspace)
    except InputError as err:  # a layout that closes the way: noted, still planned
        best = None
        case.no_way += 1
        case.notes.append(f"{label}: visibility graph: {err}")
    if best is not None:
        case.detours.append(best.length_m / best.frame.length_m)
        case.bends.append(len(best.xy) - 2)
    result, plan = None, None
    for _ in range(max(1, runs)):
        t0 = time.perf_counter()
        result = service.plan(request)
        case.wall_s.append(time.perf_counter() - t0)
        case.plan_s.append(result.timing_s["plan"])
        terrain, name = request_terrain(request)
        plan = plan_route(route_request(request, terrain, name),
                          rng=np.random.default_rng(request.planner.seed))
        case.planner_s.append(plan.timing_s["total"])
        case.problem_s.append(plan.timing_s["problem"])
        case.optimize_s.append(plan.timing_s["optimize"])
    assert result is not None and plan is not None
    case.tried += 1
    case.corridor_m.append(plan.settings.corridor_m)
    if not result.feasible:
        case.notes.append(f"{label}: not planned: {result.reason}")
        return math.nan
    case.planned += 1
    if result.zones:
        case.least_m.append(min(z.horizontal_m for z in result.zones))
    if best is None:
        return math.nan
    ratio = horizontal_m(result.path, best.frame) / best.length_m
    case.ratios.append(ratio)
    parts = None if not result.zones else decompose(result.path, best, request.airspace,
                                                    plan.settings, ends)
    if parts is not None:
        case.buffer.append(parts[0])
        case.side.append(parts[1])
        case.local.append(parts[2])
    if ratio > 1.03:
        case.notes.append(explain(label, ratio, result.path, best, plan.settings, parts))
    return ratio


def planner_margin_m(margin_m: float, settings: RouteSettings) -> float:
    """What the planner's zone term keeps from a zone's edge (``planning.zones``' need: the
    margin widened for the chord between segment samples, the row step and the bow)."""
    half = 0.5 * settings.sample_step_m
    return math.sqrt(margin_m ** 2 + half ** 2) + 0.5 * ROW_M + BOW_M


def decompose(path: np.ndarray, best: ShortestPath, airspace: Airspace,
              settings: RouteSettings, ends: tuple[tuple[float, float], tuple[float, float]]
              ) -> tuple[float, float, float] | None:
    """The planned length over the visibility path, split into three factors: the shortest
    path at the planner's wider margin over the one at the margin (its buffer); the
    shortest path within ``TRACK_M`` of the planned track (a keep-in zone round it) over
    the one at that margin anywhere (the side of the zones it took: lane seeding, or the
    terrain the yardstick ignores); the planned length over the one near its track (the
    planes, the optimizer). None where a shortest path is not found."""
    need = planner_margin_m(airspace.margin_m, settings)
    x, y, _ = geodetic_to_route(path[:, 0], path[:, 1], 0.0, best.frame)
    track = shapely.LineString(np.column_stack([x, y])).buffer(TRACK_M + need)
    ring = np.asarray(shapely.orient_polygons(track).exterior.coords)[:-1]
    lat, lon, _ = route_to_geodetic(ring[:, 0], ring[:, 1], 0.0, best.frame)
    lane = Zone("track", Keep.IN, Polygon(tuple(zip(lat.tolist(), lon.tolist(), strict=True))))
    try:
        wide = shortest_path(*ends, Airspace(airspace.zones, need))
        near = shortest_path(*ends, Airspace((*airspace.zones, lane), need))
    except InputError:
        return None
    planned = horizontal_m(path, best.frame)
    return wide.length_m / best.length_m, near.length_m / wide.length_m, planned / near.length_m


def explain(label: str, ratio: float, path: np.ndarray, best: ShortestPath,
            settings: RouteSettings, parts: tuple[float, float, float] | None) -> str:
    """A line on a path more than 3 % longer: where the shortest path runs against the
    planner's corridor and planes."""
    half = 0.5 * settings.corridor_m
    x, y, _ = geodetic_to_route(path[:, 0], path[:, 1], 0.0, best.frame)
    reach = float(np.max(np.abs(best.xy[:, 1])))
    back = bool(np.any(np.diff(best.xy[:, 0]) < -1e-6))
    return (f"{label}: ratio {ratio:.3f}: shortest path {best.length_m:.0f} m with "
            f"{len(best.xy) - 2} bends, |y| up to {reach:.0f} m "
            f"({'outside' if reach > half else 'inside'} the corridor +-{half:.0f} m"
            f"{', runs back in x' if back else ''}); planned path {len(x)} nodes "
            f"{settings.plane_step_m:.0f} m apart, |y| up to {float(np.max(np.abs(y))):.0f} m"
            + ("" if parts is None else
               " = buffer {:.4f} x side {:.4f} x local {:.4f}".format(*parts)))


def _median(values: list[float], spec: str = ".2f") -> str:
    return format(statistics.median(values), spec) if values else "-"


def table(rows: dict[tuple[str, int], Case], margin_m: float) -> Table:
    out = Table(title=f"Keep-out zones on one 5 km route per DEM (margin {margin_m:g} m): "
                      "medians over seeds x runs")
    out.add_column("DEM", no_wrap=True)
    for col in ("zones", "vis / line", "vis bends", "planned", "plan() s", "timing_s plan",
                "planner s", "problem s", "optimize s", "x 0 zones", "len / vis med",
                "len / vis max", "buffer", "side", "local", "least zone m", "corridor m"):
        out.add_column(col, justify="right")
    for (name, count), case in rows.items():
        base = rows.get((name, 0))
        ratio = (statistics.median(case.wall_s) / statistics.median(base.wall_s)
                 if base and base.wall_s and case.wall_s else math.nan)
        out.add_row(SHORT.get(name, name), str(count), _median(case.detours, ".4f"),
                    _median(case.bends, ".0f"), f"{case.planned}/{case.tried}",
                    _median(case.wall_s),
                    _median(case.plan_s), _median(case.planner_s), _median(case.problem_s),
                    _median(case.optimize_s), "-" if math.isnan(ratio) else f"{ratio:.2f}",
                    _median(case.ratios, ".4f"),
                    f"{max(case.ratios):.4f}" if case.ratios else "-",
                    _median(case.buffer, ".4f"), _median(case.side, ".4f"),
                    _median(case.local, ".4f"),
                    _median(case.least_m, ".1f"), _median(case.corridor_m, ".0f"))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="zone layouts per DEM")
    parser.add_argument("--runs", type=int, default=5, help="timed runs per request")
    parser.add_argument("--margin", type=float, default=25.0, help="airspace.margin_m")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--tiles", nargs="*", default=list(TILES), choices=TILES,
                        metavar="NAME")
    parser.add_argument("--counts", nargs="*", type=int, default=[0, 1, 10, 50])
    args = parser.parse_args()
    console = Console() if Console().is_terminal else Console(width=240)
    service = PlannerService()
    rows: dict[tuple[str, int], Case] = {}
    warmed = False
    for name, path in tiles(args.tiles, console):
        terrain = default_dem() if path is None else load_dem(path)
        rng = np.random.default_rng([args.seed, TILES.index(name)])
        start, goal = next(random_routes(terrain, rng, 1, min_m=ROUTE_M, max_m=ROUTE_M))
        frame = RouteFrame.from_endpoints(start.lat, start.lon, goal.lat, goal.lon)
        console.print(f"{name}: route {start.lat:.5f},{start.lon:.5f} -> {goal.lat:.5f},"
                      f"{goal.lon:.5f} ({frame.length_m:.0f} m)", highlight=False)
        if not warmed:  # numba kernels and the tile load on the first plan
            t0 = time.perf_counter()
            service.plan(parse_request(request_data(start, goal, path, [], args.margin, 0)))
            console.print(f"warm-up plan: {time.perf_counter() - t0:.2f} s")
            warmed = True
        for seed in range(args.seeds):
            layout = zone_layout(frame, np.random.default_rng([args.seed, TILES.index(name),
                                                               seed, 23]), args.margin)
            for count in args.counts:
                case = rows.setdefault((name, count), Case())
                data = request_data(start, goal, path, layout[:count], args.margin, seed)
                ratio = run_case(service, data, ((start.lat, start.lon), (goal.lat, goal.lon)),
                                 args.runs, case,
                                 f"{name} seed {seed} {count} zones")
                console.print(f"  seed {seed}, {count} zones: {case.wall_s[-1]:.2f} s, "
                              f"length ratio {ratio:.4f}", highlight=False)
    rows = dict(sorted(rows.items(), key=lambda kv: (TILES.index(kv[0][0]), kv[0][1])))
    console.print(table(rows, args.margin))
    for note in (n for case in rows.values() for n in case.notes):
        console.print(note, highlight=False)
    console.print(summary(rows), highlight=False)
    return 0


def summary(rows: dict[tuple[str, int], Case]) -> str:
    """The issue's two goals, per zone count: time over the 0-zone time per DEM (<= 1.5x at
    10 zones) and the feasible plans within 3 % of the visibility path."""
    lines = []
    for count in sorted({c for _, c in rows} - {0}):
        times, within, total = [], 0, 0
        for (name, c), case in rows.items():
            base = rows.get((name, 0))
            if c != count or base is None or not base.wall_s or not case.wall_s:
                continue
            times.append(statistics.median(case.wall_s) / statistics.median(base.wall_s))
            within += sum(r <= 1.03 for r in case.ratios)
            total += len(case.ratios)
        if times:
            lines.append(f"{count} zones: time x {min(times):.2f}..{max(times):.2f} of 0 zones "
                         f"(median {statistics.median(times):.2f}); {within}/{total} planned "
                         "paths within 3 % of the visibility path")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
