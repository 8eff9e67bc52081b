"""Per-segment report on the DEM and the verdict that names the first broken limit."""

import numpy as np
import pytest
from route_samples import ridge_dem

from gcs_planner.geo import RouteFrame, geodetic_to_route
from gcs_planner.planning.limits import Limits
from gcs_planner.planning.report import leg_reports, segment_reports, turn_angles_deg, verdict
from gcs_planner.terrain.clearance import leg_clearance

DEM = ridge_dem()
LIMITS = Limits(clearance_m=30.0, max_turn_deg=60.0, max_climb_deg=45.0)


def _path(alts, lons=(20.035, 20.05, 20.065), lats=(10.0, 10.0, 10.0)):
    geodetic = np.column_stack([lats, lons, alts]).astype(float)
    frame = RouteFrame.from_endpoints(lats[0], lons[0], lats[-1], lons[-1])
    route = np.column_stack(geodetic_to_route(geodetic[:, 0], geodetic[:, 1], geodetic[:, 2],
                                              frame))
    return route, geodetic


def test_turn_angles_of_a_right_angle_and_a_straight_line():
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 2.0]])
    np.testing.assert_allclose(turn_angles_deg(xy), [0.0, 90.0, 0.0, 0.0])


def test_high_path_is_ok_and_reports_lengths_climb_and_clearance():
    route, geodetic = _path([700.0, 700.0, 700.0])
    segments, clear = segment_reports(route, geodetic, DEM)
    assert len(segments) == 2
    assert verdict(segments, LIMITS) == (True, "ok")
    top = DEM.height(10.0, 20.05)
    assert segments[0].min_clearance_m == pytest.approx(700.0 - top, abs=1e-6)  # exact
    assert segments[0].climb_deg == 0.0
    assert segments[0].turn_deg < 0.01  # a parallel of latitude bends slightly in ENU
    assert segments[0].length_m == pytest.approx(segments[0].horizontal_m)
    assert segments[0].max_agl_m > segments[0].min_clearance_m
    assert all(s.kind == "route" and not s.terminal for s in segments)
    assert (segments[0].from_seq, segments[0].to_seq) == (0, 1)


def test_path_through_the_ridge_is_infeasible_and_says_where():
    route, geodetic = _path([200.0, 300.0, 200.0])
    segments, _ = segment_reports(route, geodetic, DEM)
    ok, reason = verdict(segments, LIMITS)
    assert not ok
    assert "clearance" in reason and "below the required 30 m" in reason
    assert "leg 0 (seq 0->1)" in reason


def test_steep_climb_and_ceilings_are_reported():
    route, geodetic = _path([700.0, 2900.0, 700.0])
    segments, _ = segment_reports(route, geodetic, DEM)
    ok, reason = verdict(segments, Limits(30.0, 60.0, 45.0))
    assert not ok and "climb angle" in reason
    ok, reason = verdict(segments, Limits(30.0, 60.0, 89.0, ceiling_amsl_m=2000.0))
    assert not ok and "above the ceiling 2000 m" in reason
    ok, reason = verdict(segments, Limits(30.0, 60.0, 89.0, ceiling_agl_m=1000.0))
    assert not ok and "height above ground" in reason


def test_leg_over_a_void_is_never_ok():
    dem = ridge_dem(voids=((slice(58, 62), slice(58, 62)),))
    route, geodetic = _path([900.0, 900.0, 900.0])
    segments, _ = segment_reports(route, geodetic, dem)
    ok, reason = verdict(segments, LIMITS)
    assert not ok and "void" in reason


def test_dem_vertical_error_is_added_to_the_required_clearance():
    route, geodetic = _path([700.0, 700.0, 700.0])
    segments, _ = segment_reports(route, geodetic, DEM)
    low = min(s.min_clearance_m for s in segments)
    assert verdict(segments, Limits(low - 1.0, 60.0, 45.0))[0]
    ok, reason = verdict(segments, Limits(low - 1.0, 60.0, 45.0, vertical_error_m=2.0))
    assert not ok and "m DEM error" in reason
    assert Limits(30.0, 60.0, 45.0, vertical_error_m=16.0).required_m == 46.0


def test_terminal_legs_need_only_stay_above_ground_but_obey_the_ceilings():
    ground = float(DEM.height(10.0, 20.035))
    geodetic = np.array([(10.0, 20.035, ground + 5.0), (10.0, 20.035, ground + 700.0),
                         (10.0, 20.065, ground + 700.0)])
    clear = leg_clearance(geodetic, DEM)
    seqs, alts = [(0, 1), (1, 2)], np.column_stack([geodetic[:-1, 2], geodetic[1:, 2]])
    legs = leg_reports(clear, seqs, alts, np.array([False, True]), np.zeros(2), np.zeros(2))
    assert [s.kind for s in legs] == ["takeoff", "route"]
    assert verdict(legs, LIMITS) == (True, "ok")
    ok, reason = verdict(legs, Limits(30.0, 60.0, 45.0, ceiling_agl_m=600.0))
    assert not ok and "height above ground" in reason
    geodetic[0, 2] = ground - 0.5
    alts = np.column_stack([geodetic[:-1, 2], geodetic[1:, 2]])
    legs = leg_reports(leg_clearance(geodetic, DEM), seqs, alts, np.array([False, True]),
                       np.zeros(2), np.zeros(2))
    ok, reason = verdict(legs, LIMITS)
    assert not ok and "takeoff leg is 0.50 m below ground" in reason
