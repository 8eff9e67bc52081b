"""Survey planning time (issue 29: a 1 km2 survey with terrain following in <= 1 s).

For square-ish polygons of about 1 km2 on the real tiles of ``../shared/terrain-samples``
(the Presidential Range on N44W072, the Alps above Nice on N43E006; a tile that is absent is
reported and skipped) and on the embedded default tile: ``survey.plan_survey`` (lines, the
height band held on every leg by the exact clearance walk, photos, the shapely coverage
proof) after a warm-up, median of ``--repeats``; then the whole request
(``PlannerService().plan``: DEM read, CGSA transit from a takeoff 500 m away and back,
mission build, the verdict as written) once. Camera: 13.2 x 8.8 mm, 8.8 mm lens, 5472 x 3648
px, at 80 m, 75/65 % overlap.

Then a plane's survey of ~1 km2 at 100 m on the default tile (from its shelf, landing back
there): the whole request, median of ``--repeats``, with the time ``commanded_altitudes``
takes to solve the waypoint altitudes (``vehicles.plane_altitude``).

    python bench/survey_planning.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from gcs_planner.app import PlannerService
from gcs_planner.request import parse_request
from gcs_planner.survey import parse_survey, plan_survey
from gcs_planner.terrain.default_tile import DEFAULT_TILE_PATH
from gcs_planner.terrain.io import load_dem

SAMPLES = Path(__file__).resolve().parents[1].parent / "shared" / "terrain-samples"
CAMERA = {"sensor_w_mm": 13.2, "sensor_h_mm": 8.8, "focal_mm": 8.8, "image_w_px": 5472,
          "image_h_px": 3648}
CASES = (("N44W072.hgt", 44.266, -71.312), ("N43E006.hgt", 43.800, 6.600),
         (DEFAULT_TILE_PATH.name, 46.080, -29.950))


def _square(lat: float, lon: float, side_m: float = 1000.0) -> list[list[float]]:
    dlat = side_m / 111_132.0
    dlon = side_m / (111_320.0 * math.cos(math.radians(lat)))
    return [[lat, lon], [lat, lon + dlon], [lat + dlat, lon + dlon * 1.05], [lat + dlat, lon]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    table = Table(title="Survey planning, ~1 km2 at 80 m AGL (goal <= 1 s)")
    for column in ("DEM", "area ha", "lines", "photos", "waypoints", "uncovered m2",
                   "plan_survey s", "whole request s", "feasible"):
        table.add_column(column, justify="right")
    for name, lat, lon in CASES:
        path = DEFAULT_TILE_PATH if name == DEFAULT_TILE_PATH.name else SAMPLES / name
        if not path.exists():
            table.add_row(name, *["-"] * 7, f"skipped: {path} absent")
            continue
        dem = load_dem(path)
        spec_table = {"polygon": _square(lat, lon), "agl_m": 80, "camera": CAMERA}
        spec = parse_survey(spec_table)
        plan_survey(spec, dem, clearance_m=30)  # warm-up: numba, caches
        times = []
        for _ in range(args.repeats):
            started = time.perf_counter()
            survey = plan_survey(spec, dem, clearance_m=30)
            times.append(time.perf_counter() - started)
        request = parse_request({
            "route": {"start": {"lat": lat - 0.0045, "lon": lon, "alt_m": 40}},
            "terrain": {"dem": str(path)}, "planner": {"iterations": 200},
            "survey": spec_table})
        started = time.perf_counter()
        result = PlannerService().plan(request)
        whole = time.perf_counter() - started
        table.add_row(name, f"{survey.coverage.polygon_m2 / 1e4:.1f}", str(len(survey.lines)),
                      str(survey.photo_count), str(len(survey.path.points)),
                      f"{survey.coverage.uncovered_m2:.2f}", f"{statistics.median(times):.3f}",
                      f"{whole:.2f}", str(result.feasible))
    Console(width=140).print(table)
    Console(width=140).print(_plane_table(args.repeats))


def _plane_table(repeats: int) -> Table:
    import gcs_planner.app.plane_survey as plane_survey

    solves: list[float] = []
    solve = plane_survey.commanded_altitudes

    def timed(*args: object, **kwargs: object):  # type: ignore[no-untyped-def]
        started = time.perf_counter()
        out = solve(*args, **kwargs)  # type: ignore[arg-type]
        solves.append(time.perf_counter() - started)
        return out

    plane_survey.commanded_altitudes = timed  # type: ignore[assignment]
    shelf = {"lat": 46.12, "lon": -29.775, "alt_m": 40, "alt_ref": "agl"}
    request = parse_request({
        "route": {"start": shelf}, "constraints": {"clearance_m": 30.0},
        "planner": {"iterations": 150}, "mission": {"vehicle": "plane", "finish": "land"},
        "survey": {"polygon": _square(46.1215, -29.770), "agl_m": 100,
                   "agl_tolerance_m": 6, "camera": CAMERA}})
    PlannerService().plan(request)  # warm-up
    solves.clear()
    times, result = [], None
    for _ in range(repeats):
        started = time.perf_counter()
        result = PlannerService().plan(request)
        times.append(time.perf_counter() - started)
    plane_survey.commanded_altitudes = solve
    assert result is not None and result.survey is not None
    survey = result.survey
    table = Table(title="A plane's survey, ~1 km2 at 100 m AGL on the default tile")
    for column in ("area ha", "lines", "photos", "mission items", "altitudes solve s",
                   "whole request s", "flown AGL m (model)", "feasible"):
        table.add_column(column, justify="right")
    low, high = survey.flown_agl_m or (math.nan, math.nan)
    table.add_row(f"{survey.coverage.polygon_m2 / 1e4:.1f}", str(len(survey.lines)),
                  str(survey.photo_count), str(len(result.mission.items)),
                  f"{statistics.median(solves):.2f}", f"{statistics.median(times):.2f}",
                  f"{low:.1f}-{high:.1f}", str(result.feasible))
    return table


if __name__ == "__main__":
    main()
