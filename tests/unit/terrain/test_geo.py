"""The route frame: round trips, axes and known geometry."""

import math

import numpy as np
import pymap3d
import pytest

from gcs_planner.geo import RouteFrame, geodetic_to_route, route_to_geodetic

FRAME = RouteFrame.from_endpoints(44.20, -71.60, 44.23, -71.55)


def test_goal_lies_on_the_x_axis_at_the_route_length():
    x, y, z = geodetic_to_route(FRAME.lat1, FRAME.lon1, 812.5, FRAME)
    assert x == pytest.approx(FRAME.length_m, abs=1e-6)
    assert y == pytest.approx(0.0, abs=1e-6)
    assert z == 812.5


def test_length_and_bearing_match_pymap3d_enu():
    e, n, _ = pymap3d.geodetic2enu(44.23, -71.55, 0.0, 44.20, -71.60, 0.0)
    assert FRAME.length_m == pytest.approx(math.hypot(e, n), rel=1e-12)
    assert FRAME.bearing_deg == pytest.approx(math.degrees(math.atan2(e, n)))


def test_one_millidegree_north_is_about_111_m_along_a_northbound_route():
    frame = RouteFrame.from_endpoints(0.0, 10.0, 0.001, 10.0)
    assert frame.bearing_deg == pytest.approx(0.0, abs=1e-9)
    assert frame.length_m == pytest.approx(110.574, abs=0.01)  # WGS84 meridian at the equator


def test_y_is_positive_to_the_left_of_the_route():
    east = RouteFrame.from_endpoints(46.1, -29.95, 46.1, -29.90)  # eastbound
    _, y_north, _ = geodetic_to_route(46.101, -29.92, 0.0, east)
    _, y_south, _ = geodetic_to_route(46.099, -29.92, 0.0, east)
    assert y_north > 0 > y_south


def test_route_to_geodetic_inverts_geodetic_to_route_to_the_micrometre():
    rng = np.random.default_rng(3)
    lat = 44.2 + rng.uniform(-0.05, 0.05, 500)
    lon = -71.6 + rng.uniform(-0.07, 0.07, 500)
    alt = rng.uniform(0, 3000, 500)
    back = route_to_geodetic(*geodetic_to_route(lat, lon, alt, FRAME), FRAME)
    np.testing.assert_allclose(back[0], lat, atol=1e-10)
    np.testing.assert_allclose(back[1], lon, atol=1e-10)
    np.testing.assert_array_equal(back[2], alt)


def test_geodetic_to_route_inverts_route_to_geodetic():
    x, y = np.meshgrid(np.linspace(-500, 9000, 7), np.linspace(-1500, 1500, 5))
    back = geodetic_to_route(*route_to_geodetic(x, y, 100.0, FRAME), FRAME)
    np.testing.assert_allclose(back[0], x, atol=1e-5)
    np.testing.assert_allclose(back[1], y, atol=1e-5)


def test_conversions_broadcast_and_do_not_touch_inputs():
    x = np.array([0.0, 1000.0])
    x.setflags(write=False)
    lat, lon, alt = route_to_geodetic(x, 0.0, 50.0, FRAME)
    assert lat.shape == lon.shape == alt.shape == (2,)
    assert lat[0] == pytest.approx(FRAME.lat0) and lon[0] == pytest.approx(FRAME.lon0)


def test_coincident_endpoints_are_rejected():
    with pytest.raises(ValueError, match="at least 1 mm apart"):
        RouteFrame.from_endpoints(44.2, -71.6, 44.2, -71.6)


def test_latitude_outside_range_is_rejected():
    with pytest.raises(ValueError, match="-90..90"):
        RouteFrame.from_endpoints(91.0, 0.0, 44.2, -71.6)
