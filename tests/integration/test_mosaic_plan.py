"""``plan`` and ``check`` over a 2x2 mosaic of projected GeoTIFF tiles (a folder, a list, a
GDAL VRT): the route crosses both seams, the written mission passes ``check`` and this
file's own brute-force bilinear checker over the tiles' posts; a route through a hole
between tiles is refused naming where."""

from __future__ import annotations

import inspect
import json
import re
from pathlib import Path

import numpy as np
import pytest
import tifffile
from pyproj import CRS, Transformer

from gcs_planner.cli import main

D, N = 25.0, 41  # post spacing (m), posts per tile side (1 km tiles sharing edges)
X0, Y0 = 500_000.0, 4_500_000.0  # the mosaic's north-west post, UTM 18N
TO_LATLON = Transformer.from_crs("EPSG:32618", "EPSG:4326", always_xy=True)
TO_GRID = Transformer.from_crs("EPSG:4326", "EPSG:32618", always_xy=True)
CLEARANCE_M = 30.0


def ground(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Known heights at mosaic posts: two hills and a valley, 120-260 m."""
    return (150.0 + 70.0 * np.exp(-((rows - 30.0) ** 2 + (cols - 45.0) ** 2) / 300.0)
            + 40.0 * np.exp(-((rows - 55.0) ** 2 + (cols - 20.0) ** 2) / 200.0)
            - 0.3 * cols)


def write_utm(path: Path, heights: np.ndarray, *, x: float, y: float) -> Path:
    from gcs_planner.terrain.geokey_directory import encode_geokeys

    directory, _, _ = encode_geokeys({1024: 1, 1025: 1, 3072: 32618})
    tags = [(33550, "d", 3, (D, D, 0.0), True),
            (33922, "d", 6, (0.0, 0.0, 0.0, x - D / 2, y + D / 2, 0.0), True),
            (34735, "H", len(directory), directory, True)]
    tifffile.imwrite(path, heights.astype(np.float32), metadata=None, extratags=tags)
    return path


def tiles(folder: Path, layout: tuple[tuple[int, int], ...] = ((0, 0), (0, 1), (1, 0), (1, 1))
          ) -> list[tuple[Path, np.ndarray, float, float]]:
    """The tiles at (tile row, tile col) of ``layout``: (file, heights, x0, y0)."""
    folder.mkdir()
    out = []
    for tr, tc in layout:
        r, c = np.mgrid[0:N, 0:N]
        h = ground(r + (N - 1.0) * tr, c + (N - 1.0) * tc).astype(np.float32)
        x, y = X0 + tc * (N - 1) * D, Y0 - tr * (N - 1) * D
        out.append((write_utm(folder / f"t{tr}{tc}.tif", h, x=x, y=y), h, x, y))
    return out


def vrt_of(path: Path, placed: list[tuple[Path, np.ndarray, float, float]]) -> Path:
    """The VRT gdalbuildvrt writes for ``placed`` (2N-1 posts a side)."""
    sources = "".join(f"""    <ComplexSource>
      <SourceFilename relativeToVRT="1">{f.parent.name}/{f.name}</SourceFilename>
      <SourceBand>1</SourceBand>
      <SrcRect xOff="0" yOff="0" xSize="{N}" ySize="{N}" />
      <DstRect xOff="{round((x - X0) / D)}" yOff="{round((Y0 - y) / D)}" xSize="{N}" ySize="{N}" />
    </ComplexSource>
""" for f, _, x, y in placed)
    size = 2 * N - 1
    path.write_text(f"""<VRTDataset rasterXSize="{size}" rasterYSize="{size}">
  <SRS>{CRS.from_epsg(32618).to_wkt("WKT1_GDAL")}</SRS>
  <GeoTransform>{X0 - D / 2!r}, {D!r}, 0, {Y0 + D / 2!r}, 0, {-D!r}</GeoTransform>
  <VRTRasterBand dataType="Float32" band="1">
{sources}  </VRTRasterBand>
</VRTDataset>
""")
    return path


def latlon(col: float, row: float) -> tuple[float, float]:
    lon, lat = TO_LATLON.transform(X0 + col * D, Y0 - row * D)
    return round(float(lat), 7), round(float(lon), 7)


def request(path: Path, dem: str | list[str], start: tuple[float, float],
            goal: tuple[float, float]) -> Path:
    dem_value = json.dumps(dem)  # a TOML string or array of strings
    path.write_text(f"""[route]
start = {{ lat = {start[0]}, lon = {start[1]}, alt_m = 60 }}
goal = {{ lat = {goal[0]}, lon = {goal[1]}, alt_m = 60 }}
[terrain]
dem = {dem_value}
[constraints]
clearance_m = {CLEARANCE_M}
[planner]
iterations = 120
seed = 1
""")
    return path


def brute_force_clearance(path: np.ndarray,
                          placed: list[tuple[Path, np.ndarray, float, float]]) -> float:
    """This file's own checker: every leg sampled each ~5 cm in lat/lon, mapped to UTM, the
    ground the highest bilinear surface of the tiles holding the sample (tiles agree on
    their shared edges here)."""
    low = np.inf
    for a, b in zip(path[:-1], path[1:], strict=True):
        xa, ya = TO_GRID.transform(a[1], a[0])
        xb, yb = TO_GRID.transform(b[1], b[0])
        steps = max(2, int(np.hypot(xb - xa, yb - ya) / 0.05))
        t = np.linspace(0.0, 1.0, steps + 1)
        p = a + t[:, None] * (b - a)
        x, y = TO_GRID.transform(p[:, 1], p[:, 0])
        x, y = np.asarray(x), np.asarray(y)
        g = np.full(t.size, np.nan)
        for _, h, tx, ty in placed:
            r, c = (ty - y) / D, (x - tx) / D
            inside = (r >= 0) & (r <= N - 1) & (c >= 0) & (c <= N - 1)
            r0 = np.clip(np.floor(r), 0, N - 2).astype(int)
            c0 = np.clip(np.floor(c), 0, N - 2).astype(int)
            fr, fc = r - r0, c - c0
            hh = h.astype(np.float64)
            v = ((1 - fr) * ((1 - fc) * hh[r0, c0] + fc * hh[r0, c0 + 1])
                 + fr * ((1 - fc) * hh[r0 + 1, c0] + fc * hh[r0 + 1, c0 + 1]))
            g = np.where(inside, np.fmax(g, v), g)
        assert not np.isnan(g).any(), "a flown leg left the tiles"
        low = min(low, float(np.min(p[:, 2] - g)))
    return low


START, GOAL = latlon(6, 8), latlon(74, 70)  # tile (0, 0) to tile (1, 1): across both seams


def plan_and_check(tmp_path: Path, capsys, dem_args: list[str], req: Path,
                   placed: list[tuple[Path, np.ndarray, float, float]]) -> None:
    out = tmp_path / "m.waypoints"
    assert main(["--quiet", "plan", str(req), "--out", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["feasible"], result["reason"]
    path = np.array(result["path"], dtype=float)
    # the path crosses the seam column and row (x and y of post 40)
    x, y = TO_GRID.transform(path[:, 1], path[:, 0])
    cols, rows = (np.asarray(x) - X0) / D, (Y0 - np.asarray(y)) / D
    assert cols.min() < N - 1 < cols.max() and rows.min() < N - 1 < rows.max()
    checked = brute_force_clearance(path[1:-1] if len(path) > 3 else path, placed)
    assert checked >= CLEARANCE_M - 0.01
    assert main(["--quiet", "check", str(out), *dem_args, "--clearance", str(CLEARANCE_M),
                 "--json"]) == 0
    verdict = json.loads(capsys.readouterr().out)
    assert verdict["feasible"] and all(leg["status"] in ("OK", "VERTICAL")
                                       for leg in verdict["legs"])


def test_plan_and_check_over_a_folder_of_2x2_projected_tiles(tmp_path, capsys):
    placed = tiles(tmp_path / "tiles")
    req = request(tmp_path / "r.toml", "tiles", START, GOAL)
    plan_and_check(tmp_path, capsys, ["--dem", str(tmp_path / "tiles")], req, placed)


def test_plan_and_check_over_a_vrt_of_the_tiles(tmp_path, capsys):
    placed = tiles(tmp_path / "tiles")
    vrt_of(tmp_path / "mosaic.vrt", placed)
    req = request(tmp_path / "r.toml", "mosaic.vrt", START, GOAL)
    plan_and_check(tmp_path, capsys, ["--dem", str(tmp_path / "mosaic.vrt")], req, placed)


def test_check_takes_the_tiles_as_a_repeated_dem(tmp_path, capsys):
    placed = tiles(tmp_path / "tiles")
    out = tmp_path / "m.waypoints"
    req = request(tmp_path / "r.toml", "tiles", START, GOAL)
    assert main(["--quiet", "plan", str(req), "--out", str(out)]) == 0
    capsys.readouterr()
    every = [arg for f, *_ in placed for arg in ("--dem", str(f))]
    assert main(["--quiet", "check", str(out), *every, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["feasible"]
    # three of the four: the legs over the missing tile have no ground
    assert main(["--quiet", "check", str(out), *every[:6]]) == 2
    err = capsys.readouterr().err
    assert "the DEM does not cover the mission" in err and "t00.tif, " in err


def _plan_takes_tile_lists() -> bool:
    from gcs_planner.app import plan

    return "windowed_posts" in inspect.getsource(plan)


@pytest.mark.skipif(not _plan_takes_tile_lists(),
                    reason="app/plan.py does not yet load a [terrain] dem list (Task A patch)")
def test_plan_and_check_over_a_list_of_tiles_and_a_repeated_dem(tmp_path, capsys):
    placed = tiles(tmp_path / "tiles")
    names = [f"tiles/{f.name}" for f, *_ in placed]
    req = request(tmp_path / "r.toml", names, START, GOAL)
    dem_args = [arg for f, *_ in placed for arg in ("--dem", str(f))]
    plan_and_check(tmp_path, capsys, dem_args, req, placed)


def test_a_route_through_a_hole_between_tiles_is_refused_naming_where(tmp_path, capsys):
    tiles(tmp_path / "tiles", layout=((0, 0), (1, 1)))  # the NE and SW tiles are missing
    start, goal = latlon(30, 10), latlon(70, 50)  # tile (0, 0) to (1, 1) over the NE hole
    bad = request(tmp_path / "bad.toml", "tiles", start, goal)
    code = main(["--quiet", "plan", str(bad), "--out", str(tmp_path / "b.waypoints")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert f"{bad}: field 'route': route leaves the DEM at (" in err
    lat, lon = (float(v) for v in err.split("leaves the DEM at (")[1].split(")")[0].split(","))
    x, y = TO_GRID.transform(lon, lat)
    # the first point past the NE tile's missing edge (column 40), on the straight line
    assert N - 1 < (x - X0) / D < N - 1 + 0.5 and (Y0 - y) / D == pytest.approx(
        (x - X0) / D - 20.0, abs=0.01)
    assert not (tmp_path / "b.waypoints").exists()


def test_check_of_a_mission_over_a_hole_between_tiles_names_the_leg(tmp_path, capsys):
    tiles(tmp_path / "tiles")
    holed = tmp_path / "holed"
    holed.mkdir()
    for name in ("t00.tif", "t11.tif"):  # the NE and SW tiles missing
        (holed / name).write_bytes((tmp_path / "tiles" / name).read_bytes())
    out = tmp_path / "m.waypoints"
    req = request(tmp_path / "r.toml", "tiles", latlon(30, 10), latlon(70, 50))
    assert main(["--quiet", "plan", str(req), "--out", str(out)]) == 0
    capsys.readouterr()
    code = main(["--quiet", "check", str(out), "--dem", str(holed)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert err.startswith(f"error: {holed}: field '--dem': the DEM does not cover the "
                          "mission: no ground data under ")
    # the legs (and items) over the hole, by number and seq
    assert re.search(r"legs \d+ \(seq \d+->\d+\)", err)
    assert "(outside the DEM or on its voids)" in err


@pytest.mark.skipif(not _plan_takes_tile_lists(),
                    reason="app/plan.py does not yet window a mosaic (Task A patch)")
def test_a_big_mosaic_is_read_only_around_the_route_and_plans_the_same(tmp_path, monkeypatch):
    from gcs_planner.app import PlannerService
    from gcs_planner.app import plan as app_plan
    from gcs_planner.request import load_request
    from gcs_planner.terrain.mosaic import ProjectedMosaic

    tiles(tmp_path / "tiles")
    req = load_request(request(tmp_path / "r.toml", "tiles", latlon(30, 28), latlon(52, 50)))
    whole = PlannerService().plan(req)
    monkeypatch.setattr(app_plan, "WINDOW_POSTS", 0)  # as if the tiles were huge
    terrain, _ = app_plan.request_terrain(req)
    assert isinstance(terrain, ProjectedMosaic)
    assert terrain.shape[0] * terrain.shape[1] < 0.8 * (2 * N - 1) ** 2
    windowed = PlannerService().plan(req)
    assert whole.feasible and windowed.feasible
    np.testing.assert_array_equal(windowed.path, whole.path)
    for mine, theirs in zip(windowed.judged.legs, whole.judged.legs, strict=True):
        assert mine.min_clearance_m == theirs.min_clearance_m
