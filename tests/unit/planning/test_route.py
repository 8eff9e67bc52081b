"""Route requests: defaults scaled to the route, and every bad input named at the door."""

import numpy as np
import pytest
from route_samples import ridge_dem, ridge_request

from gcs_planner.errors import InputError
from gcs_planner.planning.route import Endpoint, RouteRequest, route_problem
from gcs_planner.terrain.dem import Dem, TileSet


def test_defaults_scale_with_the_route_length():
    short, _, s_short = route_problem(ridge_request())
    long_request = RouteRequest(Endpoint(9.975, 20.01), Endpoint(10.02, 20.06), ridge_dem())
    _, _, s_long = route_problem(long_request)
    assert 5000 < s_long.length_m < 7500
    assert s_long.n_planes > 11 and s_long.corridor_m > 200.0
    assert s_long.n_planes > s_short.n_planes and s_long.corridor_m > s_short.corridor_m
    assert s_long.plane_step_m <= 260.0


def test_segments_are_sampled_at_no_more_than_half_the_dem_spacing():
    problem, _, settings = route_problem(ridge_request())
    assert problem.config.check == "segments"
    assert settings.sample_step_m <= 0.5 * ridge_dem().min_spacing_m
    assert problem.config.segment_samples == settings.segment_samples


def test_endpoints_sit_on_the_x_axis_at_their_heights_above_ground():
    dem = ridge_dem()
    problem, corridor, _ = route_problem(ridge_request(dem))
    assert problem.start[:2] == (0.0, 0.0)
    assert problem.goal[0] == pytest.approx(corridor.frame.length_m)
    assert problem.start[2] == pytest.approx(float(dem.height(10.0, 20.035)) + 50.0)


def test_amsl_endpoint_heights_are_used_as_given():
    request = RouteRequest(Endpoint(10.0, 20.035, 400.0, "amsl"), Endpoint(10.0, 20.065),
                           ridge_dem())
    problem, _, _ = route_problem(request)
    assert problem.start[2] == 400.0


def test_plane_bounds_follow_the_ground_and_the_ceiling():
    problem, _, _ = route_problem(ridge_request(ceiling_amsl_m=700.0))
    z_lo, z_hi = problem.lower[1::2], problem.upper[1::2]
    assert np.all(z_hi <= 700.0) and z_hi.max() == 700.0
    assert z_lo.max() > z_lo.min() + 200.0  # the ridge plane starts much higher


@pytest.mark.parametrize(("start", "match"), [
    (Endpoint(11.0, 20.035), r"start \(11.0000000, 20.0350000\) is outside the DEM"),
    (Endpoint(10.0, 20.035, 50.0, "amsl"), "m below ground"),
    (Endpoint(10.0, 20.035, 10.0), "below the required clearance of 30 m"),
])
def test_bad_start_is_named(start, match):
    with pytest.raises(InputError, match=match) as err:
        route_problem(RouteRequest(start, Endpoint(10.0, 20.065), ridge_dem()))
    assert err.value.field == "route.start" and err.value.path == "ridge.npz"


def test_start_on_a_void_is_named():
    dem = ridge_dem(voids=((slice(58, 62), slice(40, 44)),))
    with pytest.raises(InputError, match="start .* is on a DEM void"):
        route_problem(RouteRequest(Endpoint(10.0, 20.035), Endpoint(10.0, 20.065), dem))


def test_goal_outside_the_dem_is_named():
    with pytest.raises(InputError, match="goal .* outside the DEM") as err:
        route_problem(RouteRequest(Endpoint(10.0, 20.035), Endpoint(10.0, 20.2), ridge_dem()))
    assert err.value.field == "route.goal"


def test_route_crossing_a_void_is_named_with_the_point():
    dem = ridge_dem(voids=((slice(58, 62), slice(58, 62)),))
    with pytest.raises(InputError, match=r"route crosses a DEM void at \(10\.00000\d+, 20\.04"):
        route_problem(ridge_request(dem))


def test_route_leaving_the_dem_is_named():
    flat = np.full((121, 61), 100.0)
    west = Dem(flat, 10.05, 20.90, 1 / 1200, 1 / 1200)  # 20.90..20.95 E, in cell E020
    east = Dem(flat, 10.05, 21.05, 1 / 1200, 1 / 1200)  # 21.05..21.10 E, in cell E021
    request = RouteRequest(Endpoint(10.0, 20.93), Endpoint(10.0, 21.07), TileSet((west, east)))
    with pytest.raises(InputError, match=r"route leaves the DEM at \(10\.0+\d*, 20\.95"):
        route_problem(request)


def test_clearance_impossible_under_the_ceiling_is_named():
    with pytest.raises(InputError, match="impossible under the ceiling 400 m AMSL") as err:
        route_problem(ridge_request(ceiling_amsl_m=400.0))
    assert err.value.field == "constraints.ceiling_amsl_m"


def test_endpoint_above_the_ceiling_is_rejected():
    with pytest.raises(InputError, match="above the ceiling"):
        route_problem(ridge_request(ceiling_amsl_m=120.0))


@pytest.mark.parametrize(("option", "field"), [
    ({"clearance_m": -1.0}, "constraints.clearance_m"),
    ({"max_climb_deg": 90.0}, "constraints.max_climb_deg"),
    ({"n_planes": 2}, "planner.planes"),
    ({"corridor_m": 0.0}, "planner.corridor_m"),
])
def test_bad_options_name_their_request_key(option, field):
    with pytest.raises(InputError) as err:
        ridge_request(**option)
    assert err.value.field == field


def test_agl_ceiling_below_the_clearance_and_margin_is_named_before_planning():
    with pytest.raises(InputError, match=r"must exceed .* \(32 m\), got 20") as err:
        route_problem(ridge_request(ceiling_agl_m=20.0))
    assert err.value.field == "constraints.ceiling_agl_m"


@pytest.mark.parametrize("option", [{"algorithm": "pso"}, {"seeding": "smart"}])
def test_unknown_option_texts_are_refused_listing_the_choices(option):
    with pytest.raises(ValueError, match=f"{next(iter(option))} must be one of"):
        ridge_request(**option)


def test_errors_of_a_request_file_name_it_and_the_dem():
    with pytest.raises(InputError) as err:
        route_problem(ridge_request(source="missions/r.toml", ceiling_amsl_m=120.0))
    assert err.value.path == "missions/r.toml" and "(DEM ridge.npz)" in err.value.message


def test_bad_latitude_is_rejected():
    with pytest.raises(InputError, match="latitude must lie in -90..90"):
        Endpoint(95.0, 0.0)


def test_endpoints_are_taken_at_the_degE7_a_mission_stores():
    point = Endpoint(46.074296171, -29.958656577)
    assert (point.lat, point.lon) == (46.0742962, -29.9586566)
