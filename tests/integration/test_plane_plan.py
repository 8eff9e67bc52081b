"""Issue 22, first slice: a plane request is planned with a plane's limits, refused when no
plane could fly it, reported in ``plan --json``, and never flown or uploaded yet."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from gcs_planner.app import PlannerService
from gcs_planner.cli import main
from gcs_planner.errors import InputError
from gcs_planner.mission import save_mission
from gcs_planner.request import load_request, parse_request
from gcs_planner.terrain.dem import Dem, flat_distance_m
from gcs_planner.terrain.npz import write_npz

ROUTE = """
[route]
start = { lat = 46.06, lon = -29.94, alt_m = 40 }
goal = { lat = 46.10, lon = -29.90, alt_m = 40 }
[planner]
iterations = 60
agents = 20
"""
PLANE = '[mission]\nvehicle = "plane"\n'


def _cliff(tmp_path):
    """Flat ground at 0 m to the west of lon 0.01, a 1500 m plateau east of it."""
    lon = np.arange(0, 81) * 0.00025
    heights = np.where(lon[None, :] > 0.01, 1500.0, 0.0) * np.ones((81, 1))
    return write_npz(Dem(heights, 0.02, 0.0, 0.00025, 0.00025), tmp_path / "cliff.npz")


def test_a_plane_over_a_cliff_is_refused_in_one_line_naming_leg_limit_and_parameters(
        tmp_path, capsys):
    dem = _cliff(tmp_path)
    path = tmp_path / "cliff.toml"
    # no plane can fly it under a 400 m AGL ceiling: climbing first over the plain to the
    # plateau's height would break it
    path.write_text(f'[terrain]\ndem = "{dem.name}"\n[route]\n'
                    'start = { lat = 0.01, lon = 0.002 }\n'
                    'goal = { lat = 0.01, lon = 0.018 }\n[planner]\niterations = 60\n'
                    'agents = 20\n[constraints]\nceiling_agl_m = 400\n' + PLANE)
    out = tmp_path / "cliff.waypoints"
    code = main(["--quiet", "plan", str(path), "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 1
    assert not out.exists()
    refusal = [line for line in err.splitlines() if not line.startswith("warning: DEM")]
    assert len(refusal) == 1, err
    assert "needs a climb of" in refusal[0] and "above the plane's 10.8 deg" in refusal[0]
    assert "(TECS_CLMB_MAX 5 m/s at AIRSPEED_CRUISE 22 m/s)" in refusal[0]


def test_a_plane_climbs_first_in_circles_over_its_start_to_cross_a_cliff(tmp_path):
    dem = _cliff(tmp_path)
    path = tmp_path / "cliff.toml"
    path.write_text(f'[terrain]\ndem = "{dem.name}"\n[route]\n'
                    'start = { lat = 0.01, lon = 0.002 }\n'
                    'goal = { lat = 0.01, lon = 0.018 }\n[planner]\niterations = 60\n'
                    'agents = 20\n' + PLANE)
    result = PlannerService().plan(load_request(path))
    assert result.feasible, result.reason
    items = result.mission.items
    climb = next(i for i in items if i.command == 31)  # NAV_LOITER_TO_ALT over the start
    assert flat_distance_m(climb.lat_deg, climb.lon_deg, 0.01, 0.002) < 1200.0
    assert climb.z >= 1500.0 + 30.0  # above the plateau by the clearance before it goes on
    climbs = [leg.climb_deg for leg in result.judged.legs]
    assert max(climbs) <= 10.8  # every leg within TECS_CLMB_MAX at cruise


def test_plan_json_reports_airframe_and_limits_with_their_sources(tmp_path, capsys):
    path = tmp_path / "plane.toml"
    path.write_text(ROUTE + PLANE)
    code = main(["--quiet", "plan", str(path), "--out", str(tmp_path / "p.waypoints"),
                 "--json"])
    result = json.loads(capsys.readouterr().out)
    assert code in (0, 1)
    assert result["airframe"] == "plane"
    limits = {row["limit"]: row for row in result["limits"]}
    assert limits["speed_m_s"]["value"] == 22.0
    assert limits["speed_m_s"]["source"]["params"] == [
        {"name": "AIRSPEED_CRUISE", "value": 22.0, "unit": "m/s"}]
    climb = limits["max_climb_deg"]
    # TECS_CLMB_MAX at AIRSPEED_CRUISE times TAS_FACTOR (1.193)
    assert climb["value"] == pytest.approx(math.degrees(math.atan(5 / (22 * 1.193))))
    assert climb["source"] == {"kind": "parameters", "airframe": "plane", "params": [
        {"name": "TECS_CLMB_MAX", "value": 5.0, "unit": "m/s"},
        {"name": "AIRSPEED_CRUISE", "value": 22.0, "unit": "m/s"}],
        "text": "TECS_CLMB_MAX 5 m/s at AIRSPEED_CRUISE 22 m/s"}
    assert limits["clearance_m"]["source"] == {"kind": "request",
                                               "key": "constraints.clearance_m"}


def test_plan_json_of_a_copter_reports_its_airframe_and_request_limits(tmp_path, capsys):
    path = tmp_path / "copter.toml"
    path.write_text(ROUTE)
    assert main(["--quiet", "plan", str(path), "--out", str(tmp_path / "c.waypoints"),
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["airframe"] == "copter"
    limits = {row["limit"]: row for row in result["limits"]}
    assert limits["max_climb_deg"] == {"limit": "max_climb_deg", "value": 45.0, "unit": "deg",
                                       "source": {"kind": "request",
                                                  "key": "constraints.max_climb_deg"}}
    assert limits["speed_m_s"]["value"] == 10.0


@pytest.fixture(scope="module")
def plane_plan(tmp_path_factory):
    path = tmp_path_factory.mktemp("plane") / "plane.toml"
    path.write_text(ROUTE + PLANE)
    return PlannerService().plan(load_request(path))


def test_a_plane_mission_climbs_out_along_its_heading_and_circles_at_the_goal(plane_plan):
    mission = plane_plan.mission
    takeoff, speed = mission.items[0], mission.items[1]
    assert (takeoff.command, takeoff.param1) == (22, 10.0)  # NAV_TAKEOFF, 10 deg pitch
    assert (speed.command, speed.param1, speed.param2) == (178, 0.0, 22.0)  # airspeed
    last = mission.items[-1]
    assert (last.command, last.param3) == (17, 80.0)  # LOITER_UNLIM at WP_LOITER_RAD
    assert mission.takeoff_heading_deg is not None
    kinds = [leg.kind.value for leg in plane_plan.judged.legs]
    assert kinds[0] == "takeoff" and kinds[-1] == "loiter"
    # the climb-out ends where a plane climbing at 10.8 deg after a 60 m run reaches it
    climb_out = plane_plan.judged.legs[0]
    up = climb_out.end_alt_m - mission.home.alt_amsl_m
    assert climb_out.horizontal_m == pytest.approx(60 + up / math.tan(math.radians(
        math.degrees(math.atan(5 / (22 * 1.193))))), rel=1e-3)


def test_fly_of_a_plane_mission_is_no_longer_refused_by_its_airframe(plane_plan, tmp_path,
                                                                      capsys):
    path = tmp_path / "plane.plan"
    save_mission(plane_plan.mission, path)
    code = main(["--quiet", "upload", str(path), "--connect", "udpout:127.0.0.1:9",
                 "--timeout", "0.5"])
    err = capsys.readouterr().err.strip()
    assert code != 2, err  # it tried to reach a vehicle (there is none): not refused


def test_a_plane_rtl_over_the_hills_is_refused_naming_its_way_home():
    # up the valley, then RTL: home at RTL_ALTITUDE 100 m, straight over the valley's side
    result = PlannerService().plan(parse_request({
        "route": {"start": {"lat": 46.117, "lon": -29.93373, "alt_m": 40},
                  "goal": {"lat": 46.11256, "lon": -29.91541, "alt_m": 60}},
        "planner": {"seed": 1}, "mission": {"vehicle": "plane", "finish": "rtl"}}))
    assert not result.feasible
    assert result.reason.startswith("as written: return leg")
    assert "RTL flies straight home" in result.reason
    kinds = [leg.kind.value for leg in result.judged.legs]
    assert kinds[-2:] == ["return", "loiter"]  # home, then the circle over it


@pytest.mark.parametrize("suffix", [".plan", ".waypoints"])
def test_a_plane_mission_round_trips_through_the_files_other_ground_stations_open(
        plane_plan, tmp_path, suffix):
    from gcs_planner.mission import load_mission

    path = tmp_path / f"plane{suffix}"
    save_mission(plane_plan.mission, path)
    back = load_mission(path)
    items = plane_plan.mission.items
    if suffix == ".waypoints":  # Mission Planner's files hold NaN ("unchanged") as 0
        items = tuple(dataclasses.replace(i, param4=0.0) if math.isnan(i.param4) else i
                      for i in items)
    assert back.items == items  # the proven items, as QGC and Mission Planner upload them
    if suffix == ".plan":  # QGC's vehicleType 1 (fixed wing): it plans and flies it as a plane
        assert json.loads(path.read_text())["mission"]["vehicleType"] == 1
        assert back.vehicle_type == 1


def test_a_takeoff_heading_into_a_cliff_is_refused_naming_the_heading(tmp_path):
    dem = _cliff(tmp_path)  # the plateau begins 220 m east of the start
    path = tmp_path / "east.toml"
    path.write_text(f'[terrain]\ndem = "{dem.name}"\n[route]\n'
                    'start = { lat = 0.01, lon = 0.008, heading_deg = 90 }\n'
                    'goal = { lat = 0.019, lon = 0.002 }\n' + PLANE)
    with pytest.raises(InputError) as err:
        PlannerService().plan(load_request(path))
    assert err.value.field == "route.start.heading_deg"
    assert "no clear climb-out" in str(err.value) and "heading 90 deg" in str(err.value)
