"""A plan's feasible/reason: the planned path's verdict, then the written mission's."""

import numpy as np
import pytest
from route_samples import ridge_request

from gcs_planner.app.plan import plan_verdict
from gcs_planner.mission.legs import judge, planned_legs
from gcs_planner.planning.limits import Limits
from gcs_planner.planning.planner import plan_route


@pytest.fixture(scope="module")
def stopped():
    """A plan whose optimizer the progress callback stopped after one generation."""
    plan = plan_route(ridge_request(iterations=20, agents=10), rng=np.random.default_rng(0),
                      progress=lambda event: event.stage == "optimize")
    return plan, judge(planned_legs(plan), plan.limits)


def test_an_early_stop_is_noted_after_the_path_verdict(stopped):
    plan, route = stopped
    assert plan.stopped_early
    feasible, reason = plan_verdict(plan, route, route)
    assert feasible == route.feasible
    assert reason == f"{route.reason} (optimizer stopped early by the progress callback)"


def test_the_written_mission_can_only_make_a_feasible_path_unsafe(stopped):
    plan, route = stopped
    assert route.feasible  # the lift repair makes even this short run safe
    unsafe = judge(route.legs, Limits(clearance_m=1e5))
    assert not unsafe.feasible
    assert plan_verdict(plan, route, unsafe) == (False, f"as written: {unsafe.reason}")
    feasible, reason = plan_verdict(plan, unsafe, route)  # an unsafe path stays so, named
    assert not feasible and reason.startswith(unsafe.reason) and "as written" not in reason
