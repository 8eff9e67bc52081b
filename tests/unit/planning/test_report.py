"""The planner's geometry of its path: turns, climbs and the exact clearance of each leg."""

import numpy as np
import pytest
from route_samples import ridge_dem

from gcs_planner.geo import RouteFrame, geodetic_to_route
from gcs_planner.planning.report import climb_angles_deg, segment_geometry, turn_angles_deg

DEM = ridge_dem()


def path(alts, lons=(20.035, 20.05, 20.065), lats=(10.0, 10.0, 10.0)):
    """(route_xyz, geodetic) of a path along a parallel over the ridge."""
    geodetic = np.column_stack([lats, lons, alts]).astype(float)
    frame = RouteFrame.from_endpoints(lats[0], lons[0], lats[-1], lons[-1])
    route = np.column_stack(geodetic_to_route(geodetic[:, 0], geodetic[:, 1], geodetic[:, 2],
                                              frame))
    return route, geodetic


def test_turn_angles_of_a_right_angle_and_a_straight_line():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 2.0]])
    np.testing.assert_allclose(turn_angles_deg(xy), [0.0, 90.0, 0.0, 0.0])


def test_climb_angles_of_level_diagonal_and_vertical_legs():
    np.testing.assert_allclose(climb_angles_deg(np.array([0.0, -1.0, 5.0]),
                                                np.array([1.0, 1.0, 0.0])), [0.0, 45.0, 90.0])


def test_high_path_has_level_legs_and_its_exact_clearance():
    route, geodetic = path([700.0, 700.0, 700.0])
    turns, climbs, clear = segment_geometry(route, geodetic, DEM)
    assert turns.shape == climbs.shape == (2,) and clear.n_legs == 2
    top = DEM.height(10.0, 20.05)
    assert clear.min_clearance_m[0] == pytest.approx(700.0 - top, abs=1e-6)  # exact
    assert climbs[0] == 0.0
    assert turns[0] < 0.01  # a parallel of latitude bends slightly in ENU
    assert clear.length_m[0] == pytest.approx(clear.horizontal_m[0])
    assert not clear.terminal.any() and not clear.unknown.any()


def test_climb_is_on_the_route_frame_and_turn_is_the_larger_at_either_end():
    route, geodetic = path([700.0, 2900.0, 700.0], lats=(10.0, 10.0, 10.01))
    turns, climbs, _ = segment_geometry(route, geodetic, DEM)
    step = np.diff(route, axis=0)
    np.testing.assert_allclose(climbs, np.degrees(np.arctan2(np.abs(step[:, 2]),
                                                             np.hypot(step[:, 0], step[:, 1]))))
    node = turn_angles_deg(route[:, :2])
    np.testing.assert_allclose(turns, [max(node[0], node[1]), max(node[1], node[2])])
    assert turns[0] == turns[1] > 10.0
