"""Seed paths for real terrain: terrain-following heights, lane search, the sampler."""

import numpy as np
from route_samples import ridge_dem, ridge_request

from gcs_planner.planning.engine import Draws
from gcs_planner.planning.route import route_problem
from gcs_planner.planning.seeding import (
    lane_search_y,
    seed_paths,
    seeded_sampler,
    terrain_following_z,
)


def _problem(**options):
    problem, _, _ = route_problem(ridge_request(**options))
    return problem


def test_seed_paths_clear_every_segment_sample_and_respect_the_climb_limit():
    problem = _problem()
    seeds = seed_paths(problem)
    breakdown = problem.evaluate(seeds)
    np.testing.assert_array_equal(breakdown.height, 0.0)
    np.testing.assert_array_equal(breakdown.climb, 0.0)
    assert np.all((seeds >= problem.lower) & (seeds <= problem.upper))


def test_terrain_following_only_raises_nodes_above_what_the_ground_needs():
    problem = _problem()
    y = np.zeros(problem.n_planes)
    z = terrain_following_z(problem, y)
    ground = problem.terrain.ground(problem.plane_x, y)
    assert np.all(z[1:-1] >= ground[1:-1] + problem.config.clearance_m)
    assert z[0] == problem.start[2] and z[-1] == problem.goal[2]


def test_terrain_following_heights_are_vectorized_over_tracks():
    problem = _problem()
    tracks = np.stack([np.zeros(problem.n_planes), np.full(problem.n_planes, 100.0)])
    tracks[1, [0, -1]] = 0.0
    both = terrain_following_z(problem, tracks)
    np.testing.assert_array_equal(both[1], terrain_following_z(problem, tracks[1]))


def test_lane_search_goes_around_a_peak_instead_of_over_it():
    dem = ridge_dem(height_m=0.0)
    lat = 10.05 - np.arange(121) / 1200.0
    lon = 20.0 + np.arange(121) / 1200.0
    glon, glat = np.meshgrid(lon, lat)
    peak = 1500.0 * np.exp(-(((glon - 20.05) / 0.004) ** 2 + ((glat - 10.0) / 0.004) ** 2))
    dem = type(dem)(dem.heights + peak, dem.lat0, dem.lon0, dem.dlat, dem.dlon)
    problem = _problem(dem=dem, ceiling_amsl_m=900.0)
    y = lane_search_y(problem)
    middle = np.abs(problem.plane_x - 0.5 * problem.plane_x[-1]).argmin()
    assert abs(y[middle]) > 300.0  # the peak's 900 m contour is ~ 430 m wide
    assert y[0] == 0.0 and y[-1] == 0.0


def test_seeded_sampler_keeps_the_seeds_first_and_stays_in_the_box():
    problem = _problem()
    seeds = seed_paths(problem)
    sampler = seeded_sampler(seeds, 0.05 * (problem.upper - problem.lower))
    X = sampler(Draws([np.random.default_rng(1), np.random.default_rng(2)]), 30,
                problem.lower, problem.upper)
    assert X.shape == (2, 30, problem.dimension)
    np.testing.assert_array_equal(X[:, :2], np.broadcast_to(seeds, (2, *seeds.shape)))
    assert np.all((X >= problem.lower) & (X <= problem.upper))
    assert not np.array_equal(X[0, 2:], X[1, 2:])


def test_same_generator_gives_the_same_initial_population():
    problem = _problem()
    sampler = seeded_sampler(seed_paths(problem), 0.05 * (problem.upper - problem.lower))
    a = sampler(Draws([np.random.default_rng(7)]), 20, problem.lower, problem.upper)
    b = sampler(Draws([np.random.default_rng(7)]), 20, problem.lower, problem.upper)
    np.testing.assert_array_equal(a, b)
