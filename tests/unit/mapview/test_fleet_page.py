"""A fleet's map page: its timed paths are the separation check's own (the pair minima
come back from them), each pair's two positions are where the check has them at its
closest, its figures are plan --json's, and the page's loiter, takeoff and landing
geometry is the mission's."""

from __future__ import annotations

import contextlib
import io
import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from gcs_planner.app import FleetService
from gcs_planner.app.map import fleet_view, page_html
from gcs_planner.cli import main
from gcs_planner.fleet.request import load_fleet
from gcs_planner.fleet.timing import fleet_frame
from gcs_planner.mapview import MapView, page_data
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.legs import ClearanceLimit, judge
from gcs_planner.mission.model import Home, Mission
from gcs_planner.planning.separation import Trajectory, closest_approach

FLEET = Path(__file__).resolve().parents[3] / "missions" / "fleet.toml"


def embedded(page: str) -> dict:
    found = re.search(r"<script type='application/json' id='map-data'>(.*?)</script>", page,
                      re.DOTALL)
    assert found is not None
    return json.loads(found.group(1).replace("<\\/", "</"))


def value_of(page: str, ident: str) -> float:
    found = re.search(rf"id='{re.escape(ident)}' data-value='([^']*)'", page)
    assert found is not None
    return float(found.group(1))


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """``plan fleet.toml --html --json`` in a copy's folder: the page, the JSON, and the
    same fleet planned by the library (deterministic: seed 1)."""
    folder = tmp_path_factory.mktemp("fleet")
    request = folder / "fleet.toml"
    shutil.copy(FLEET, request)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["plan", str(request), "--html", str(folder / "fleet.html"),
                     "--json", "-q"]) == 0
    page = (folder / "fleet.html").read_text(encoding="utf-8")
    return page, json.loads(out.getvalue()), FleetService().plan(load_fleet(request))


def test_the_pages_figures_are_plan_jsons(planned):
    page, plan, _ = planned
    data = embedded(page)
    assert [v["name"] for v in data["vehicles"]] == [v["name"] for v in plan["vehicles"]]
    for shown, vehicle in zip(data["vehicles"], plan["vehicles"], strict=True):
        result = vehicle["result"]
        assert shown["lowest"]["clearance_m"] == result["min_clearance_m"]
        assert value_of(page, f"clearance-{vehicle['name']}") == result["min_clearance_m"]
        assert shown["delay_s"] == vehicle["delay_s"]
        assert len(shown["items"]) == result["mission_items"]
        assert len(shown["legs"]) == len(result["legs"])
    lowest = min(v["result"]["min_clearance_m"] for v in plan["vehicles"])
    assert value_of(page, "lowest-clearance") == data["fleet"]["lowest_m"] == lowest
    pairs = data["fleet"]["pairs"]
    assert [(p["a"], p["b"], p["horizontal_m"], p["at_s"], p["vertical_m"])
            for p in pairs] == [(p["a"], p["b"], p["horizontal_m"], p["horizontal_s"],
                                 p["vertical_m"]) for p in plan["pairs"]]
    assert value_of(page, "least-separation") == min(p["horizontal_m"] for p in plan["pairs"])
    assert len(set(v["colour"] for v in data["vehicles"])) == len(pairs) == 3


def test_the_timed_paths_are_the_separation_checks_own(planned):
    """The pair minima computed again from the page's timed paths (rounded to 1e-7 deg,
    about a centimetre) are the schedule's."""
    page, plan, fleet = planned
    data = embedded(page)
    frame = fleet_frame([r.mission for r in fleet.results])
    paths = {}
    for v in data["vehicles"]:
        timed = v["timed"]
        lla = np.column_stack([timed["lat"], timed["lon"], timed["alt"]])
        paths[v["name"]] = Trajectory(np.array(timed["t"]), frame.to_enu(lla))
        assert timed["t"][0] == v["delay_s"]  # departs after its hold
        assert not v["ends_airborne"]  # fleet.toml's vehicles land
    for pair in plan["pairs"]:
        approach = closest_approach(paths[pair["a"]], paths[pair["b"]])
        assert approach is not None
        assert approach.horizontal.distance_m == pytest.approx(pair["horizontal_m"], abs=0.05)
        assert approach.horizontal.time_s == pytest.approx(pair["horizontal_s"], abs=0.05)


def test_each_pair_shows_both_positions_at_its_closest(planned):
    _, plan, fleet = planned
    view = fleet_view(fleet)
    frame = fleet_frame([r.mission for r in fleet.results])
    for shown, pair in zip(view.pairs, plan["pairs"], strict=True):
        a, b = frame.to_enu(np.array([shown.a_at, shown.b_at]))
        assert math.hypot(*(b - a)[:2]) == pytest.approx(pair["horizontal_m"], abs=1e-3)
        assert abs(b[2] - a[2]) == pytest.approx(pair["vertical_m"], abs=1e-3)
        middle = frame.to_geodetic((a + b) / 2)
        assert middle[:2] == pytest.approx(tuple(pair["horizontal_at"][:2]), abs=1e-9)
        assert middle[2] == pytest.approx(pair["horizontal_at"][2], abs=1e-6)
        assert shown.separated


def test_a_bad_page_name_costs_no_planning_and_writes_nothing(tmp_path, capsys):
    request = tmp_path / "fleet.toml"
    shutil.copy(FLEET, request)
    assert main(["plan", str(request), "--html", str(tmp_path / "fleet.png")]) == 2
    assert "--html writes .html or .htm" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fleet.toml"]


def _e7(deg: float) -> int:
    return int(round(deg * 1e7))


def test_takeoff_landing_approach_and_loiter_circles_at_their_radius():
    """A plane: a loiter at WP_LOITER_RAD (param3 0), one at its own 150 m, a landing
    sequence from DO_LAND_START; a copter's loiter holds over its point."""
    items = (MissionItem(0, 3, 22, z=50.0),
             MissionItem(1, 3, 16, x=_e7(46.51), y=_e7(6.50), z=100.0),
             MissionItem(2, 3, 18, param1=2, x=_e7(46.52), y=_e7(6.51), z=100.0),
             MissionItem(3, 3, 19, param1=30, param3=-150, x=_e7(46.52), y=_e7(6.53),
                         z=100.0),
             MissionItem(4, 3, 189),
             MissionItem(5, 3, 16, x=_e7(46.51), y=_e7(6.54), z=60.0),
             MissionItem(6, 3, 21, x=_e7(46.50), y=_e7(6.54), z=0.0))
    plane = Mission(items, Home.from_deg(46.50, 6.50, 400.0), vehicle_type=1)
    unjudged = judge((), ClearanceLimit(30.0))
    geometry = page_data(MapView("plane", plane, unjudged))["geometry"]
    assert [(c["seq"], c["name"], c["radius_m"]) for c in geometry["loiters"]] == [
        (3, "NAV_LOITER_TURNS", 80.0), (4, "NAV_LOITER_TIME", 150.0)]
    assert (geometry["takeoff"]["lat"], geometry["takeoff"]["lon"]) == (46.50, 6.50)  # home
    landing = geometry["landing"]
    assert (landing["seq"], landing["lat"], landing["lon"]) == (7, 46.50, 6.54)
    assert landing["approach"] == [[46.51, 6.54], [46.50, 6.54]]
    land = MissionItem(4, 3, 21, x=_e7(46.50), y=_e7(6.54), z=0.0)
    copter = Mission((*items[:4], land), Home.from_deg(46.50, 6.50, 400.0))
    geometry = page_data(MapView("copter", copter, unjudged))["geometry"]
    assert [c["radius_m"] for c in geometry["loiters"]] == [0.0, 150.0]
    assert geometry["landing"]["approach"] is None  # no DO_LAND_START
    page = page_html(MapView("plane", plane, unjudged))
    assert "loiter-circle" in page and "landing approach" in page
