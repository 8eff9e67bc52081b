"""Planning many requests through an executor gives what planning each here gives, in order."""

from __future__ import annotations

import dataclasses
import pickle
from pathlib import Path

import numpy as np
import pytest
from distributed import LocalCluster

from gcs_planner.app.plan import PlannerService, attached_terrain, plan_requests
from gcs_planner.app.result import PlanResult
from gcs_planner.errors import InputError
from gcs_planner.executors import open_executor
from gcs_planner.progress import ProgressEvent
from gcs_planner.request import load_request

DEMO = Path(__file__).resolve().parents[2] / "missions" / "demo.toml"
SMALL = {"planner.agents": 10, "planner.iterations": 30}
# at this size the terrain seeding finds the same path whatever the seed: uniform it is not
UNIFORM = {**SMALL, "planner.seeding": "uniform"}


def _requests():
    return [load_request(DEMO, {**UNIFORM, "planner.seed": 1}),
            load_request(DEMO, {**SMALL, "planner.seed": 7, "planner.algorithm": "mfo"}),
            load_request(DEMO, {**UNIFORM, "planner.seed": 3})]


@pytest.fixture(scope="module")
def requests():
    return _requests()


@pytest.fixture(scope="module")
def planned_here(requests):
    return [PlannerService().plan(request) for request in requests]


@pytest.fixture(scope="module", params=["inline", "pool", "dask"])
def planned(request, requests):
    if request.param == "inline":
        yield plan_requests(requests)
    elif request.param == "pool":
        with open_executor(2) as executor:
            yield plan_requests(requests, executor)
    else:
        with LocalCluster(n_workers=2, processes=False, threads_per_worker=1,
                          dashboard_address=None, host="127.0.0.1",
                          protocol="tcp") as cluster, \
                open_executor(scheduler=cluster.scheduler_address) as executor:
            yield plan_requests(requests, executor)


def _same(a: PlanResult, b: PlanResult) -> None:
    np.testing.assert_array_equal(a.path, b.path)
    np.testing.assert_array_equal(a.history, b.history)
    assert dict(a.cost) == dict(b.cost)
    assert (a.feasible, a.reason, a.terrain_name, a.warnings) == (
        b.feasible, b.reason, b.terrain_name, b.warnings)
    # exact (repr round-trips floats), and NaN (an unset param4, an unknown clearance)
    # equals NaN here, as it does not under ==
    assert repr(a.mission) == repr(b.mission)
    assert repr(a.legs) == repr(b.legs)


@pytest.mark.slow
def test_every_executor_gives_the_results_of_planning_each_here(planned, planned_here):
    assert len(planned) == len(planned_here)
    for a, b in zip(planned, planned_here, strict=True):
        _same(a, b)


def test_results_are_in_request_order_with_their_terrain_attached(planned, planned_here,
                                                                   requests):
    assert [r.request for r in planned] == requests
    assert len({r.history.size for r in planned}) == 1
    assert planned[0].cost["F"] != planned[2].cost["F"]  # different seeds
    assert all(r.terrain is planned[0].terrain for r in planned)  # one DEM, loaded once
    assert planned[0].terrain is attached_terrain(requests[0])
    here = planned_here[0].terrain
    assert planned[0].terrain.height_at(46.07, -29.93) == here.height_at(46.07, -29.93)


@pytest.mark.slow
def test_progress_counts_finished_routes(requests):
    events = []
    plan_requests(requests[:2], progress=events.append)
    assert events == [ProgressEvent("routes", k, 2) for k in range(3)]


@pytest.mark.slow
def test_a_refused_request_raises_its_error_from_the_worker():
    too_big = load_request(DEMO, {"planner.agents": 500, "planner.iterations": 100_000,
                                  "planner.planes": 201})  # hours: refused before planning
    with open_executor(2) as executor, \
            pytest.raises(InputError, match=r"demo\.toml: field 'planner\.agents x planner\."
                                            r"iterations x planner\.planes'.*2 h 00 min"):
        plan_requests([_requests()[0], too_big], executor)


def test_a_result_pickles_with_read_only_cost_and_timing(planned_here):
    result = dataclasses.replace(planned_here[0], terrain=None)
    back = pickle.loads(pickle.dumps(result))
    _same(back, result)
    assert back.request == result.request and back.timing_s == result.timing_s
    with pytest.raises(TypeError):
        back.cost["F"] = 0.0  # type: ignore[index]
    with pytest.raises(TypeError):
        back.timing_s["plan"] = 0.0  # type: ignore[index]
