"""The paper's two environments as ALGORITHMS.md section 4.4 specifies them."""

import pytest

from gcs_planner.terrain.synthetic import complex_environment, simple_environment


def test_simple_map_is_flat_with_one_200_m_peak_at_the_centre():
    ground = simple_environment().terrain.ground
    assert ground(100.0, 100.0) == pytest.approx(200.0)
    assert ground(100.0, 120.0) == pytest.approx(200.0 / 2.718281828459045, rel=1e-3)
    assert ground(10.0, 190.0) == pytest.approx(0.0, abs=1e-9)


def test_complex_map_ground_at_start_and_goal():
    ground = complex_environment().terrain.ground
    assert ground(1.0, 5.0) == pytest.approx(3.84, abs=0.01)
    assert ground(201.0, 190.0) == pytest.approx(1.51, abs=0.01)


def test_complex_map_has_its_peaks_and_building_roofs():
    ground = complex_environment().terrain.ground
    assert ground(70.0, 78.0) == pytest.approx(200.0)
    assert ground(135.0, 120.0) == pytest.approx(200.0)
    assert ground(70.0, 30.0) == pytest.approx(110.0)  # building 1
    assert ground(135.0, 166.0) == pytest.approx(110.0)  # building 2
    assert ground(40.0, 150.0) == pytest.approx(150.0, abs=0.5)  # peak C


def test_start_and_goal_satisfy_h_min_on_both_maps():
    for env in (simple_environment(), complex_environment()):
        for x, y, z in (env.start, env.goal):
            assert z >= env.terrain.ground(x, y) + 5.0


def test_paper_map_as_a_dem_gives_the_grid_heights_at_mapped_points():
    import numpy as np

    from gcs_planner.terrain.synthetic import geodetic_to_local, local_to_geodetic, paper_dem

    env = complex_environment()
    dem = paper_dem(env)
    x = np.array([1.0, 70.0, 135.0, 201.0, 60.5])
    y = np.array([5.0, 78.0, 120.0, 190.0, 30.0])
    lat, lon, _ = local_to_geodetic(x, y, np.zeros(5))
    np.testing.assert_allclose(dem.height(lat, lon), env.terrain.ground(x, y), atol=1e-6)
    back_x, back_y, _ = geodetic_to_local(lat, lon, np.zeros(5))
    np.testing.assert_allclose([back_x, back_y], [x, y], atol=1e-8)
