"""The DEM resampled onto the route-aligned grid."""

import numpy as np
import pytest
from route_samples import ridge_dem

from gcs_planner.geo import RouteFrame, route_to_geodetic
from gcs_planner.planning.corridor import WALL_ABOVE_M, build_corridor
from gcs_planner.planning.problem import ColumnProfiles
from gcs_planner.terrain.dem import Dem


def test_grid_posts_carry_the_dem_heights_at_their_lat_lon():
    dem = ridge_dem()
    frame = RouteFrame.from_endpoints(10.0, 20.035, 10.01, 20.065)
    c = build_corridor(dem, frame, width_m=800.0)
    g = c.grid
    xs = g.x0 + g.dx * np.arange(g.shape[1])
    ys = g.y0 + g.dy * np.arange(g.shape[0])
    gx, gy = np.meshgrid(xs, ys)
    lat, lon, _ = route_to_geodetic(gx, gy, 0.0, frame)
    np.testing.assert_allclose(g.z, dem.height(lat, lon), atol=1e-9)
    assert not c.unknown.any()


def test_default_spacing_is_half_the_dem_spacing_and_spans_the_route():
    dem = ridge_dem()
    frame = RouteFrame.from_endpoints(10.0, 20.035, 10.0, 20.065)
    c = build_corridor(dem, frame, width_m=600.0)
    assert c.spacing_m == pytest.approx(0.5 * dem.min_spacing_m)
    assert c.grid.x0 < 0 and c.grid.x1 > frame.length_m
    assert c.grid.y0 == pytest.approx(-300.0) and c.grid.y1 == pytest.approx(300.0)


def test_resampled_ground_stays_within_a_few_metres_of_the_dem():
    dem = ridge_dem()
    frame = RouteFrame.from_endpoints(10.0, 20.035, 10.01, 20.065)
    c = build_corridor(dem, frame, width_m=800.0)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(0, frame.length_m, 5000), rng.uniform(-400, 400, 5000)
    lat, lon, _ = route_to_geodetic(x, y, 0.0, frame)
    assert np.abs(c.grid.ground(x, y) - dem.height(lat, lon)).max() < 5.0


def test_voids_become_walls_and_are_flagged_unknown():
    dem = ridge_dem(voids=((slice(55, 62), slice(55, 62)),))  # around 10.004 N 20.048 E
    frame = RouteFrame.from_endpoints(10.0, 20.035, 10.0, 20.065)
    c = build_corridor(dem, frame, width_m=1500.0)
    walled = c.grid.z >= c.known_max_m + WALL_ABOVE_M
    assert walled.any()
    assert np.all(c.unknown[walled])
    assert c.unknown.sum() > walled.sum()  # neighbours of voids are not trusted either


def test_corridor_with_no_ground_data_is_rejected():
    frame = RouteFrame.from_endpoints(30.0, 30.0, 30.0, 30.03)
    with pytest.raises(ValueError, match="no ground data"):
        build_corridor(ridge_dem(), frame, width_m=500.0)


def _column_points(corridor, xs, count, rng):
    g = corridor.grid
    y = rng.uniform(g.y0, g.y1, (xs.size, count))
    x = np.repeat(xs[:, None], count, axis=1)
    lat, lon, _ = route_to_geodetic(x, y, 0.0, corridor.frame)
    return y, lat, lon


@pytest.mark.parametrize("goal", [(10.01, 20.065), (10.0, 20.065), (10.03, 20.04)])
def test_upper_columns_are_never_below_the_dem_on_their_lines(goal):
    # brute force: 4000 random points on each of 40 columns across a 400 m ridge
    dem = ridge_dem()
    frame = RouteFrame.from_endpoints(10.0, 20.035, *goal)
    c = build_corridor(dem, frame, width_m=800.0)
    xs = np.linspace(0.0, frame.length_m, 40)
    profiles = ColumnProfiles(c.grid, xs, c.upper_columns)
    y, lat, lon = _column_points(c, xs, 4000, np.random.default_rng(0))
    excess = profiles.ground(y) - dem.height(lat, lon)
    assert excess.min() >= -1e-5  # micrometres: a column is a straight chord in lat/lon
    # and not wildly above: within a few metres on this 400 m ridge
    assert np.median(excess) < 1.0 and excess.max() < 0.2 * 400.0


def test_upper_columns_equal_the_dem_on_a_plane():
    lat = 10.0 + 0.0005 * np.arange(60)
    lon = 20.0 + 0.0005 * np.arange(160)
    plane = 300.0 + 2000.0 * (lat[::-1, None] - 10.0) + 1000.0 * (lon[None, :] - 20.0)
    dem = Dem(plane, lat0=float(lat[-1]), lon0=20.0, dlat=0.0005, dlon=0.0005)
    frame = RouteFrame.from_endpoints(10.01, 20.02, 10.02, 20.06)
    c = build_corridor(dem, frame, width_m=600.0)
    xs = np.linspace(0.0, frame.length_m, 10)
    g = c.grid
    ys = g.y0 + g.dy * np.arange(g.shape[0])
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    la, lo, _ = route_to_geodetic(gx, gy, 0.0, frame)
    np.testing.assert_allclose(c.upper_columns(xs), dem.height(la, lo), atol=1e-4)


def test_upper_columns_wall_posts_next_to_a_void():
    dem = ridge_dem(voids=((slice(58, 62), slice(58, 62)),))
    frame = RouteFrame.from_endpoints(10.0, 20.035, 10.0, 20.065)
    c = build_corridor(dem, frame, width_m=800.0)
    xs = np.linspace(0.0, frame.length_m, 200)
    columns = c.upper_columns(xs)
    assert (columns == c.wall_m).any()
    known = columns < c.wall_m
    assert known.sum() > 0.9 * columns.size
