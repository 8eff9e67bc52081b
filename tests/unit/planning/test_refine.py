"""The vectorized compass search that polishes the optimizer's best path."""

import numpy as np
import pytest

from gcs_planner.planning.problem import BoxProblem
from gcs_planner.planning.refine import compass_search


def _sphere(center):
    return BoxProblem(lambda X: ((X - center) ** 2).sum(axis=-1), np.full(3, -10.0),
                      np.full(3, 10.0))


def test_compass_search_finds_the_minimum_of_a_shifted_sphere():
    center = np.array([1.25, -3.5, 7.0])
    found = compass_search(_sphere(center), np.zeros(3), np.ones(3), min_step=1e-6)
    np.testing.assert_allclose(found.x, center, atol=1e-5)
    assert found.cost == pytest.approx(0.0, abs=1e-9)


def test_compass_search_is_never_worse_than_its_start_and_stays_in_bounds():
    problem = _sphere(np.array([20.0, 0.0, 0.0]))  # minimum outside the box
    x0 = np.array([5.0, 1.0, -1.0])
    found = compass_search(problem, x0, np.full(3, 2.0), min_step=1e-3)
    assert found.cost <= problem.cost(x0[None])[0]
    assert found.x[0] == pytest.approx(10.0)
    assert np.all(found.x <= problem.upper)


def test_compass_search_counts_its_evaluations():
    found = compass_search(_sphere(np.zeros(3)), np.ones(3), np.ones(3), min_step=0.1,
                           max_iter=5)
    assert found.n_iter == 5
    assert found.n_evals == 1 + 5 * (2 * 3 + 1)
