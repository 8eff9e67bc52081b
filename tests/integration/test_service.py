"""The planner service end to end on the embedded tile, a paper map and a simulated vehicle."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.app.outputs import output_files
from gcs_planner.app.plan import PlannerService
from gcs_planner.app.simulate import simulated_vehicle
from gcs_planner.errors import InputError, OperationError
from gcs_planner.mission import load_mission
from gcs_planner.request import load_request, parse_request
from gcs_planner.terrain.default_tile import default_dem

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
QUICK = {"planner.iterations": 120}


@pytest.fixture(scope="module")
def demo_plan():
    return PlannerService().plan(load_request(MISSIONS / "demo.toml", QUICK))


def test_demo_request_plans_a_safe_path_between_its_endpoints(demo_plan):
    assert demo_plan.feasible, demo_plan.reason
    np.testing.assert_allclose(demo_plan.path[[0, -1], :2], [[46.06, -29.94], [46.10, -29.90]],
                               atol=1e-9)
    dem = default_dem()
    start_agl = demo_plan.path[0, 2] - dem.height(demo_plan.path[:1, 0], demo_plan.path[:1, 1])
    assert start_agl[0] == pytest.approx(40.0)
    assert demo_plan.min_clearance_m >= 30.0
    assert max(leg.climb_deg for leg in demo_plan.legs) <= 45.0 + 1e-6


def test_mission_has_takeoff_speed_one_waypoint_per_node_and_landing(demo_plan):
    commands = [item.command for item in demo_plan.mission.items]
    n = len(demo_plan.path)
    assert commands == [22, 178] + [16] * n + [21]
    assert demo_plan.mission.home.alt_amsl_m == pytest.approx(
        float(default_dem().height(demo_plan.path[:1, 0], demo_plan.path[:1, 1])[0]))


def test_export_writes_all_three_files_that_read_back_as_the_mission(demo_plan, tmp_path):
    outputs = {k: tmp_path / f"m.{k}" for k in ("waypoints", "plan", "geojson")}
    result = PlannerService().export(demo_plan, outputs)
    assert result.files == tuple(outputs.values())
    for kind in ("waypoints", "plan"):
        back = load_mission(outputs[kind])
        assert [i.x for i in back.items] == [i.x for i in demo_plan.mission.items]
        assert [i.z for i in back.items] == pytest.approx([i.z for i in demo_plan.mission.items])


def test_unsafe_plan_is_never_written_or_sent(demo_plan, tmp_path):
    unsafe = dataclasses.replace(demo_plan, feasible=False, reason="segment 3: too low")
    with pytest.raises(OperationError, match="unsafe.*nothing was written"):
        PlannerService().export(unsafe, {"waypoints": tmp_path / "x.waypoints"})
    assert not list(tmp_path.iterdir())
    with pytest.raises(OperationError, match="nothing was sent"):
        PlannerService().upload(unsafe, "udpout:127.0.0.1:9")


def test_impossible_climb_limit_gives_an_infeasible_result_saying_why():
    request = load_request(MISSIONS / "demo.toml", {**QUICK, "constraints.max_climb_deg": 1.0})
    result = PlannerService().plan(request)
    assert not result.feasible and "climb" in result.reason


def test_default_outputs_go_to_out_beside_the_request(tmp_path):
    request = parse_request({"terrain": {"paper": "simple"}}, source=tmp_path / "r.toml")
    assert output_files(request) == [tmp_path / "out" / f"r.{k}"
                                     for k in ("waypoints", "plan", "geojson")]
    assert output_files(request, {"plan": tmp_path / "a.plan", "geojson": None}) == [
        tmp_path / "a.plan"]


@pytest.mark.parametrize("name", ["paper-simple", "paper-complex"])
def test_paper_scenarios_plan_safe_paths_from_s_to_t(name):
    result = PlannerService().plan(load_request(MISSIONS / f"{name}.toml"))
    assert result.feasible, result.reason
    assert result.min_clearance_m >= 5.0 and result.path[:, 2].max() <= 200.0
    assert 278.97 < result.length_m < 330.0  # never shorter than the straight line S-T


def test_missing_dem_and_start_outside_it_are_bad_input(tmp_path):
    missing = parse_request({"route": {"start": {"lat": 46.06, "lon": -29.94},
                                       "goal": {"lat": 46.1, "lon": -29.9}},
                             "terrain": {"dem": "nowhere.hgt"}}, source=tmp_path / "r.toml")
    with pytest.raises(InputError, match="not found") as info:
        PlannerService().plan(missing)
    assert info.value.path == str(tmp_path / "nowhere.hgt")
    outside = load_request(MISSIONS / "demo.toml", {"route.start": {"lat": 47.5, "lon": -29.9}})
    with pytest.raises(InputError):
        PlannerService().plan(outside)


@pytest.mark.slow
def test_fly_uploads_verifies_and_reaches_every_item_on_the_simulator(demo_plan):
    with simulated_vehicle(demo_plan, speedup=400.0) as connection:
        result = PlannerService().fly(demo_plan, connection, timeout_s=5.0)
    assert result.upload.verified and result.upload.count == len(demo_plan.mission.items) + 1
    # every item up to the final LAND, which ArduPilot ends by disarming without reporting
    # it reached (as the real firmware does)
    assert result.flight.reached == tuple(range(1, len(demo_plan.mission.items)))
    assert result.flight.landed


def test_an_rtl_return_through_the_mountains_is_refused_naming_the_leg(tmp_path):
    # The demo's goal lies in a valley 780 m below the launch point: RTL flies straight home
    # from there, no lower than the goal, through the ridge between. Every flown leg is
    # judged, so the plan is unsafe and nothing is written.
    request = load_request(MISSIONS / "demo.toml", {**QUICK, "mission.finish": "rtl"})
    result = PlannerService().plan(request)
    assert not result.feasible
    assert "as written: return leg" in result.reason and "RTL flies straight home" in result.reason
    assert result.legs[-1].kind == "return" and result.legs[-1].min_clearance_m < 0
    with pytest.raises(OperationError, match="nothing was written"):
        PlannerService().export(result, {"waypoints": tmp_path / "x.waypoints"})
    assert not (tmp_path / "x.waypoints").exists()


def test_a_start_exactly_at_the_clearance_on_a_slope_stays_feasible():
    # The start is checked where it is written (degE7): before, rounding moved it 1.6 mm
    # up-slope after the check and the first leg read 29.998 m for 30 (review finding).
    lat, lon = 46.074296171, -29.958656577
    request = parse_request({
        "route": {"start": {"lat": lat, "lon": lon, "alt_m": 30.0},
                  "goal": {"lat": lat + 0.01, "lon": lon + 0.012, "alt_m": 30.0}},
        "constraints": {"clearance_m": 30.0}, "planner": {"iterations": 30}})
    result = PlannerService().plan(request)
    assert result.feasible, result.reason
    assert result.min_clearance_m >= 30.0
