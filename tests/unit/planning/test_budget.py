"""Estimates said before long work: warn past a few minutes, refuse past two hours."""

import pytest

from gcs_planner.errors import InputError
from gcs_planner.planning.budget import (
    HARD_S,
    SOFT_S,
    bench_estimate,
    check_budget,
    duration_text,
    plan_estimate,
)


def test_estimates_grow_with_every_factor_of_the_work():
    base = plan_estimate(50, 400, 25).seconds
    assert plan_estimate(100, 400, 25).seconds > base
    assert plan_estimate(50, 800, 25).seconds > base
    assert plan_estimate(50, 400, 50).seconds > base
    # doubling the work doubles the part above the fixed cost
    fixed = plan_estimate(50, 400, 25).seconds - (plan_estimate(50, 800, 25).seconds - base)
    assert plan_estimate(50, 1600, 25).seconds - fixed == pytest.approx(4 * (base - fixed))


def test_the_default_plan_and_benchmark_start_without_a_word():
    assert check_budget(plan_estimate(50, 400, 41), fields="f") is None
    assert check_budget(bench_estimate(30, 3, 3000, 50, 11), fields="f") is None


def test_long_work_is_announced_and_too_long_work_refused():
    warning = check_budget(bench_estimate(30, 3, 100_000, 50, 11), fields="f")
    assert warning is not None and "should take about" in warning and "Ctrl-C" in warning
    with pytest.raises(InputError, match=r"field 'f': planning .* more than the 2 h 00 min"):
        check_budget(plan_estimate(500, 100_000, 201), fields="f")
    assert SOFT_S < HARD_S


@pytest.mark.parametrize("seconds, text", [(45, "45 s"), (600, "10 min"),
                                           (12_000, "3 h 20 min")])
def test_durations_read_like_a_person_says_them(seconds, text):
    assert duration_text(seconds) == text
