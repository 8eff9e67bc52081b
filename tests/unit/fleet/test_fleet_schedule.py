"""Departure holds: crossings at the same time are held apart, crossings at different times
are left alone, what no hold separates is refused; each claim is checked independently by
dense sampling of the shifted flights over the whole timing margin."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gcs_planner.fleet.request import Separation
from gcs_planner.fleet.schedule import schedule_fleet
from gcs_planner.fleet.timing import FlightProfile, LocalFrame
from gcs_planner.planning.separation import Trajectory, trajectory_from_path

FRAME = LocalFrame(46.08, -29.92, 1500.0)
SEP = Separation(horizontal_m=100, vertical_m=30, time_margin_s=10, time_margin_pct=0,
                 max_delay_s=300, delay_step_s=1)


def _profile(name: str, path, speed=10.0, ends_airborne=False) -> FlightProfile:
    """A flight up ``path`` (ENU metres): takeoff from the ground at 2.5 m/s, legs at ``speed``."""
    air = trajectory_from_path(np.asarray(path, float), speed, 0.0, 2.5, 1.5)
    return FlightProfile(name, air, ends_airborne, speed, 2.5)


def _cross(name: str, start, end, alt=100.0, speed=10.0) -> FlightProfile:
    (x0, y0), (x1, y1) = start, end
    return _profile(name, [(x0, y0, 0), (x0, y0, alt), (x1, y1, alt), (x1, y1, 0)], speed)


def _sampled_conflict(a: FlightProfile, b: FlightProfile, delay_a: float, delay_b: float,
                      sep: Separation, shift_step=0.25, dt=0.05) -> bool:
    """Brute force: every relative timing error within both margins, every 50 ms of flight."""
    reach = sep.margin_s(a.duration_s) + sep.margin_s(b.duration_s)
    shifts = np.arange(-reach, reach + 1e-9, shift_step)
    t = np.arange(min(a.air.t[0] + delay_a, b.air.t[0] + delay_b) - 50,
                  max(a.air.t[-1] + delay_a, b.air.t[-1] + delay_b) + 50, dt)
    ta = t - delay_a
    in_a = (ta >= a.air.t[0]) & (ta <= a.air.t[-1])
    pa = a.air.at(np.clip(ta, a.air.t[0], a.air.t[-1]))
    for s in shifts:
        tb = t - delay_b - s
        both = in_a & (tb >= b.air.t[0]) & (tb <= b.air.t[-1])
        pb = b.air.at(np.clip(tb, b.air.t[0], b.air.t[-1]))
        rel = pb - pa
        close = (np.hypot(rel[:, 0], rel[:, 1]) < sep.horizontal_m) & (
            np.abs(rel[:, 2]) < sep.vertical_m)
        if np.any(close & both):
            return True
    return False


def test_a_crossing_at_the_same_time_is_held_apart_for_every_timing_error():
    a = _cross("a", (-2000, 0), (2000, 0))
    b = _cross("b", (0, -2000), (0, 2000))
    assert _sampled_conflict(a, b, 0, 0, SEP)  # as planned they meet
    schedule = schedule_fleet([a, b], SEP, FRAME)
    assert schedule.feasible, schedule.reason
    assert schedule.delays_s[0] == 0 and schedule.delays_s[1] > 0
    assert not _sampled_conflict(a, b, *schedule.delays_s, SEP)
    # the hold is the least: one step less breaks the minima for some timing error
    assert _sampled_conflict(a, b, 0, schedule.delays_s[1] - SEP.delay_step_s, SEP)
    pair, = schedule.pairs
    assert pair.separated(SEP) and pair.horizontal_m >= SEP.horizontal_m


def test_routes_crossing_at_different_times_are_accepted_unchanged():
    a = _cross("a", (-500, 0), (3500, 0))  # at the crossing after ~50 s
    b = _cross("b", (0, -3500), (0, 500))  # after ~390 s
    schedule = schedule_fleet([a, b], SEP, FRAME)
    assert schedule.feasible and schedule.delays_s == (0.0, 0.0)
    pair, = schedule.pairs
    assert pair.horizontal_m > 1000  # never near at the same time, though the paths cross
    assert not _sampled_conflict(a, b, 0, 0, SEP)


def test_vertically_layered_crossings_need_no_hold_and_report_the_layer():
    a = _cross("a", (-2000, 0), (2000, 0), alt=100)  # over (0, 0) at 40 + 200 s
    b = _cross("b", (0, -1800), (0, 2000), alt=150)  # at 60 + 180 s
    schedule = schedule_fleet([a, b], SEP, FRAME)
    assert schedule.delays_s == (0.0, 0.0)
    pair, = schedule.pairs
    assert pair.horizontal_m < 1.0  # right over each other ...
    assert pair.vertical_within_m == pytest.approx(50.0, abs=1e-6)  # ... 50 m apart
    assert pair.separated(SEP)


def test_the_timing_margin_decides_a_near_miss_in_time():
    a = _cross("a", (-2000, 0), (2000, 0))
    b = _cross("b", (0, -2150), (0, 2000))  # at the crossing 15 s after a
    tight = dataclasses.replace(SEP, time_margin_s=0)
    assert schedule_fleet([a, b], tight, FRAME).delays_s == (0.0, 0.0)
    held = schedule_fleet([a, b], dataclasses.replace(SEP, time_margin_s=10), FRAME)
    assert held.delays_s[1] > 0
    assert not _sampled_conflict(a, b, *held.delays_s, dataclasses.replace(SEP,
                                                                          time_margin_s=10))


def test_the_margin_grows_with_the_flight_time():
    a = _cross("a", (-2000, 0), (2000, 0))
    b = _cross("b", (0, -2300), (0, 2000))  # at the crossing 30 s after a
    share = dataclasses.replace(SEP, time_margin_s=0, time_margin_pct=5)  # ~22 s each
    assert share.margin_s(a.duration_s) > 20
    held = schedule_fleet([a, b], share, FRAME)
    assert held.delays_s[1] > 0
    assert not _sampled_conflict(a, b, *held.delays_s, share)


def test_three_vehicles_over_one_point_are_all_held_apart():
    vehicles = [_cross("a", (-2000, 0), (2000, 0)), _cross("b", (0, -2000), (0, 2000)),
                _cross("c", (-1414, -1414), (1414, 1414))]
    schedule = schedule_fleet(vehicles, SEP, FRAME)
    assert schedule.feasible
    assert len(set(schedule.delays_s)) == 3
    for i in range(3):
        for j in range(i + 1, 3):
            assert not _sampled_conflict(vehicles[i], vehicles[j], schedule.delays_s[i],
                                         schedule.delays_s[j], SEP)


def test_a_vehicle_loitering_across_anothers_path_is_refused_naming_pair_and_place():
    loiter = FlightProfile("loiterer", trajectory_from_path(
        np.array([(0, 0, 0), (0, 0, 100.0)]), 10.0, 0.0, 2.5, 1.5), True, 10.0, 2.5)
    crossing = _cross("crosser", (-2000, 0), (2000, 0))
    schedule = schedule_fleet([loiter, crossing], SEP, FRAME)
    assert not schedule.feasible
    assert "crosser cannot be separated from loiterer" in schedule.reason
    assert "300 s" in schedule.reason and "46.08" in schedule.reason


def test_a_hold_longer_than_allowed_is_refused():
    a = _cross("a", (-2000, 0), (2000, 0))
    b = _cross("b", (0, -2000), (0, 2000))
    schedule = schedule_fleet([a, b], dataclasses.replace(SEP, max_delay_s=5), FRAME)
    assert not schedule.feasible
    assert schedule.reason.startswith("b cannot be separated from a by a departure hold of "
                                      "up to 5 s")


def test_vehicles_standing_on_the_ground_are_not_traffic():
    # b's pad is under a's route; a passes 100 m over it while b waits, then b goes
    a = _cross("a", (-2000, 0), (2000, 0))
    b = _profile("b", [(0, 0, 0), (0, 0, 100), (0, 3000, 100), (0, 3000, 0)])
    schedule = schedule_fleet([a, b], SEP, FRAME)
    assert schedule.feasible
    assert not _sampled_conflict(a, b, *schedule.delays_s, SEP)


def test_pair_report_minimum_matches_dense_sampling():
    a = _cross("a", (-2000, 300), (2000, -200))
    b = _cross("b", (100, -2000), (-150, 2000), speed=12)
    schedule = schedule_fleet([a, b], SEP, FRAME)
    pair, = schedule.pairs
    t = np.arange(0, 2000, 0.01)
    da, db = schedule.delays_s
    both = ((t - da >= a.air.t[0]) & (t - da <= a.air.t[-1]) & (t - db >= b.air.t[0])
            & (t - db <= b.air.t[-1]))
    rel = b.air.at(np.clip(t - db, 0, b.air.t[-1])) - a.air.at(np.clip(t - da, 0,
                                                                        a.air.t[-1]))
    sampled = np.hypot(rel[both, 0], rel[both, 1]).min()
    assert pair.horizontal_m <= sampled + 1e-9
    assert pair.horizontal_m == pytest.approx(sampled, abs=0.2)


def test_profile_of_a_trajectory_keeps_its_speeds():
    air = Trajectory(np.array([0.0, 10.0]), np.array([(0, 0, 0), (100, 0, 25.0)]))
    assert FlightProfile("x", air, False, 10.0, 2.5).duration_s == 10.0
