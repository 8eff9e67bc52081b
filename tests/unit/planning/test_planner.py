"""plan_route end to end: feasible over a ridge, honest when infeasible, on every tile.

The planner returns geometry; its path is judged here as the app judges it, by the one
verdict (``mission.legs.judge(planned_legs(plan), limits)``).
"""

import numpy as np
import pytest
from route_samples import ridge_request
from shared_data import TERRAIN_SAMPLES as SAMPLES

from gcs_planner.mission.legs import Verdict, judge, planned_legs
from gcs_planner.planning import planner
from gcs_planner.planning.planner import RoutePlan, plan_route
from gcs_planner.planning.route import Endpoint, RouteRequest
from gcs_planner.terrain.clearance import sample_legs
from gcs_planner.terrain.default_tile import default_dem

FAST = {"iterations": 150, "agents": 30}


def judged(plan: RoutePlan) -> Verdict:
    return judge(planned_legs(plan), plan.limits)


@pytest.fixture(scope="module")
def ridge_plan() -> tuple[RoutePlan, RouteRequest]:
    request = ridge_request(**FAST)
    return plan_route(request, rng=np.random.default_rng(1)), request


def test_plan_over_a_ridge_is_feasible_with_clearance_along_every_segment(ridge_plan):
    plan, request = ridge_plan
    verdict = judged(plan)
    assert verdict.feasible, verdict.reason
    assert verdict.reason == "ok"
    assert plan.min_clearance_m >= request.limits.clearance_m
    assert verdict.min_clearance_m == plan.min_clearance_m
    # an independent brute-force check on the DEM itself, every 0.5 m
    s = sample_legs(plan.geodetic, step_m=0.5)
    assert (s.alt_amsl_m - request.terrain.height(s.lat, s.lon)).min() >= request.limits.clearance_m
    assert (plan.clearance.min_clearance_m >= request.limits.clearance_m).all()
    assert plan.climb_deg.max() <= request.limits.max_climb_deg
    assert plan.turn_deg.max() <= request.limits.max_turn_deg
    assert [leg.climb_deg for leg in verdict.legs] == list(plan.climb_deg)


def test_plan_climbs_over_the_ridge_top(ridge_plan):
    plan, request = ridge_plan
    top = float(request.terrain.height(10.0, 20.05))
    assert plan.geodetic[:, 2].max() >= top + request.limits.clearance_m


def test_plan_holds_both_frames_cost_report_history_and_timing(ridge_plan):
    plan, _ = ridge_plan
    n = plan.settings.n_planes
    assert plan.route_xyz.shape == plan.geodetic.shape == (n, 3)
    assert plan.turn_deg.shape == plan.climb_deg.shape == (n - 1,)
    assert plan.clearance.n_legs == n - 1
    # the geodetic path is what a mission stores: altitudes rounded up to the centimetre
    assert np.all((plan.geodetic[:, 2] >= plan.route_xyz[:, 2])
                  & (plan.geodetic[:, 2] < plan.route_xyz[:, 2] + 0.01))
    np.testing.assert_allclose(plan.geodetic[:, 2] * 100, np.rint(plan.geodetic[:, 2] * 100),
                               atol=1e-6)
    assert plan.geodetic[0, :2] == pytest.approx([10.0, 20.035])
    assert plan.geodetic[-1, :2] == pytest.approx([10.0, 20.065])
    assert set(plan.cost) == {"F1", "F2", "F3", "F4", "F"}
    assert plan.cost["F"] == pytest.approx(sum(plan.cost[k] for k in ("F1", "F2", "F3", "F4")))
    assert plan.history.shape == (FAST["iterations"],)
    assert plan.timing_s["total"] >= plan.timing_s["optimize"] > 0
    assert not plan.geodetic.flags.writeable and not plan.turn_deg.flags.writeable
    assert plan.required_clearance_m == plan.limits.required_m
    with pytest.raises(AttributeError):
        plan.geodetic = plan.route_xyz  # type: ignore[misc]


def test_same_seed_gives_identical_plan(ridge_plan):
    plan, request = ridge_plan
    again = plan_route(request, rng=np.random.default_rng(1))
    np.testing.assert_array_equal(again.geodetic, plan.geodetic)


def test_climb_limit_the_terrain_cannot_allow_is_reported_infeasible():
    request = ridge_request(max_climb_deg=2.0, **FAST)
    verdict = judged(plan_route(request, rng=np.random.default_rng(0)))
    assert not verdict.feasible
    assert "climb angle" in verdict.reason or "clearance" in verdict.reason


def test_path_below_the_clearance_is_never_returned_as_success(monkeypatch):
    # Without polish and lift, one uniform generation leaves a path through the ridge.
    monkeypatch.setattr(planner, "_polish", lambda problem, x, cost: (x, 0))
    monkeypatch.setattr(planner, "_LIFT_ROUNDS", 0)
    request = ridge_request(seeding="uniform", iterations=1, agents=2, ceiling_amsl_m=700.0,
                            max_turn_deg=180.0)
    plan = plan_route(request, rng=np.random.default_rng(2))
    assert plan.min_clearance_m < request.limits.clearance_m
    verdict = judged(plan)
    assert not verdict.feasible
    assert "clearance" in verdict.reason and "below the required 30 m" in verdict.reason


def test_feasible_plans_always_prove_the_clearance_even_from_a_poor_start():
    feasible = 0
    for k in range(3):
        request = ridge_request(seeding="uniform", iterations=1, agents=2, margin_m=0.0)
        plan = plan_route(request, rng=np.random.default_rng(k))
        verdict = judged(plan)
        assert verdict.feasible == (verdict.reason == "ok")
        if verdict.feasible:
            feasible += 1
            assert plan.min_clearance_m >= request.limits.clearance_m
    assert feasible > 0  # the lift repair turns even a one-generation path into a safe one


def test_progress_reports_stages_and_can_stop_the_optimizer():
    events = []

    def progress(event):
        events.append(event)
        return event.stage == "optimize"

    plan = plan_route(ridge_request(**FAST), rng=np.random.default_rng(0), progress=progress)
    assert [e.stage for e in events] == ["optimize", "refine", "report"]
    assert plan.stop_reason == "callback" and plan.stopped_early


def test_plan_on_the_embedded_default_tile_is_feasible():
    request = RouteRequest(Endpoint(46.10, -29.95), Endpoint(46.12, -29.92), default_dem(),
                           **FAST)
    plan = plan_route(request, rng=np.random.default_rng(0))
    verdict = judged(plan)
    assert verdict.feasible, verdict.reason
    assert plan.min_clearance_m >= 30.0


@pytest.mark.skipif(not (SAMPLES / "N44W072.hgt").is_file(),
                    reason="real DEM samples not found at ../shared/terrain-samples")
def test_plan_on_a_real_srtm_tile_is_feasible():
    from gcs_planner.terrain.io import load_dem

    dem = load_dem(SAMPLES / "N44W072.hgt")
    request = RouteRequest(Endpoint(44.15, -71.45), Endpoint(44.18, -71.41), dem, **FAST)
    plan = plan_route(request, rng=np.random.default_rng(0))
    verdict = judged(plan)
    assert verdict.feasible, verdict.reason
    assert plan.min_clearance_m >= 30.0
