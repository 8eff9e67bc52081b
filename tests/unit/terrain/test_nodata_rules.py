"""NODATA posts: a route over them is refused naming the place; ``nodata = "fill"`` fills
each hole at its highest bordering post + a margin; ``fallback`` takes a second DEM's heights
(in the same datum). Tiles are written to tmp_path."""

from pathlib import Path

import numpy as np
import pytest

from gcs_planner.app import files
from gcs_planner.app.plan import PlannerService
from gcs_planner.errors import InputError
from gcs_planner.mission import save_mission
from gcs_planner.request import parse_request
from gcs_planner.terrain.dem import Dem
from gcs_planner.terrain.geotiff import write_geotiff
from gcs_planner.terrain.io import DemRules, load_dem
from gcs_planner.terrain.nodata import fill_holes, terrain_notes
from gcs_planner.terrain.npz import write_npz

ARCSEC = 1 / 3600
N = 201
HOLE = (slice(95, 106), slice(95, 106))  # 11 x 11 posts under the straight route


def _hills() -> np.ndarray:
    r, c = np.mgrid[0:N, 0:N]
    return np.rint(300 + 40 * np.sin(r / 25.0) + 30 * np.cos(c / 30.0))


def _holey(tmp_path: Path) -> tuple[Dem, Path]:
    h = _hills()
    h[HOLE] = np.nan
    dem = Dem(h, lat0=46.1, lon0=7.0, dlat=ARCSEC, dlon=ARCSEC)
    return dem, write_geotiff(dem, tmp_path / "holey.tif", vertical_epsg=5773)


def _rim_top() -> float:
    """The highest known post bordering the hole (its ring of posts around it)."""
    ring = _hills()[94:107, 94:107].copy()
    ring[1:-1, 1:-1] = np.nan
    return float(np.nanmax(ring))


def _route(dem: Dem) -> dict:
    lat = float(dem.post_lat_lon(100, 0)[0])
    west, east = (float(dem.post_lat_lon(100, c)[1]) for c in (30, 170))
    return {"start": {"lat": lat, "lon": west, "alt_m": 40},
            "goal": {"lat": lat, "lon": east, "alt_m": 40}}


def _request(tmp_path: Path, route: dict, **terrain: object):
    return parse_request({"route": route, "terrain": terrain, "planner": {"iterations": 120}},
                         source=tmp_path / "r.toml")


def test_each_hole_is_filled_at_its_highest_rim_post_plus_the_margin():
    h = np.array([[10, 11, 12, 13, 14, 15],
                  [20, np.nan, 22, 23, np.nan, np.nan],
                  [30, 31, 32, 33, np.nan, 90],
                  [40, 41, 42, 43, 44, 45]], dtype=float)
    out, holes = fill_holes(h, 5.0)
    # hole 1 (1,1): rim 10 11 12 20 22 30 31 32 -> 32; hole 2 (1,4) (1,5) (2,4): rim has 90
    assert out[1, 1] == 37.0
    assert out[1, 4] == out[1, 5] == out[2, 4] == 95.0
    assert np.array_equal(out[~np.isnan(h)], h[~np.isnan(h)])
    assert [(x.posts, x.rim_max_m, x.filled_m) for x in holes] == [(1, 32.0, 37.0),
                                                                     (3, 90.0, 95.0)]
    assert holes[1].rows == (1, 2) and holes[1].cols == (4, 5)


def test_a_grid_with_no_known_post_stays_unknown():
    out, holes = fill_holes(np.full((3, 3), np.nan), 10.0)
    assert np.isnan(out).all() and np.isnan(holes[0].filled_m)


def test_filled_ground_is_never_lower_than_the_ground_around_the_hole(tmp_path):
    dem, tif = _holey(tmp_path)
    filled = load_dem(tif, DemRules(fill=True, fill_margin_m=0.0))
    top = _rim_top()
    lat, lon = dem.post_lat_lon(*np.mgrid[95:105.01:0.25, 95:105.01:0.25])
    assert np.all(filled.height(lat, lon) >= top)  # bilinear over the hole, between posts too
    assert filled.void_count == 0 and dem.void_count == 121


def test_a_route_over_nodata_is_refused_naming_the_place(tmp_path):
    dem, _ = _holey(tmp_path)
    with pytest.raises(InputError, match=r"route crosses a DEM void at \(46\.07222\d+, "
                                         r"7\.02\d+\), \d+ m from the start") as caught:
        PlannerService().plan(_request(tmp_path, _route(dem), dem="holey.tif"))
    assert caught.value.field == "route"


def test_a_plan_over_a_filled_hole_passes_check_and_says_what_was_filled(tmp_path):
    dem, tif = _holey(tmp_path)
    request = _request(tmp_path, _route(dem), dem="holey.tif", nodata="fill", fill_margin_m=15)
    assert request.dem_rules == DemRules(fill=True, fill_margin_m=15.0)
    filled = load_dem(request.dem, request.dem_rules)
    rim_top = _rim_top()
    assert np.all(filled.heights[HOLE] == rim_top + 15.0)
    (note,) = terrain_notes(filled)
    assert (f"121 NODATA post(s) in 1 hole(s) filled ([terrain] nodata = \"fill\": highest "
            f"bordering post + 15 m): 121 at (46.072222, 7.027778) set to {rim_top + 15:.1f} m"
            ) in note
    # the request plans on the filled heights itself, and says what was filled
    result = PlannerService().plan(request)
    assert result.feasible, result.reason
    assert note in result.warnings
    # the mission as written, checked over those heights (written losslessly)
    write_npz(filled, tmp_path / "filled.npz")
    save_mission(result.mission, tmp_path / "m.waypoints")
    checked = files.check(tmp_path / "m.waypoints", tmp_path / "filled.npz", clearance_m=30)
    assert checked.verdict == "safe", checked.judged.reason
    raw = files.check(tmp_path / "m.waypoints", tif, clearance_m=30)  # the hole unfilled
    assert raw.verdict == "unsafe" and "crosses a DEM void" in (raw.judged.reason or "")


def test_fallback_dem_heights_fill_the_holes_in_the_first_datum(tmp_path):
    dem, tif = _holey(tmp_path)
    # a coarser second DEM (2" posts) on a plane, so its bilinear height is exact anywhere;
    # in Kumul 34 heights (EGM96 - 0.87 m) -> converted back to EGM96 before it is used
    second = Dem(np.fromfunction(lambda r, c: 400.0 + 2 * r - c, (101, 101)), lat0=-6.4,
                 lon0=143.4, dlat=2 * ARCSEC, dlon=2 * ARCSEC)
    first = Dem(dem.heights, lat0=-6.39, lon0=143.41, dlat=ARCSEC, dlon=ARCSEC)
    write_geotiff(first, tmp_path / "first.tif", vertical_epsg=7651)
    write_geotiff(second, tmp_path / "second.tif", vertical_epsg=7651)
    request = _request(tmp_path, _route(first), dem="first.tif", fallback="second.tif")
    assert request.dem_rules.fallback == tmp_path / "second.tif"
    out = load_dem(request.dem, request.dem_rules)
    rows, cols = np.nonzero(np.isnan(first.heights))
    lat, lon = first.post_lat_lon(rows, cols)
    want = (400.0 + 2 * (-6.4 - lat) / (2 * ARCSEC) - (lon - 143.4) / (2 * ARCSEC)) + 0.87
    np.testing.assert_allclose(out.heights[rows, cols], want, rtol=0, atol=1e-6)
    known = ~np.isnan(first.heights)
    np.testing.assert_allclose(out.heights[known], first.heights[known] + 0.87, atol=1e-9)
    (note,) = terrain_notes(out)
    assert "121 NODATA post(s) take the heights of [terrain] fallback" in note
    assert str(tmp_path / "second.tif") in note


def test_posts_the_fallback_lacks_are_filled_by_the_rule_or_stay_unknown(tmp_path):
    dem, tif = _holey(tmp_path)
    small = Dem(np.full((3, 3), 999.0), lat0=float(dem.post_lat_lon(95, 0)[0]),
                lon0=float(dem.post_lat_lon(0, 95)[1]), dlat=ARCSEC, dlon=ARCSEC)
    write_geotiff(small, tmp_path / "small.tif", vertical_epsg=5773)  # covers 3 x 3 posts
    part = load_dem(tif, DemRules(fallback=tmp_path / "small.tif"))
    assert part.void_count == 121 - 9 and np.all(part.heights[95:98, 95:98] == 999.0)
    both = load_dem(tif, DemRules(fallback=tmp_path / "small.tif", fill=True))
    assert both.void_count == 0 and len(terrain_notes(both)) == 2
    assert np.all(both.heights[98:106, 95:106] == 999.0 + 10.0)  # 999 is on the rim now


@pytest.mark.parametrize(("terrain", "field", "message"), [
    ({"nodata": "guess"}, "terrain.nodata", "must be one of refuse, fill, got 'guess'"),
    ({"fill_margin_m": 5}, "terrain.fill_margin_m", 'only with nodata = "fill"'),
    ({"nodata": "fill", "fill_margin_m": -1}, "terrain.fill_margin_m", "must be >= 0"),
    ({"fallback": 3}, "terrain.fallback", "must be a string"),
])
def test_bad_nodata_keys_are_refused_naming_the_key(tmp_path, terrain, field, message):
    route = {"start": {"lat": 46.05, "lon": 7.01}, "goal": {"lat": 46.06, "lon": 7.02}}
    with pytest.raises(InputError, match=message) as caught:
        _request(tmp_path, route, dem="x.tif", **terrain)
    assert caught.value.field == field


def test_a_missing_fallback_file_is_refused_naming_it(tmp_path):
    _, tif = _holey(tmp_path)
    with pytest.raises(InputError, match="fallback DEM file or folder not found") as caught:
        load_dem(tif, DemRules(fallback=tmp_path / "none.tif"))
    assert caught.value.field == "terrain.fallback"
