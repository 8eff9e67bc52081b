"""The paper's cost F1..F4 on hand-built paths with known geometry."""

import dataclasses
import math

import numpy as np
import pytest

from gcs_planner.errors import InputError
from gcs_planner.planning.cost import CostConfig, height_excess, sample_excess, segment_cost
from gcs_planner.planning.limits import LIMIT_RANGES, PAPER_LIMITS
from gcs_planner.planning.problem import PathProblem
from gcs_planner.terrain.grid import HeightGrid

FLAT = HeightGrid(np.zeros((3, 3)), -10.0, -10.0, 200.0, 200.0)


def config_of(**options):
    """A CostConfig from its own fields and the paper's limits changed by ``options``."""
    limits = dataclasses.replace(PAPER_LIMITS, **{k: options.pop(k) for k in list(options)
                                                  if k in LIMIT_RANGES})
    return CostConfig(limits, **options)


def cost_of(nodes, ground=0.0, samples=None, **options):
    """F1..F4 of one path through ``nodes`` (x, y, z) over ``ground`` at the nodes;
    ``samples`` (z, ground) pairs add checked segment samples."""
    config = config_of(**options)
    nodes = np.asarray(nodes, dtype=float)
    g = np.broadcast_to(np.asarray(ground, dtype=float), len(nodes))
    excess = height_excess(nodes[:, 2], g, config)
    if samples is not None:
        z, under = np.asarray(samples, dtype=float).T
        excess = np.concatenate([excess, sample_excess(z, under, config)])
    d = np.diff(nodes, axis=0)
    return segment_cost(d[:, 0], d[:, 1:2], d[:, 2:3], excess[:, None], config).reshaped(())


def test_straight_line_costs_exactly_its_length_with_zero_penalties():
    problem = PathProblem(FLAT, (1.0, 5.0, 10.0), (201.0, 190.0, 70.0), n_planes=11)
    parts = problem.evaluate(problem.straight_line()).as_dict()
    assert parts["F1"] == pytest.approx(math.sqrt(200**2 + 185**2 + 60**2), abs=1e-9)
    assert round(parts["F"], 2) == 278.97
    assert parts["F2"] == parts["F3"] == parts["F4"] == 0.0


def test_turn_above_the_limit_costs_k_times_the_angle_in_degrees():
    turn = math.degrees(math.atan2(20.0, 10.0))  # 63.43 deg between (10, 0) and (10, 20)
    parts = cost_of([(0, 0, 10), (10, 0, 10), (20, 20, 10)])
    assert parts.turn == pytest.approx(20.0 * turn)
    assert parts.climb == 0.0 and parts.height == 0.0


def test_turn_penalty_in_radians_when_asked():
    parts = cost_of([(0, 0, 10), (10, 0, 10), (20, 20, 10)], units="rad")
    assert parts.turn == pytest.approx(20.0 * math.atan2(20.0, 10.0))


def test_turn_below_the_limit_is_free():
    # 45 degrees of turn, under the 60 degree limit
    assert cost_of([(0, 0, 10), (10, 0, 10), (20, 10, 10)]).turn == 0.0


def test_turn_limit_itself_is_free_and_one_step_past_it_is_not():
    inside = math.tan(math.radians(59.9)) * 10.0
    outside = math.tan(math.radians(60.1)) * 10.0
    assert cost_of([(0, 0, 10), (10, 0, 10), (20, inside, 10)]).turn == 0.0
    assert cost_of([(0, 0, 10), (10, 0, 10), (20, outside, 10)]).turn == pytest.approx(
        20.0 * 60.1, rel=1e-9)


def test_climb_above_the_limit_costs_k_times_the_angle():
    climb = math.degrees(math.atan2(20.0, 10.0))
    parts = cost_of([(0, 0, 10), (10, 0, 30), (20, 0, 30)])
    assert parts.climb == pytest.approx(20.0 * climb)
    assert parts.turn == 0.0


def test_angles_exactly_at_their_limit_are_free():
    assert cost_of([(0, 0, 10), (10, 0, 20), (20, 0, 20)]).climb == 0.0  # 45 deg climb
    # headings -45 and +45 deg: a 90 deg turn against a 90 deg limit
    assert cost_of([(0, 10, 10), (10, 0, 10), (20, 10, 10)], max_turn_deg=90.0).turn == 0.0
    assert cost_of([(0, 10, 10), (10, 0, 10), (20, 10, 10)]).turn == pytest.approx(20.0 * 90.0)


def test_nan_heights_make_the_path_infeasible_not_free():
    nodes = np.array([(0, 0, 10), (10, 0, 10), (20, 0, 10)], dtype=float)
    parts = cost_of(nodes, ground=[0.0, np.nan, 0.0])
    assert np.isnan(parts.total) and not parts.feasible
    nodes[1, 1] = np.nan
    parts = cost_of(nodes)
    assert np.isnan(parts.total) and not parts.feasible


def test_descent_counts_like_climb():
    up = cost_of([(0, 0, 10), (10, 0, 30), (20, 0, 30)]).climb
    down = cost_of([(0, 0, 30), (10, 0, 10), (20, 0, 10)]).climb
    assert down == pytest.approx(up)


def test_height_penalty_below_h_min_and_above_h_max_at_every_node():
    # 1 km plane spacing keeps climbs tiny; node 2 is 3 m under h_min, node 3 is 10 m over 200
    parts = cost_of([(0, 0, 10), (1000, 0, 2), (2000, 0, 210), (3000, 0, 10)])
    assert parts.height == pytest.approx(30.0 * (3.0 + 10.0))
    assert parts.turn == parts.climb == 0.0


def test_start_and_goal_are_checked_too():
    assert cost_of([(0, 0, 1), (1000, 0, 10), (2000, 0, 10)]).height == pytest.approx(30 * 4.0)


def ridge_problem(check):
    # a triangular ridge along y at x = 25, 50 m high, between the start (x = 0) and the
    # only waypoint (x = 50); both are on flat ground
    xs = np.arange(0.0, 101.0, 5.0)
    z = np.maximum(0.0, 50.0 - 2.0 * np.abs(xs - 25.0))[None, :].repeat(3, axis=0)
    grid = HeightGrid(z, 0.0, -10.0, 5.0, 10.0)
    config = CostConfig(check=check, segment_samples=9)
    return PathProblem(grid, (0.0, 0.0, 20.0), (100.0, 0.0, 20.0), n_planes=3,
                       y_bounds=(-10.0, 10.0), config=config)


def test_waypoint_checks_miss_a_ridge_between_waypoints():
    problem = ridge_problem("waypoints")
    assert problem.evaluate([0.0, 20.0]).height == 0.0


def test_segment_checks_catch_the_ridge_between_waypoints():
    # samples every 5 m along the first segment: ground 10, 20, ..., 50, ..., 10 under z = 20
    problem = ridge_problem("segments")
    ground = np.array([10.0, 20, 30, 40, 50, 40, 30, 20, 10])
    expected = 30.0 * np.maximum(ground + 5.0 - 20.0, 0.0).sum()
    assert expected == 3750.0
    assert problem.evaluate([0.0, 20.0]).height == pytest.approx(expected)


def test_batch_of_runs_matches_one_population_at_a_time():
    problem = PathProblem(FLAT, (1.0, 5.0, 10.0), (201.0, 190.0, 70.0))
    rng = np.random.default_rng(3)
    X = rng.uniform(problem.lower, problem.upper, (4, 7, problem.dimension))
    batch = problem.cost(X)
    assert batch.shape == (4, 7)
    np.testing.assert_allclose(batch, np.stack([problem.cost(X[b]) for b in range(4)]),
                               rtol=0, atol=0)


@pytest.mark.parametrize("bad", [{"units": "grad"}, {"check": "all"}, {"segment_samples": 0},
                                 {"k_turn": -1.0}, {"margin_m": -1.0}])
def test_invalid_cost_settings_are_refused(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        CostConfig(**bad)


def test_thresholds_come_from_the_limits_plus_the_margin():
    config = config_of(clearance_m=30.0, vertical_error_m=16.0, margin_m=2.0,
                       max_climb_deg=30.0)
    assert config.clearance_m == 48.0 and config.max_climb_deg == 30.0
    assert config.ceiling_m == 200.0 and config_of(h_max_m=150.0).ceiling_m == 150.0
    assert config_of(ceiling_amsl_m=None).ceiling_m == math.inf


def test_agl_ceiling_penalizes_nodes_and_segment_samples_above_it():
    nodes = [(0, 0, 10), (100, 0, 150), (200, 0, 10)]
    assert cost_of(nodes, clearance_m=5).height == 0.0
    capped = cost_of(nodes, clearance_m=5, ceiling_agl_m=100.0)
    assert capped.height == pytest.approx(30.0 * 50.0)  # k_height * 50 m over, at node 2
    out = cost_of(nodes, samples=[(80.0, 0.0), (80.0, 0.0)], clearance_m=5,
                  ceiling_agl_m=60.0, check="segments", segment_samples=1)
    assert out.height == pytest.approx(30.0 * (90.0 + 20.0 + 20.0))


def test_agl_ceiling_must_exceed_the_clearance_and_margin():
    with pytest.raises(InputError, match=r"must exceed .* \(32 m\), got 31") as info:
        config_of(clearance_m=30.0, ceiling_agl_m=31.0, margin_m=2.0)
    assert info.value.field == "constraints.ceiling_agl_m"
