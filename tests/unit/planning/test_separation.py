"""Exact pairwise separation: closed-form answers, dense sampling, layering, flyable timing."""

import math

import numpy as np
import pytest

from gcs_planner.planning.separation import (
    Trajectory,
    closest_approach,
    first_conflict,
    separation_ok,
    trajectory_from_path,
)


def _line(start, end, speed_m_s=10.0, start_s=0.0):
    return trajectory_from_path([start, end], speed_m_s, start_s=start_s)


def test_head_on_routes_meet_at_the_midpoint_with_the_offsets_as_minima():
    a = _line((-1000, 0, 100), (1000, 0, 100))
    b = _line((1000, 30, 140), (-1000, 30, 140))
    ap = closest_approach(a, b)
    assert ap.horizontal.distance_m == pytest.approx(30.0)
    assert ap.slant.distance_m == pytest.approx(50.0)
    assert ap.horizontal.time_s == pytest.approx(100.0)
    assert ap.slant.time_s == pytest.approx(100.0)
    np.testing.assert_allclose(ap.horizontal.position_a, [0, 0, 100], atol=1e-9)
    np.testing.assert_allclose(ap.horizontal.position_b, [0, 30, 140], atol=1e-9)
    assert (ap.start_s, ap.end_s) == (0.0, 200.0)


def test_crossing_routes_at_different_times_have_the_closed_form_minimum():
    # a(t) = (-1000 + 10t, 0), b(t) = (0, -1000 + 10(t - 50)): |d|^2 = 125000 + 200 (t - 125)^2
    a = _line((-1000, 0, 100), (1000, 0, 100))
    b = _line((0, -1000, 100), (0, 1000, 100), start_s=50.0)
    ap = closest_approach(a, b)
    assert ap.horizontal.distance_m == pytest.approx(250 * math.sqrt(2))
    assert ap.horizontal.time_s == pytest.approx(125.0)
    np.testing.assert_allclose(ap.horizontal.position_a, [250, 0, 100], atol=1e-9)
    np.testing.assert_allclose(ap.horizontal.position_b, [0, -250, 100], atol=1e-9)
    assert (ap.start_s, ap.end_s) == (50.0, 200.0)


def test_routes_crossing_the_same_point_at_different_times_are_accepted():
    a = _line((-1000, 0, 100), (1000, 0, 100))
    b = _line((0, -1000, 100), (0, 1000, 100), start_s=50.0)
    assert first_conflict(a, b, 300.0, 50.0) is None
    assert separation_ok(a, b, 300.0, 50.0)


def test_first_conflict_is_where_the_horizontal_minimum_is_first_broken():
    a = _line((-1000, 0, 100), (1000, 0, 100))
    b = _line((0, -1000, 100), (0, 1000, 100), start_s=50.0)
    c = first_conflict(a, b, 400.0, 50.0)
    assert c is not None
    assert c.time_s == pytest.approx(125.0 - math.sqrt(175.0))
    assert c.horizontal_m == pytest.approx(400.0)
    assert c.vertical_m == 0.0
    np.testing.assert_allclose(c.position_a, a.at(c.time_s), atol=1e-9)
    np.testing.assert_allclose(c.position_b, b.at(c.time_s), atol=1e-9)
    assert not separation_ok(a, b, 400.0, 50.0)


def test_vertical_layering_separates_routes_crossing_at_the_same_time():
    a = _line((-1000, 0, 100), (1000, 0, 100))
    b = _line((0, -1000, 160), (0, 1000, 160))
    assert closest_approach(a, b).horizontal.distance_m == pytest.approx(0.0, abs=1e-9)
    assert first_conflict(a, b, 500.0, 50.0) is None
    c = first_conflict(a, b, 500.0, 70.0)
    assert c is not None
    assert c.time_s == pytest.approx(100.0 - 50.0 / math.sqrt(2))
    assert c.vertical_m == pytest.approx(60.0)


def test_conflict_needs_both_too_close_at_the_same_instant():
    # b passes over a at t=100 while 200 m above, then descends to a's height (reached at
    # t=200) while far away: each distance reaches 0, never both small at once
    a = _line((-1000, 0, 100), (1000, 0, 100))
    b = trajectory_from_path([(0, -1000, 300), (0, 0, 300), (0, 1000, 100)], 10.0,
                             max_descent_m_s=5.0)
    assert closest_approach(a, b).horizontal.distance_m == pytest.approx(0.0, abs=1e-9)
    assert b.at(200.0)[2] - a.at(200.0)[2] == pytest.approx(0.0, abs=1e-9)
    assert separation_ok(a, b, 100.0, 50.0)
    # dz < 50 from t = 175, when they are 750 * sqrt(2) ~ 1061 m apart horizontally
    c = first_conflict(a, b, 1100.0, 50.0)
    assert c.time_s == pytest.approx(175.0)
    assert c.horizontal_m == pytest.approx(750 * math.sqrt(2))


def test_climb_and_descent_limits_lengthen_the_legs_that_need_it():
    path = [(0, 0, 0), (100, 0, 50), (200, 0, 0), (300, 0, 0)]
    assert trajectory_from_path(path, 10.0).t.tolist() == [0, 10, 20, 30]
    tr = trajectory_from_path(path, 10.0, start_s=5.0, max_climb_m_s=2.0, max_descent_m_s=4.0)
    assert tr.t.tolist() == [5.0, 30.0, 42.5, 52.5]
    # a limit looser than the horizontal timing changes nothing
    assert trajectory_from_path(path, 10.0, max_climb_m_s=10.0).t.tolist() == [0, 10, 20, 30]
    assert trajectory_from_path(path, [10.0, 5.0, 20.0]).t.tolist() == [0, 10, 30, 35]


def test_a_vertical_leg_is_timed_by_the_climb_rate_and_refused_without_one():
    path = [(0, 0, 0), (0, 0, 30)]
    assert trajectory_from_path(path, 10.0, max_climb_m_s=3.0).t.tolist() == [0, 10]
    with pytest.raises(ValueError, match="leg 0 .* has zero duration"):
        trajectory_from_path(path, 10.0)
    with pytest.raises(ValueError, match="speeds_m_s must be finite and > 0"):
        trajectory_from_path(path, 0.0, max_climb_m_s=3.0)
    with pytest.raises(ValueError, match="max_climb_m_s must be finite and > 0"):
        trajectory_from_path(path, 1.0, max_climb_m_s=-1.0)


def test_trajectory_refuses_bad_times_and_does_not_alias_its_input():
    with pytest.raises(ValueError, match="strictly increase, first fails at index 2"):
        Trajectory(np.array([0.0, 1.0, 1.0]), np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"positions \(n, 3\)"):
        Trajectory(np.array([0.0, 1.0]), np.zeros((2, 2)))
    t, p = np.array([0.0, 1.0]), np.zeros((2, 3))
    tr = Trajectory(t, p)
    p[1, 0] = 5.0
    assert tr.positions[1, 0] == 0.0
    assert not tr.positions.flags.writeable


def test_spans_that_do_not_overlap_have_no_approach_and_no_conflict():
    a = _line((0, 0, 100), (100, 0, 100))
    b = _line((0, 0, 100), (100, 0, 100), start_s=20.0)
    assert closest_approach(a, b) is None
    assert first_conflict(a, b, 1000.0, 1000.0) is None


def test_spans_touching_at_one_instant_are_judged_at_that_instant():
    a = _line((0, 0, 100), (100, 0, 100))  # ends at (100, 0, 100) at t = 10
    b = _line((100, 10, 100), (200, 0, 100), start_s=10.0)
    ap = closest_approach(a, b)
    assert (ap.start_s, ap.end_s) == (10.0, 10.0)
    assert ap.horizontal.distance_m == pytest.approx(10.0)
    assert first_conflict(a, b, 20.0, 50.0).time_s == 10.0
    assert first_conflict(a, b, 10.0, 50.0) is None


def test_invalid_minima_are_refused_by_name():
    a = _line((0, 0, 100), (100, 0, 100))
    with pytest.raises(ValueError, match="vertical_separation_m must be finite and >= 0"):
        first_conflict(a, a, 10.0, -1.0)


def _random_trajectory(rng):
    n = int(rng.integers(2, 6))
    enu = rng.uniform([-150, -150, 50], [150, 150, 150], size=(n, 3))
    speeds = rng.uniform(5.0, 20.0, size=n - 1)
    return trajectory_from_path(enu, speeds, start_s=float(rng.uniform(0, 10)),
                                max_climb_m_s=3.0, max_descent_m_s=4.0)


def _max_speed(tr):
    return float(np.max(np.linalg.norm(np.diff(tr.positions, axis=0), axis=1) / np.diff(tr.t)))


def _dense(a, b):
    lo, hi = max(a.t[0], b.t[0]), min(a.t[-1], b.t[-1])
    times = np.append(np.arange(lo, hi, 1e-3), hi)
    return times, b.at(times) - a.at(times)


@pytest.mark.parametrize("seed", range(12))
def test_exact_minimum_is_never_above_dense_sampling_and_within_its_reach(seed):
    rng = np.random.default_rng(seed)
    a, b = _random_trajectory(rng), _random_trajectory(rng)
    ap = closest_approach(a, b)
    if ap is None:
        pytest.skip("spans do not overlap for this seed")
    _, rel = _dense(a, b)
    reach = (_max_speed(a) + _max_speed(b)) * 0.5e-3  # Lipschitz bound over half a step
    for exact, sampled in ((ap.horizontal, np.hypot(rel[:, 0], rel[:, 1]).min()),
                           (ap.slant, np.linalg.norm(rel, axis=1).min())):
        assert exact.distance_m <= sampled * (1 + 1e-9) + 1e-12
        assert sampled - exact.distance_m <= reach + 1e-9
        assert ap.start_s <= exact.time_s <= ap.end_s
        np.testing.assert_allclose(exact.position_a, a.at(exact.time_s), atol=1e-9)
        np.testing.assert_allclose(exact.position_b, b.at(exact.time_s), atol=1e-9)


@pytest.mark.parametrize("seed", range(12))
def test_first_conflict_agrees_with_dense_sampling(seed):
    rng = np.random.default_rng(100 + seed)
    a, b = _random_trajectory(rng), _random_trajectory(rng)
    if closest_approach(a, b) is None:
        pytest.skip("spans do not overlap for this seed")
    times, rel = _dense(a, b)
    horizontal, vertical = np.hypot(rel[:, 0], rel[:, 1]), np.abs(rel[:, 2])
    for s, v in ((40.0, 20.0), (80.0, 30.0), (150.0, 60.0)):
        sampled = np.flatnonzero((horizontal < s) & (vertical < v))
        c = first_conflict(a, b, s, v)
        if sampled.size:
            assert c is not None
            assert c.time_s <= times[sampled[0]] + 1e-9
        if c is not None:
            assert c.horizontal_m <= s * (1 + 1e-9) and c.vertical_m <= v * (1 + 1e-9)
            assert not np.any((horizontal < s) & (vertical < v) & (times < c.time_s - 1e-6))
