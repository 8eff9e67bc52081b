"""The plane decomposition of section 2.1 and the fast ground lookups."""

import numpy as np
import pytest

from gcs_planner.planning.problem import BoxProblem, ColumnProfiles, PathProblem
from gcs_planner.terrain.synthetic import complex_environment


@pytest.fixture(scope="module")
def env():
    return complex_environment()


def test_decision_vector_interleaves_y_and_z_between_start_and_goal(env):
    problem = PathProblem(env.terrain, env.start, env.goal, n_planes=5)
    assert problem.dimension == 6
    nodes = problem.waypoints([11.0, 12.0, 21.0, 22.0, 31.0, 32.0])
    np.testing.assert_allclose(nodes, [[1, 5, 10], [51, 11, 12], [101, 21, 22],
                                       [151, 31, 32], [201, 190, 70]])


def test_bounds_repeat_y_and_z_bounds_per_interior_plane(env):
    problem = PathProblem(env.terrain, env.start, env.goal, n_planes=4,
                          y_bounds=(-5.0, 7.0), z_bounds=(1.0, 9.0))
    np.testing.assert_array_equal(problem.lower, [-5, 1, -5, 1])
    np.testing.assert_array_equal(problem.upper, [7, 9, 7, 9])


def test_column_profiles_equal_bilinear_ground(env):
    xs = np.array([1.0, 20.25, 133.3, 201.0])
    profiles = ColumnProfiles(env.terrain, xs)
    y = np.random.default_rng(0).uniform(0, 200, (50, 4))
    np.testing.assert_allclose(profiles.ground(y.T).T, env.terrain.ground(xs, y), atol=1e-9)


def test_column_profiles_clamp_to_the_grid_edges_like_the_grid(env):
    xs = np.array([1.0, 77.7])
    profiles = ColumnProfiles(env.terrain, xs)
    y = np.array([[-500.0, -0.5, 1e9], [-1.0, 250.0, 1e6]])  # (columns, queries)
    expected = env.terrain.ground(xs[:, None], y)
    np.testing.assert_allclose(profiles.ground(y), expected, atol=1e-9)
    assert profiles.ground(y[:, :, None]).shape == (2, 3, 1)


def test_too_few_planes_are_refused(env):
    with pytest.raises(ValueError, match="n_planes must be >= 3"):
        PathProblem(env.terrain, env.start, env.goal, n_planes=2)


def test_box_problem_refuses_inverted_bounds():
    with pytest.raises(ValueError, match="upper > lower"):
        BoxProblem(lambda X: X.sum(-1), np.ones(2), np.zeros(2))


def test_plane_z_bounds_narrow_z_per_interior_plane(env):
    lo = np.arange(9, dtype=float)
    hi = lo + 50.0
    p = PathProblem(env.terrain, env.start, env.goal, 11, env.y_bounds, env.z_bounds,
                    plane_z_bounds=(lo, hi))
    np.testing.assert_array_equal(p.lower[1::2], lo)
    np.testing.assert_array_equal(p.upper[1::2], hi)
    np.testing.assert_array_equal(p.lower[0::2], env.y_bounds[0])


def test_plane_z_bounds_of_the_wrong_length_are_refused(env):
    with pytest.raises(ValueError, match=r"plane_z_bounds must be two \(9,\) arrays"):
        PathProblem(env.terrain, env.start, env.goal, 11, env.y_bounds, env.z_bounds,
                    plane_z_bounds=(np.zeros(3), np.ones(3)))
