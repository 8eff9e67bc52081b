"""The sine map and the Kbest schedules of GSA (linear) and CGSA (eq. 26)."""

import math

import numpy as np
import pytest

from gcs_planner.planning.chaos import kbest_schedule, sine_map


def test_sine_map_follows_eq_25_from_x0():
    x = sine_map(0.7, 1.0, 3)
    assert x[0] == pytest.approx(math.sin(0.7 * math.pi))
    assert x[1] == pytest.approx(math.sin(math.pi * x[0]))
    assert x[2] == pytest.approx(math.sin(math.pi * x[1]))


def test_sine_map_with_r_1_stays_in_unit_interval_and_wanders():
    x = sine_map(0.7, 1.0, 3000)
    assert x.min() >= 0.0 and x.max() <= 1.0
    assert 0.4 < np.abs(x).mean() < 0.5  # ALGORITHMS.md 2.2: mean |x| = 0.465


def test_gsa_schedule_runs_linearly_from_50_down_to_1():
    k = kbest_schedule(50, 3000)
    assert k[0] == 50 and k[-1] == 1
    assert np.all(np.diff(k) <= 0)
    assert k[1499] == round(1 + 0.5 * 49)  # half way: 1 + (T - t)/T * 49 = 25.5 -> 26


def test_cgsa_schedule_equals_gsa_when_the_chaos_is_one():
    np.testing.assert_array_equal(kbest_schedule(50, 3000, np.ones(3000)), kbest_schedule(50, 3000))
    np.testing.assert_array_equal(kbest_schedule(50, 300, -np.ones(300)), kbest_schedule(50, 300))


def test_cgsa_schedule_is_chaotic_within_1_and_n():
    k = kbest_schedule(50, 3000, sine_map(0.7, 1.0, 3000))
    assert k.min() == 1 and k.max() <= 50
    assert 11 < k.mean() < 14  # ALGORITHMS.md 2.2: mean K is 12.4 for CGSA against 25.5
    assert np.any(np.diff(k) > 0)


def test_schedule_is_clamped_when_the_chaos_exceeds_one():
    k = kbest_schedule(50, 100, np.full(100, 1.5))
    assert k.max() == 50


def test_schedule_for_100_agents_ends_at_2():
    assert kbest_schedule(100, 1000)[-1] == 2
