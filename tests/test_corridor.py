"""The DEM resampled onto the route-aligned grid."""

import numpy as np
import pytest
from route_samples import ridge_dem

from gcs_planner.geo import RouteFrame, route_to_geodetic
from gcs_planner.planning.corridor import WALL_ABOVE_M, build_corridor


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
