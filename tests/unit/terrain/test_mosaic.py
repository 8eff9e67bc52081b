"""Projected GeoTIFF tiles (a folder or a list) as one DEM with exact seams (terrain.mosaic).

Tiles are written here with tifffile in EPSG:32618 (UTM 18N) from known heights. The seam
checks compare the proof over the mosaic with the proof over one tile of the same posts
(identical), and with an independent brute-force bilinear checker of this file's own.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import tifffile
from pyproj import Transformer

from gcs_planner.errors import InputError
from gcs_planner.terrain.clearance import leg_clearance
from gcs_planner.terrain.dem import Bounds, TileSet
from gcs_planner.terrain.geokey_directory import encode_geokeys
from gcs_planner.terrain.io import DemRules, load_dem
from gcs_planner.terrain.mosaic import ProjectedMosaic
from gcs_planner.terrain.projected import ProjectedDem

D = 10.0  # post spacing, metres
N = 21  # posts per tile side: neighbours share their edge row/column
X0, Y0 = 500_000.0, 4_500_000.0  # north-west post of the mosaic, UTM 18N
TO_LATLON = Transformer.from_crs("EPSG:32618", "EPSG:4326", always_xy=True)
TO_GRID = Transformer.from_crs("EPSG:4326", "EPSG:32618", always_xy=True)


def ground(rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Known heights at mosaic posts (row down, col east): a tilted, bumpy surface."""
    return 200.0 + 0.5 * rows + 0.3 * cols + 6.0 * np.sin(rows / 3.0) * np.cos(cols / 4.0)


def write_utm(path: Path, heights: np.ndarray, *, x: float, y: float, d: float = D,
              epsg: int = 32618, nodata: str | None = None) -> Path:
    """A float32 GeoTIFF whose post (0, 0) centre is at (x, y) (PixelIsArea tiepoint)."""
    directory, doubles, ascii = encode_geokeys({1024: 1, 1025: 1, 3072: epsg})
    tags: list[tuple[Any, ...]] = [(33550, "d", 3, (d, d, 0.0), True),
            (33922, "d", 6, (0.0, 0.0, 0.0, x - d / 2, y + d / 2, 0.0), True),
            (34735, "H", len(directory), directory, True)]
    if doubles:
        tags.append((34736, "d", len(doubles), doubles, True))
    if ascii:
        tags.append((34737, "s", 0, ascii, True))
    if nodata is not None:
        tags.append((42113, "s", 0, nodata, True))
    tifffile.imwrite(path, heights.astype(np.float32), metadata=None, extratags=tags)
    return path


def tile_heights(tr: int, tc: int) -> np.ndarray:
    r, c = np.mgrid[0:N, 0:N]
    return ground(r + tr * (N - 1.0), c + tc * (N - 1.0))


def write_2x2(folder: Path, skip: tuple[int, int] | None = None) -> list[Path]:
    """Four tiles of N x N posts, neighbours sharing an edge (origins N-1 posts apart)."""
    folder.mkdir(exist_ok=True)
    out = []
    for tr in range(2):
        for tc in range(2):
            if (tr, tc) == skip:
                continue
            out.append(write_utm(folder / f"t{tr}{tc}.tif", tile_heights(tr, tc),
                                 x=X0 + tc * (N - 1) * D, y=Y0 - tr * (N - 1) * D))
    return out


def latlon(x: float, y: float) -> tuple[float, float]:
    lon, lat = TO_LATLON.transform(x, y)
    return float(lat), float(lon)


def test_a_folder_of_2x2_tiles_is_one_grid_of_their_posts(tmp_path):
    write_2x2(tmp_path / "tiles")
    dem = load_dem(tmp_path / "tiles")
    assert isinstance(dem, ProjectedMosaic) and dem.shape == (2 * N - 1, 2 * N - 1)
    r, c = np.mgrid[0:2 * N - 1, 0:2 * N - 1]
    np.testing.assert_array_equal(dem.heights, ground(r, c).astype(np.float32))
    assert (dem.x0, dem.y0, dem.dx, dem.dy) == (X0, Y0, D, D)
    assert dem.covered.all() and len(dem.tiles) == 4
    lat, lon = latlon(X0 + 30 * D, Y0 - 25 * D)  # a post inside tile (1, 1)
    assert dem.height_at(lat, lon) == pytest.approx(float(np.float32(ground(25, 30))),
                                                    abs=1e-3)


def test_a_list_of_tiles_is_the_same_mosaic_as_their_folder(tmp_path):
    files = write_2x2(tmp_path / "tiles")
    listed = load_dem([str(f) for f in reversed(files)])
    folder = load_dem(tmp_path / "tiles")
    assert isinstance(listed, ProjectedMosaic)
    np.testing.assert_array_equal(listed.heights, folder.heights)


def one_tile_of_the_same_posts(tmp_path: Path) -> ProjectedDem:
    r, c = np.mgrid[0:2 * N - 1, 0:2 * N - 1]
    dem = load_dem(write_utm(tmp_path / "whole.tif", ground(r, c), x=X0, y=Y0))
    assert isinstance(dem, ProjectedDem)
    return dem


def test_legs_across_seams_are_proven_exactly_as_on_one_tile(tmp_path):
    write_2x2(tmp_path / "tiles")
    mosaic, whole = load_dem(tmp_path / "tiles"), one_tile_of_the_same_posts(tmp_path)
    # across the vertical seam, the horizontal one, diagonally through the corner, and
    # along the seam column itself
    legs = [((X0 + 3 * D, Y0 - 7 * D), (X0 + 37 * D, Y0 - 12 * D)),
            ((X0 + 9 * D, Y0 - 2 * D), (X0 + 14 * D, Y0 - 38 * D)),
            ((X0 + 2 * D, Y0 - 2 * D), (X0 + 38 * D, Y0 - 38 * D)),
            ((X0 + 20 * D, Y0 - 1 * D), (X0 + 20 * D, Y0 - 39 * D))]
    for (xa, ya), (xb, yb) in legs:
        pts = np.array([[*latlon(xa, ya), 260.0], [*latlon(xb, yb), 275.0]])
        a, b = leg_clearance(pts, mosaic), leg_clearance(pts, whole)
        assert not a.unknown[0]
        assert a.min_clearance_m[0] == b.min_clearance_m[0]
        assert a.min_fraction[0] == b.min_fraction[0]


def brute_force_min(points: np.ndarray, tiles: list[tuple[np.ndarray, float, float]],
                    samples: int = 200_001) -> float:
    """This file's own checker: the leg sampled densely in lat/lon, each sample mapped to
    UTM, the ground the bilinear surface of the posts of a tile holding it (tiles given
    with the seam rule already applied to their shared posts)."""
    t = np.linspace(0.0, 1.0, samples)
    p = points[0] + t[:, None] * (points[1] - points[0])
    x, y = TO_GRID.transform(p[:, 1], p[:, 0])
    x, y = np.asarray(x), np.asarray(y)
    best = np.full(samples, np.nan)
    for h, tx, ty in tiles:
        r, c = (ty - y) / D, (x - tx) / D
        inside = (r >= 0) & (r <= h.shape[0] - 1) & (c >= 0) & (c <= h.shape[1] - 1)
        r0 = np.clip(np.floor(r), 0, h.shape[0] - 2).astype(int)
        c0 = np.clip(np.floor(c), 0, h.shape[1] - 2).astype(int)
        fr, fc = r - r0, c - c0
        g = ((1 - fr) * ((1 - fc) * h[r0, c0] + fc * h[r0, c0 + 1])
             + fr * ((1 - fc) * h[r0 + 1, c0] + fc * h[r0 + 1, c0 + 1]))
        best = np.where(inside, np.fmax(best, g), best)
    assert not np.isnan(best).any()
    return float(np.min(p[:, 2] - best))


def test_where_shared_edges_disagree_the_higher_post_is_the_ground(tmp_path):
    """The east tile's shared edge column reads 9 m higher than the west tile's: the mosaic
    takes the higher, and the proof of a leg across the seam equals the checker's."""
    west = ground(*np.mgrid[0:N, 0:N]).astype(np.float32)
    east = ground(*np.mgrid[0:N, N - 1:2 * N - 1]).astype(np.float32)
    east[:, 0] += 9.0
    folder = tmp_path / "tiles"
    folder.mkdir()
    write_utm(folder / "w.tif", west, x=X0, y=Y0)
    write_utm(folder / "e.tif", east, x=X0 + (N - 1) * D, y=Y0)
    dem = load_dem(folder)
    assert isinstance(dem, ProjectedMosaic)
    np.testing.assert_array_equal(dem.heights[:, N - 1], east[:, 0])
    # the seam rule, applied here to the west tile's own copy of the shared column
    west_seam = west.astype(np.float64)
    west_seam[:, -1] = np.maximum(west[:, -1], east[:, 0])
    tiles = [(west_seam, X0, Y0), (east.astype(np.float64), X0 + (N - 1) * D, Y0)]
    pts = np.array([[*latlon(X0 + 12 * D, Y0 - 4 * D), 222.0],
                    [*latlon(X0 + 29 * D, Y0 - 16 * D), 226.0]])
    proof = leg_clearance(pts, dem)
    checker = brute_force_min(pts, tiles)
    assert not proof.unknown[0]
    # never more clearance than the checker finds; within sampling of it (~1 mm x slope)
    assert proof.min_clearance_m[0] <= checker + 1e-6
    assert proof.min_clearance_m[0] == pytest.approx(checker, abs=2e-3)
    # the seam itself holds the minimum: the higher edge is what the leg must clear
    x, y = TO_GRID.transform(float(proof.min_lon[0]), float(proof.min_lat[0]))
    assert (x - X0) / D == pytest.approx(N - 1, abs=1e-3)


def test_a_hole_between_tiles_is_off_the_dem_not_a_void(tmp_path):
    write_2x2(tmp_path / "tiles", skip=(1, 1))
    dem = load_dem(tmp_path / "tiles")
    assert isinstance(dem, ProjectedMosaic)
    lat, lon = latlon(X0 + 30 * D, Y0 - 30 * D)  # where tile (1, 1) would be
    assert np.isnan(dem.height_at(lat, lon)) and not dem.contains(lat, lon)
    lat_in, lon_in = latlon(X0 + 5 * D, Y0 - 5 * D)
    assert dem.contains(lat_in, lon_in) and np.isfinite(dem.height_at(lat_in, lon_in))
    leg = np.array([[lat_in, lon_in, 400.0], [lat, lon, 400.0]])
    assert leg_clearance(leg, dem).unknown[0]


def test_fill_fills_a_tiles_nodata_but_never_the_hole_between_tiles(tmp_path):
    folder = tmp_path / "tiles"
    write_2x2(folder, skip=(1, 1))
    h = tile_heights(0, 0)
    h[5:7, 5:7] = -9999.0
    write_utm(folder / "t00.tif", h, x=X0, y=Y0, nodata="-9999")
    raw = load_dem(folder)
    assert isinstance(raw, ProjectedMosaic) and np.isnan(raw.heights[5, 5])
    filled = load_dem(folder, DemRules(fill=True, fill_margin_m=10.0, convert=False))
    assert isinstance(filled, ProjectedMosaic)
    rim = np.nanmax(raw.heights[4:8, 4:8])
    assert filled.heights[5, 5] == pytest.approx(rim + 10.0)
    assert np.isnan(filled.heights[30, 30]) and not filled.covered[30, 30]


def test_a_window_reads_only_the_posts_around_the_route(tmp_path):
    write_2x2(tmp_path / "tiles")
    full = load_dem(tmp_path / "tiles")
    south, west = latlon(X0 + 15 * D, Y0 - 24 * D)
    north, east = latlon(X0 + 24 * D, Y0 - 15 * D)
    box = Bounds(south=south, west=west, north=north, east=east)
    part = load_dem(tmp_path / "tiles", window=box)
    assert isinstance(part, ProjectedMosaic)
    assert part.shape[0] < full.shape[0] and part.shape[1] < full.shape[1]
    row, col = round((full.y0 - part.y0) / D), round((part.x0 - full.x0) / D)
    rows, cols = part.shape
    np.testing.assert_array_equal(part.heights, full.heights[row:row + rows, col:col + cols])
    mid = latlon(X0 + 20 * D, Y0 - 20 * D)
    assert part.height_at(*mid) == full.height_at(*mid)


def one_line(err: pytest.ExceptionInfo[InputError]) -> str:
    text = str(err.value)
    assert "\n" not in text
    return text


def test_tiles_in_different_crss_are_refused_naming_both(tmp_path):
    write_utm(tmp_path / "a.tif", tile_heights(0, 0), x=X0, y=Y0)
    write_utm(tmp_path / "b.tif", tile_heights(0, 1), x=X0 + (N - 1) * D, y=Y0, epsg=32619)
    with pytest.raises(InputError) as err:
        load_dem(tmp_path)
    text = one_line(err)
    assert text.startswith(f"{tmp_path / 'b.tif'}: tile is in EPSG:32619 WGS 84 / UTM zone "
                           f"19N, {tmp_path / 'a.tif'} in EPSG:32618 WGS 84 / UTM zone 18N")
    assert "must share one CRS" in text


def test_tiles_off_one_lattice_are_refused_naming_both(tmp_path):
    write_utm(tmp_path / "a.tif", tile_heights(0, 0), x=X0, y=Y0)
    write_utm(tmp_path / "b.tif", tile_heights(0, 1), x=X0 + (N - 1) * D + 2.5, y=Y0)
    with pytest.raises(InputError) as err:
        load_dem([tmp_path / "a.tif", tmp_path / "b.tif"])
    assert one_line(err) == (f"{tmp_path / 'b.tif'}: posts are off the lattice of "
                             f"{tmp_path / 'a.tif'} by +0.0000 rows, +0.2500 columns: tiles "
                             "of one mosaic must lie on one grid (origins differing by whole "
                             "posts)")


def test_tiles_of_different_spacing_are_refused_naming_both(tmp_path):
    write_utm(tmp_path / "a.tif", tile_heights(0, 0), x=X0, y=Y0)
    write_utm(tmp_path / "b.tif", tile_heights(0, 1), x=X0 + 200.0, y=Y0, d=5.0)
    with pytest.raises(InputError) as err:
        load_dem(tmp_path)
    assert one_line(err).startswith(f"{tmp_path / 'b.tif'}: post spacing 5 x 5 differs "
                                    f"from {tmp_path / 'a.tif'}'s 10 x 10")


def test_a_projected_tile_and_lat_lon_tiles_are_refused_as_one_mosaic(tmp_path):
    from gcs_planner.terrain.dem import Dem
    from gcs_planner.terrain.geotiff import write_geotiff

    write_utm(tmp_path / "a.tif", tile_heights(0, 0), x=X0, y=Y0)
    write_geotiff(Dem(np.zeros((11, 11)), 41.0, -75.0, 0.1, 0.1), tmp_path / "b.tif")
    with pytest.raises(InputError) as err:
        load_dem(tmp_path)
    assert "a.tif: a projected DEM (EPSG:32618 WGS 84 / UTM zone 18N) cannot share a " \
           f"mosaic with lat/lon tiles such as {tmp_path / 'b.tif'}" in one_line(err)


def test_lat_lon_tiles_stay_a_tile_set(tmp_path):
    from gcs_planner.terrain.dem import Dem
    from gcs_planner.terrain.geotiff import write_geotiff

    a = write_geotiff(Dem(np.full((11, 11), 5.0), 41.0, -75.0, 0.1, 0.1), tmp_path / "a.tif")
    b = write_geotiff(Dem(np.full((11, 11), 7.0), 41.0, -74.0, 0.1, 0.1), tmp_path / "b.tif")
    terrain = load_dem([a, b])
    assert isinstance(terrain, TileSet) and len(terrain.tiles) == 2
    assert terrain.height_at(40.5, -73.5) == 7.0


def test_a_missing_tile_of_a_list_is_named(tmp_path):
    files = write_2x2(tmp_path / "tiles")
    with pytest.raises(InputError) as err:
        load_dem([files[0], tmp_path / "nope.tif"])
    assert one_line(err) == f"{tmp_path / 'nope.tif'}: no such file"


def test_lat_lon_tiles_disagreeing_on_their_shared_edge_are_judged_on_the_higher():
    """SRTM-style neighbours share the column at 74 W; the west tile reads it 40 m higher.
    The point height there and the proof of a leg across it both take the higher edge;
    each side of the seam stays its own tile's surface."""
    from gcs_planner.terrain.dem import Dem

    west_h = np.full((11, 11), 10.0)
    west_h[:, -1] = 50.0
    west = Dem(west_h, 41.0, -75.0, 0.1, 0.1, source="w")
    east = Dem(np.full((11, 11), 10.0), 41.0, -74.0, 0.1, 0.1, source="e")
    tiles = TileSet((west, east))
    assert tiles.height_at(40.55, -74.0) == 50.0  # the east tile owns the line; west is higher
    assert tiles.height_at(40.55, -73.95) == 10.0
    assert tiles.height_at(40.55, -74.05) == pytest.approx(30.0)
    leg = np.array([[40.55, -74.3, 100.0], [40.55, -73.7, 100.0]])
    proof = leg_clearance(leg, tiles)
    assert not proof.unknown[0]
    assert proof.min_clearance_m[0] == pytest.approx(50.0, abs=1e-9)
    assert proof.min_lon[0] == pytest.approx(-74.0, abs=1e-9)
    # the same leg over the east tile alone would claim 90 m
    assert leg_clearance(np.array([[40.55, -74.0, 100.0], [40.55, -73.7, 100.0]]),
                         east).min_clearance_m[0] == pytest.approx(90.0)


def test_a_request_names_tiles_as_a_list_relative_to_itself(tmp_path):
    from gcs_planner.request import parse_request
    from gcs_planner.terrain.io import DemFiles

    files = write_2x2(tmp_path / "tiles")
    source = tmp_path / "r.toml"
    names = [f"tiles/{f.name}" for f in files]
    route = {"start": {"lat": 40.6, "lon": -75.0}, "goal": {"lat": 40.601, "lon": -75.0}}

    def parse(dem: object):
        return parse_request({"route": route, "terrain": {"dem": dem}}, source=source)

    request = parse([*names, names[0]])
    assert isinstance(request.dem, DemFiles) and list(request.dem) == files  # once each
    assert request.dem.name == "t00.tif + 3 more"
    dem = load_dem(request.dem)
    assert isinstance(dem, ProjectedMosaic) and dem.shape == (2 * N - 1, 2 * N - 1)
    one = parse([names[0]])
    assert one.dem == files[0]
    for bad in ([], [3], {"a": 1}, 7):
        with pytest.raises(InputError) as err:
            parse(bad)
        assert one_line(err) == (f"{source}: field 'terrain.dem': must be a file or folder "
                                 f"name, or a non-empty list of them, got {bad!r}")


def test_terrain_info_of_a_mosaic_names_its_tiles_and_uncovered_posts(tmp_path):
    from gcs_planner.app.terrain import info

    files = write_2x2(tmp_path / "tiles", skip=(0, 1))
    (only,) = info(tmp_path / "tiles")
    assert only["tiles"] == [str(f) for f in files]
    assert only["uncovered"] == (N - 1) * (N - 1)  # tile (0, 1) less its shared edges
    assert only["crs"]["epsg"] == 32618 and (only["rows"], only["cols"]) == (2 * N - 1,
                                                                            2 * N - 1)
