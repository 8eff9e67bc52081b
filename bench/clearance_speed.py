"""Exact leg clearance: milliseconds per route, against brute-force samplers on the same legs.

Routes of 2, 10 and 40 km (41 legs each, zig-zagging so no leg follows a grid line) on a
1-arc-second DEM (3601 x 3601 posts, random relief) and on a two-tile set across its seam.
Prints the median of ``--repeats`` calls of ``leg_clearance`` and of sampling every 1 m and
every 0.05 m, with how far each sampler's minimum stays above the exact one.

    python bench/clearance_speed.py [--repeats 20]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from gcs_planner.terrain.clearance import leg_clearance, sample_legs
from gcs_planner.terrain.dem import Dem, TileSet

ARC_SECOND = 1.0 / 3600.0


def one_arc_second_tile(lat_floor: int, rng: np.random.Generator) -> Dem:
    """A 1x1 degree tile of 1" posts: random 0-300 m per post (smoothed a little) on a slope."""
    h = rng.uniform(0.0, 300.0, (3601, 3601)) + np.linspace(0.0, 1500.0, 3601)
    h = 0.25 * (h + np.roll(h, 1, 0) + np.roll(h, 1, 1) + np.roll(h, (1, 1), (0, 1)))
    return Dem(h, lat0=lat_floor + 1.0, lon0=7.0, dlat=ARC_SECOND, dlon=ARC_SECOND,
               source=f"N{lat_floor}E007 (synthetic)")


def route(length_km: float, lat: float, rng: np.random.Generator) -> np.ndarray:
    """(42, 3) vertices: 41 legs from (lat, 7.2) going north-east, zig-zagging, at 2000 m."""
    n = 42
    dlat = length_km / 111.0 / (n - 1)
    lats = lat + dlat * np.arange(n)
    lons = 7.2 + 0.7 * dlat * np.arange(n) + rng.uniform(-0.3, 0.3, n) * dlat
    return np.column_stack([lats, lons, np.full(n, 2000.0)])


def _median_ms(func, repeats: int) -> float:
    func()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return 1000.0 * statistics.median(times)


def _sampled_min(points: np.ndarray, terrain, step_m: float) -> float:
    s = sample_legs(points, step_m=step_m)
    return float((s.alt_amsl_m - terrain.height(s.lat, s.lon)).min())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    south, north = one_arc_second_tile(45, rng), one_arc_second_tile(46, rng)
    cases = [(f"{km:g} km", south, route(km, 45.3, rng)) for km in (2, 10, 40)]
    cases.append(("10 km, seam", TileSet((south, north)),
                  route(10.0, 45.96, rng)))
    table = Table(title=f"leg_clearance on 41-leg routes (median of {args.repeats})")
    for col in ("route", "cells", "exact ms", "1 m ms", "1 m misses by", "0.05 m ms",
                "0.05 m misses by"):
        table.add_column(col, justify="right")
    for name, terrain, points in cases:
        exact = leg_clearance(points, terrain)
        low = exact.min_clearance
        row = [name, str(int(exact.n_pieces.sum())),
               f"{_median_ms(lambda p=points, t=terrain: leg_clearance(p, t), args.repeats):.2f}"]
        for step in (1.0, 0.05):
            repeats = max(3, args.repeats // (10 if step < 1 else 1))
            ms = _median_ms(lambda p=points, t=terrain, s=step: _sampled_min(p, t, s), repeats)
            row += [f"{ms:.1f}", f"{_sampled_min(points, terrain, step) - low:.4f}"]
        table.add_row(*row)
    Console().print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
