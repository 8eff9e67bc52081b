import math

import numpy as np
import pytest
from shared_data import terrain_sample

from gcs_planner.terrain.clearance import leg_clearance, sample_legs, segment_clearance
from gcs_planner.terrain.dem import Dem, TileSet, local_radii_m
from gcs_planner.terrain.srtm import read_hgt

RIDGE_LON, BASE_M, CREST_M = 7.05, 500.0, 800.0
STEP_DEG = 0.001  # ~111 m north-south, ~79 m east-west at 45 N


def ridge_dem() -> Dem:
    """A north-south ridge: 500 m plains rising linearly to an 800 m crest at 7.05 E.

    The crest lies on a post column, so the bilinear DEM is exactly this tent function.
    """
    n = 101
    lon = 7.0 + STEP_DEG * np.arange(n)
    profile = BASE_M + (CREST_M - BASE_M) * np.clip(1 - np.abs(lon - RIDGE_LON) / 0.02, 0, 1)
    return Dem(np.tile(profile, (n, 1)), lat0=45.1, lon0=7.0, dlat=STEP_DEG, dlon=STEP_DEG)


def test_level_leg_over_the_ridge_has_its_exact_minimum_on_the_crest():
    dem = ridge_dem()
    result = leg_clearance([(45.05, 7.01, 900.0), (45.05, 7.09, 900.0)], dem)
    leg = result.leg(0)
    assert leg.min_clearance_m == pytest.approx(100.0, abs=1e-9)
    assert leg.min_lon == pytest.approx(RIDGE_LON, abs=1e-12)
    assert leg.min_lat == pytest.approx(45.05)
    assert leg.min_fraction == pytest.approx(0.5, abs=1e-12)
    assert leg.ground_m == pytest.approx(CREST_M)
    assert not leg.unknown and result.min_clearance == leg.min_clearance_m


def test_sharp_crest_between_two_half_post_samples_is_found_exactly():
    # A one-post-wide ridge (300 m over one post). The old check sampled every half post;
    # with the crest midway between two samples it saw the leg ~75 m higher than it is.
    h = np.full((21, 21), BASE_M)
    h[:, 10] = CREST_M
    dem = Dem(h, lat0=45.02, lon0=7.0, dlat=STEP_DEG, dlon=STEP_DEG)
    points = [(45.01, 7.00025, 900.0), (45.01, 7.01975, 900.0)]
    exact = leg_clearance(points, dem).min_clearance_m[0]
    s = sample_legs(points, step_m=0.5 * dem.min_spacing_m)
    sampled = (s.alt_amsl_m - dem.height(s.lat, s.lon)).min()
    assert exact == pytest.approx(900.0 - CREST_M, abs=1e-9)
    assert sampled > exact + 50.0


def test_highest_agl_is_over_the_plain_beside_the_ridge():
    # the leg starts and ends over the 500 m plain: 400 m above it at 900 m AMSL
    result = leg_clearance([(45.05, 7.01, 900.0), (45.05, 7.09, 900.0)], ridge_dem())
    assert result.max_agl_m[0] == pytest.approx(400.0)


def test_climbing_leg_reports_lowest_point_not_the_crest():
    dem = ridge_dem()
    # From 520 m over the plain (20 m AGL) up to 1400 m beyond the ridge.
    result = leg_clearance([(45.05, 7.0, 520.0), (45.05, 7.1, 1400.0)], dem)
    assert result.min_clearance_m[0] == pytest.approx(20.0)
    assert result.min_fraction[0] == 0.0
    assert result.min_lon[0] == pytest.approx(7.0)


def test_vertical_and_zero_length_legs_and_a_leg_through_a_post():
    dem = ridge_dem()
    ground = float(dem.height(45.05, RIDGE_LON))
    points = [(45.05, RIDGE_LON, 810.0), (45.05, RIDGE_LON, 950.0), (45.05, RIDGE_LON, 950.0),
              (45.04, 7.04, 950.0)]  # the last leg runs diagonally through posts
    result = leg_clearance(points, dem)
    assert result.min_clearance_m[0] == pytest.approx(810.0 - ground, abs=1e-9)
    assert result.max_agl_m[0] == pytest.approx(950.0 - ground, abs=1e-9)
    assert result.min_fraction[0] == 0.0 and result.horizontal_m[0] == 0.0
    assert result.min_clearance_m[1] == result.max_agl_m[1] == pytest.approx(950.0 - ground)
    assert result.min_clearance_m[2] == pytest.approx(950.0 - ground, abs=1e-9)  # the crest
    assert result.n_pieces[2] > 10


def test_takeoff_and_landing_verticals_need_only_stay_above_ground():
    dem = ridge_dem()
    g0, g1 = float(dem.height(45.05, 7.01)), float(dem.height(45.05, 7.09))
    points = [(45.05, 7.01, g0 + 10.0), (45.05, 7.01, g0 + 400.0), (45.05, 7.09, g1 + 400.0),
              (45.05, 7.09, g1 + 5.0)]
    result = leg_clearance(points, dem)
    assert result.terminal.tolist() == [True, False, True]
    assert result.violations(30.0).tolist() == [False, False, False]
    assert result.min_clearance == pytest.approx(100.0)  # en-route legs only
    below = leg_clearance([(45.05, 7.01, g0 - 1.0), *points[1:]], dem)
    assert below.violations(30.0).tolist() == [True, False, False]


def test_a_vertical_leg_en_route_is_judged_like_any_other():
    dem = ridge_dem()
    g = float(dem.height(45.05, 7.03))
    points = [(45.05, 7.01, g + 100.0), (45.05, 7.03, g + 100.0), (45.05, 7.03, g + 10.0),
              (45.05, 7.04, g + 300.0)]
    result = leg_clearance(points, dem)
    assert result.terminal.tolist() == [False, False, False]
    assert result.violations(30.0).tolist() == [False, True, True]


def test_lengths_are_wgs84_metres():
    dem = ridge_dem()
    result = leg_clearance([(45.0, 7.0, 600), (45.0, 7.02, 600), (45.01, 7.02, 1000)], dem)
    meridian, parallel = local_radii_m(45.0)
    assert result.horizontal_m[0] == pytest.approx(math.radians(0.02) * parallel, rel=1e-4)
    assert result.horizontal_m[1] == pytest.approx(math.radians(0.01) * meridian, rel=1e-3)
    assert result.length_m[1] == pytest.approx(math.hypot(result.horizontal_m[1], 400.0))


def test_void_or_outside_samples_flag_the_leg():
    h = ridge_dem().heights.copy()
    h[50, 20:30] = np.nan
    dem = Dem(h, lat0=45.1, lon0=7.0, dlat=STEP_DEG, dlon=STEP_DEG)
    points = [(45.05, 7.01, 900), (45.05, 7.09, 900), (45.2, 7.09, 900), (45.3, 7.09, 900)]
    result = leg_clearance(points, dem)
    assert result.unknown.tolist() == [True, True, True]
    assert result.min_clearance_m[0] == pytest.approx(100.0, abs=1e-9)  # known part counts
    assert math.isnan(result.min_clearance_m[2]) and math.isnan(result.min_lat[2])
    assert result.violations(50.0).tolist() == [True, True, True]


def test_violations_flag_legs_below_the_required_clearance():
    dem = ridge_dem()
    result = leg_clearance([(45.05, 7.0, 600), (45.05, 7.03, 600), (45.05, 7.1, 1000)], dem)
    assert result.violations(50.0).tolist() == [False, True]
    assert result.min_clearance_m[1] < 0  # the second leg flies into the ridge


def test_tileset_terrain_gives_the_same_answer_as_its_tile():
    dem = ridge_dem()
    points = [(45.05, 7.01, 900.0), (45.05, 7.09, 900.0)]
    a, b = leg_clearance(points, dem), leg_clearance(points, TileSet([dem]))
    np.testing.assert_array_equal(a.min_clearance_m, b.min_clearance_m)


def test_results_are_read_only_and_inputs_untouched():
    points = np.array([(45.05, 7.01, 900.0), (45.05, 7.09, 900.0)])
    before = points.copy()
    result = leg_clearance(points, ridge_dem())
    np.testing.assert_array_equal(points, before)
    with pytest.raises(ValueError):
        result.min_clearance_m[0] = 0.0


@pytest.mark.parametrize(
    ("points", "kw", "match"),
    [([(45.0, 7.0, 1.0)], {}, "N >= 2"), ([(45, 7), (45, 8)], {}, r"\(N >= 2, 3\)"),
     ([(45, 7, 1), (45, math.nan, 1)], {}, "finite"),
     ([(95, 7, 1), (45, 7, 1)], {}, "-90..90"),
     ([(45, 179, 1), (45, -179, 1)], {}, "antimeridian")],
)
def test_malformed_paths_are_refused(points, kw, match):
    with pytest.raises(ValueError, match=match):
        leg_clearance(points, ridge_dem(), **kw)


def test_sample_legs_interpolates_position_and_altitude_linearly():
    s = sample_legs([(45.0, 7.0, 100.0), (45.0, 7.01, 200.0)], step_m=100.0)
    assert s.lat.size == 9  # 786 m leg -> 8 gaps of <= 100 m
    np.testing.assert_allclose(s.fraction, np.linspace(0, 1, 9))
    np.testing.assert_allclose(s.alt_amsl_m, 100 + 100 * s.fraction)
    np.testing.assert_allclose(s.lon, 7.0 + 0.01 * s.fraction)


def test_real_leg_over_mount_washington():
    path = terrain_sample("N44W072.hgt")
    dem = read_hgt(path)
    result = leg_clearance([(44.27083, -71.36, 2000.0), (44.27083, -71.25, 2000.0)], dem)
    # The SRTM3 maximum of the tile, 1908 m, is the post at 44.27083 N 71.30333 W.
    # (the leg passes 0.4 m south of the post row, where the ground is 8 mm lower)
    assert result.min_clearance_m[0] == pytest.approx(2000.0 - 1908.0, abs=0.01)
    assert result.min_lon[0] == pytest.approx(-71.30333, abs=1e-3)
    assert result.horizontal_m[0] == pytest.approx(8770, abs=15)


def test_many_short_legs_leaving_the_launch_point_are_en_route_not_takeoff():
    # 400 legs of 0.9 m each fly 360 m at 2 m AGL: only those within 1 m of the launch
    # point are takeoff legs; the rest must prove the clearance (review finding).
    dem = ridge_dem()
    lon = 7.01 + np.arange(401) * 0.9 / 78_700.0
    ground = dem.height(np.full(401, 45.05), lon)
    points = np.column_stack([np.full(401, 45.05), lon, ground + 2.0])
    result = leg_clearance(points, dem)
    assert result.terminal.sum() <= 4  # within 1 m of the first or the last point
    assert result.violations(30.0)[2:-2].all()
    assert result.min_clearance == pytest.approx(2.0, abs=0.5)


def test_separate_legs_are_judged_like_a_path_of_them():
    dem = ridge_dem()
    a = np.array([(45.05, 7.01, 900.0), (45.04, 7.09, 700.0)])
    b = np.array([(45.05, 7.09, 900.0), (45.06, 7.01, 700.0)])
    legs = segment_clearance(a, b, dem)
    one = leg_clearance(np.vstack([a[:1], b[:1]]), dem)
    assert legs.min_clearance_m[0] == one.min_clearance_m[0] == pytest.approx(100.0)
    assert legs.min_clearance_m[1] < 0 and not legs.terminal.any()
