"""Issue 23: a request's zones are read, a start inside one is refused in one line, the
planner routes around a keep-out zone across the route, and every flown leg is judged
against every zone exactly: a mission that crosses one is refused naming it, one that keeps
the margin reports each leg's distance in plan --json."""

from __future__ import annotations

import json
import math

import pytest

from gcs_planner.airspace.model import Circle
from gcs_planner.app import PlannerService
from gcs_planner.cli import main
from gcs_planner.errors import InputError
from gcs_planner.request import parse_request

ROUTE = {"start": {"lat": 46.117, "lon": -29.93373, "alt_m": 40},
         "goal": {"lat": 46.11256, "lon": -29.91541, "alt_m": 40}}
PLANNER = {"iterations": 150, "seed": 2}


def _request(zones, **airspace):
    return parse_request({"route": ROUTE, "planner": PLANNER, "zones": zones,
                          "airspace": airspace, "mission": {"speed_m_s": 12}})


def _distance_m(lat, lon, lat0, lon0):
    """Independent flat-earth distance (metres) for the test's own checks."""
    north = math.radians(lat - lat0) * 6_371_000.0
    east = math.radians(lon - lon0) * 6_371_000.0 * math.cos(math.radians(lat0))
    return math.hypot(north, east)


def test_a_keep_out_circle_across_the_route_is_flown_around_keeping_the_margin():
    mid = ((ROUTE["start"]["lat"] + ROUTE["goal"]["lat"]) / 2,
           (ROUTE["start"]["lon"] + ROUTE["goal"]["lon"]) / 2)
    result = PlannerService().plan(_request(
        [{"name": "airfield", "circle": {"lat": mid[0], "lon": mid[1], "radius_m": 200}}],
        margin_m=25))
    assert result.feasible, result.reason
    assert min(d.horizontal_m for d in result.zones) >= 25.0
    # round it, not over it: some leg passes within 100 m of the edge, beside the centre
    assert min(d.horizontal_m for d in result.zones) < 100.0


def test_a_zone_beside_the_route_is_kept_and_reported_per_leg(tmp_path, capsys):
    far = {"name": "village", "circle": {"lat": 46.125, "lon": -29.925, "radius_m": 150}}
    path = tmp_path / "zones.toml"
    path.write_text(
        '[route]\nstart = { lat = 46.117, lon = -29.93373, alt_m = 40 }\n'
        'goal = { lat = 46.11256, lon = -29.91541, alt_m = 40 }\n'
        '[planner]\niterations = 150\nseed = 2\n[mission]\nspeed_m_s = 12\n'
        '[airspace]\nmargin_m = 25\n[[zones]]\nname = "village"\n'
        'circle = { lat = 46.125, lon = -29.925, radius_m = 150 }\n')
    assert main(["--quiet", "plan", str(path), "--out", str(tmp_path / "z.waypoints"),
                 "--plan-json", str(tmp_path / "z.plan"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # the zone travels with the mission as its geofence, as QGC writes one
    fence = json.loads((tmp_path / "z.plan").read_text())["geoFence"]
    assert fence["circles"] == [{"version": 1, "inclusion": False,
                                 "circle": {"center": [46.125, -29.925], "radius": 150.0}}]
    assert fence["polygons"] == []
    rows = out["zones"]
    assert rows and {r["zone"] for r in rows} == {"village"}
    assert all(r["ok"] and r["horizontal_m"] >= 25 for r in rows)
    # independently: the path's legs sampled every ~1 m come as close to the circle as the
    # least distance reported, and no closer
    centre = (far["circle"]["lat"], far["circle"]["lon"])
    least = min(r["horizontal_m"] for r in rows)
    sampled = math.inf
    for a, b in zip(out["path"][:-1], out["path"][1:], strict=True):
        steps = max(2, int(_distance_m(a[0], a[1], b[0], b[1])))
        for k in range(steps + 1):
            t = k / steps
            lat, lon = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
            sampled = min(sampled, _distance_m(lat, lon, *centre) - 150.0)
    assert least <= sampled + 0.5  # the exact minimum is no higher than any sample
    assert sampled - least <= 2.0  # and the samples find it (1 m steps, flat-earth test)


@pytest.mark.parametrize("key, zone", [
    ("start", {"name": "pad", "circle": {"lat": 46.117, "lon": -29.93373, "radius_m": 50}}),
    ("goal", {"name": "site", "keep": "in",
              "circle": {"lat": 46.117, "lon": -29.93373, "radius_m": 500}}),
])
def test_an_end_inside_a_keep_out_zone_or_outside_the_keep_in_one_is_refused(key, zone):
    with pytest.raises(InputError) as err:
        _request([zone])
    assert err.value.field == f"route.{key}" and repr(zone["name"]) in err.value.message


def test_every_vehicle_of_a_fleet_keeps_to_the_shared_zones():
    from gcs_planner.app import FleetService
    from gcs_planner.fleet.request import parse_fleet

    fleet = parse_fleet({
        "fleet": {"separation_m": 80, "vertical_separation_m": 25},
        "vehicles": [{"name": "a", "start": {"lat": 46.06, "lon": -29.94},
                      "goal": {"lat": 46.10, "lon": -29.90}},
                     {"name": "b", "start": {"lat": 46.10, "lon": -29.94},
                      "goal": {"lat": 46.06, "lon": -29.90}}],
        "planner": {"seed": 3},
        "airspace": {"margin_m": 30},
        "zones": [{"name": "crossing", "circle": {"lat": 46.08, "lon": -29.92,
                                                  "radius_m": 300}}]})
    plan = FleetService().plan(fleet)
    for result in plan.results:
        assert result.feasible, result.reason
        assert {d.zone for d in result.zones} == {"crossing"}
        assert min(d.horizontal_m for d in result.zones) >= 30.0
        assert result.mission.fence == fleet.vehicles[0].request.airspace.zones


def test_a_zone_with_a_low_ceiling_is_flown_over_and_one_with_a_floor_is_flown_round():
    mid = ((ROUTE["start"]["lat"] + ROUTE["goal"]["lat"]) / 2,
           (ROUTE["start"]["lon"] + ROUTE["goal"]["lon"]) / 2)
    circle = {"lat": mid[0], "lon": mid[1], "radius_m": 600}
    over = PlannerService().plan(_request(
        [{"name": "low", "circle": circle, "ceiling_m": 20, "alt_ref": "agl"}], margin_m=25))
    assert over.feasible, over.reason
    inside = [d for d in over.zones if d.horizontal_m < 0]
    assert inside and all(d.vertical_clear and d.ok for d in inside)  # across it, above it
    # from 30 m above ground up: under it would break the 30 m clearance, so round it
    round_ = PlannerService().plan(_request(
        [{"name": "high", "circle": circle, "floor_m": 30, "alt_ref": "agl"}], margin_m=25))
    assert round_.feasible, round_.reason
    assert min(d.horizontal_m for d in round_.zones) >= 25.0


def test_check_and_show_judge_a_file_against_zones_and_a_plan_against_its_geofence(
        tmp_path, capsys):
    from gcs_planner.terrain.default_tile import DEFAULT_TILE_PATH

    mid = ((ROUTE["start"]["lat"] + ROUTE["goal"]["lat"]) / 2,
           (ROUTE["start"]["lon"] + ROUTE["goal"]["lon"]) / 2)
    request = tmp_path / "z.toml"
    request.write_text(
        '[route]\nstart = { lat = 46.117, lon = -29.93373, alt_m = 40 }\n'
        'goal = { lat = 46.11256, lon = -29.91541, alt_m = 40 }\n[planner]\nseed = 2\n'
        f'[airspace]\nmargin_m = 25\n[[zones]]\nname = "airfield"\n'
        f'circle = {{ lat = {mid[0]}, lon = {mid[1]}, radius_m = 200 }}\n')
    files = (tmp_path / "z.waypoints", tmp_path / "z.plan")
    assert main(["--quiet", "plan", str(request), "--out", str(files[0]), "--plan-json",
                 str(files[1])]) == 0
    capsys.readouterr()
    dem = str(DEFAULT_TILE_PATH)
    # the .waypoints against the request's zones (its margin): safe, the zone reported
    assert main(["--quiet", "check", str(files[0]), "--dem", dem, "--zones", str(request),
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["verdict"] == "safe" and {z["zone"] for z in doc["zones"]} == {"airfield"}
    least = min(z["horizontal_m"] for z in doc["zones"])
    assert 25.0 <= least < 100.0
    # the .plan against its own geoFence, at a margin wider than the route keeps: unsafe
    assert main(["--quiet", "check", str(files[1]), "--dem", dem, "--zone-margin",
                 str(least + 10.0)]) == 1
    out, err = capsys.readouterr()
    assert "TOO CLOSE" in out and "keep-out zone 'fence 1'" in err
    assert len(err.strip().splitlines()) == 1
    assert main(["--quiet", "show", str(files[1]), "--dem", dem, "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)["zones"]
    assert min(z["horizontal_m"] for z in shown) == pytest.approx(least, abs=0.01)
    # zones need the ground: show --zones without --dem is refused
    assert main(["--quiet", "show", str(files[0]), "--zones", str(request)]) == 2


def test_plan_fence_writes_the_zones_as_a_fence_file_and_refuses_a_request_without(
        tmp_path, capsys):
    from gcs_planner.mission.fence_files import load_fence

    request = tmp_path / "z.toml"
    request.write_text(
        '[route]\nstart = { lat = 46.117, lon = -29.93373, alt_m = 40 }\n'
        'goal = { lat = 46.11256, lon = -29.91541, alt_m = 40 }\n[planner]\nseed = 2\n'
        '[[zones]]\nname = "village"\n'
        'circle = { lat = 46.125, lon = -29.925, radius_m = 150 }\n')
    fence = tmp_path / "z.fence"
    assert main(["--quiet", "plan", str(request), "--out", str(tmp_path / "z.waypoints"),
                 "--fence", str(fence)]) == 0
    zones = load_fence(fence)
    assert [z.shape for z in zones] == [Circle(46.125, -29.925, 150.0)]
    bare = tmp_path / "bare.toml"
    bare.write_text(request.read_text().split("[[zones]]")[0])
    capsys.readouterr()
    assert main(["--quiet", "plan", str(bare), "--out", str(tmp_path / "b.waypoints"),
                 "--fence", str(tmp_path / "b.fence")]) == 2
    err = capsys.readouterr().err
    assert "--fence" in err and "no zones" in err
    assert not (tmp_path / "b.waypoints").exists() and not (tmp_path / "b.fence").exists()
