"""The offline map page: what it embeds is the judged mission (item count, the plan's lowest
clearance, zones, rally points), it names no address it could fetch but a --tiles one, and a
large mission over a whole tile stays small."""

from __future__ import annotations

import dataclasses
import json
import re
import zlib

import numpy as np
import pytest
from mission_samples import ridge_heights, ridge_mission

from gcs_planner.airspace.model import Circle, Keep, Polygon, Zone
from gcs_planner.app import PlannerService, load_request
from gcs_planner.app.files import check
from gcs_planner.app.map import file_view, page_html, plan_view, write_page
from gcs_planner.app.plan import demo_request_path
from gcs_planner.app.serialize import plan_json
from gcs_planner.cli import main
from gcs_planner.errors import InputError
from gcs_planner.mapview import MapView, page_data
from gcs_planner.mapview.assets import ALLOWED_URLS
from gcs_planner.mapview.shade import shade
from gcs_planner.mission import BuildOptions, Finish, build_mission
from gcs_planner.mission.fence import RallyPoint
from gcs_planner.mission.files import save_mission
from gcs_planner.mission.legs import ClearanceLimit, judge
from gcs_planner.mission.model import Home
from gcs_planner.mission.track import mission_legs
from gcs_planner.terrain.dem import Dem
from gcs_planner.terrain.srtm import write_hgt

URL = re.compile(r"https?://[^\s\"'<>)\\]+")
TILES = "https://tile.example.org/{z}/{x}/{y}.png"


def embedded(page: str) -> dict:
    """The data the page's script draws."""
    found = re.search(r"<script type='application/json' id='map-data'>(.*?)</script>", page,
                      re.DOTALL)
    assert found is not None
    return json.loads(found.group(1).replace("<\\/", "</"))


def shown_lowest(page: str) -> tuple[str, str]:
    found = re.search(r"id='lowest-clearance' data-value='([^']*)'>([^<]*)<", page)
    assert found is not None
    return found.group(1), found.group(2)


@pytest.fixture(scope="module")
def demo():
    return PlannerService().plan(load_request(demo_request_path()))


def test_a_plans_page_shows_its_items_and_the_lowest_clearance_of_plan_json(demo):
    page = page_html(plan_view(demo))
    data = embedded(page)
    assert len(data["items"]) == len(demo.mission.items) == 26
    low = plan_json(demo)["min_clearance_m"]
    assert data["lowest"]["clearance_m"] == low == demo.min_clearance_m
    exact, text = shown_lowest(page)
    assert float(exact) == low and text == f"{np.floor(low * 100) / 100:.2f}"
    assert data["lowest"]["leg"] == demo.lowest_leg.index
    assert (data["lowest"]["lat"], data["lowest"]["lon"]) == (demo.lowest_leg.min_lat,
                                                              demo.lowest_leg.min_lon)
    assert data["title"] == "demo" and data["dem"] == demo.terrain_name
    # every flown leg drawn from where it starts to where it ends, the profile over them
    assert [leg["leg"] for leg in data["legs"]] == [leg.index for leg in demo.legs]
    assert all(leg["start"] and leg["end"] for leg in data["legs"])
    profile = data["profile"]
    assert len(profile["d"]) == len(profile["c"]) == len(profile["lat"]) > 100
    assert np.all(np.diff(profile["d"]) >= 0)
    assert min(c for c in profile["c"] if c is not None) == pytest.approx(low, abs=0.01)
    assert data["base"]["uri"].startswith("data:image/png;base64,")


def test_the_page_names_no_address_but_the_tiles_it_was_given(demo):
    offline = page_html(plan_view(demo))
    assert set(URL.findall(offline)) == set(ALLOWED_URLS)
    assert "images/" not in offline and "@import" not in offline
    online = page_html(plan_view(demo, tiles=TILES))
    assert set(URL.findall(online)) == {*ALLOWED_URLS, TILES}
    assert embedded(online)["tiles"] == TILES
    with pytest.raises(InputError, match=r"\{z\}, \{x\} and \{y\}"):
        page_html(plan_view(demo, tiles="ftp://tiles.example.org/{z}/{x}/{y}.png"))


def test_an_item_shows_its_command_frame_heights_and_the_clearance_of_the_leg_to_it(demo):
    data = embedded(page_html(plan_view(demo)))
    by_seq = {item["seq"]: item for item in data["items"]}
    leg = demo.legs[3]  # a route leg
    item = by_seq[leg.to_seq]
    assert item["name"] == "NAV_WAYPOINT" and item["frame"] == 0
    assert item["clearance"] == round(leg.min_clearance_m, 2)
    assert item["amsl"] == pytest.approx(leg.end_alt_m, abs=0.01)
    ground = demo.terrain.height_at(item["lat"], item["lon"])
    assert item["agl"] == pytest.approx(leg.end_alt_m - ground, abs=0.01)


def ridge_plan_file(tmp_path):
    """A .plan across the ridge cell with a keep-out circle, a keep-in polygon and two
    rally points, and the cell as an SRTM file."""
    zones = (Zone("tower", Keep.OUT, Circle(46.52, 6.52, 150.0)),
             Zone("area", Keep.IN, Polygon(((46.45, 6.45), (46.45, 6.62), (46.56, 6.62),
                                            (46.56, 6.45)))))
    rally = (RallyPoint(46.51, 6.51, 80.0), RallyPoint(46.49, 6.55, 120.0))
    mission = dataclasses.replace(ridge_mission(), fence=zones, rally=rally)
    path = tmp_path / "ridge.plan"
    save_mission(mission, path)
    return path, write_hgt(ridge_heights(), tmp_path, 46, 6)


def test_a_files_page_has_checks_clearance_its_fence_and_its_rally_points(tmp_path):
    path, dem = ridge_plan_file(tmp_path)
    view = file_view(path, dem=dem, clearance_m=30.0)
    data = embedded(page_html(view))
    checked = check(path, dem, clearance_m=30.0)
    assert data["lowest"]["clearance_m"] == checked.judged.min_clearance_m
    assert data["required_m"] == 30.0 and data["verdict"] == checked.verdict.value
    zones = {z["keep"]: z for z in data["zones"]}  # a .plan keeps no names
    assert len(data["zones"]) == 2 and set(zones) == {"in", "out"}
    assert zones["out"]["circle"] == {"lat": 46.52, "lon": 6.52, "radius_m": 150.0}
    assert [list(v) for v in zones["in"]["polygon"]] == [
        [46.45, 6.45], [46.45, 6.62], [46.56, 6.62], [46.56, 6.45]]
    assert [(r["lat"], r["lon"], r["relative"]) for r in data["rally"]] == [
        (46.51, 6.51, True), (46.49, 6.55, True)]
    assert data["dem"] == dem.name and data["title"] == "ridge.plan"


def test_without_a_dem_the_page_shows_the_items_and_track_alone(tmp_path):
    path, _ = ridge_plan_file(tmp_path)
    data = embedded(page_html(file_view(path)))
    assert data["base"] is None and data["lowest"] is None and data["legs"] == []
    assert data["profile"]["d"] == [] and len(data["path"]) >= 2
    assert all(item["agl"] is None for item in data["items"])


def test_map_writes_the_page_and_a_bad_output_writes_nothing(tmp_path, capsys):
    path, dem = ridge_plan_file(tmp_path)
    out = tmp_path / "ridge.html"
    assert main(["map", str(path), "--dem", str(dem), "--out", str(out)]) == 0
    assert embedded(out.read_text(encoding="utf-8"))["items"]
    assert f"wrote {out}" in capsys.readouterr().out
    bad = tmp_path / "ridge.png"
    assert main(["map", str(path), "--dem", str(dem), "--out", str(bad)]) == 2
    assert "--out writes .html or .htm" in capsys.readouterr().err and not bad.exists()
    assert main(["map", str(path), "--out", str(tmp_path / "t.html"), "--tiles",
                 "tiles.example.org"]) == 2
    assert not (tmp_path / "t.html").exists()


def test_the_base_layer_is_a_png_of_the_shaded_ground_over_its_bounds():
    dem = Dem(ridge_heights(), lat0=47.0, lon0=6.0, dlat=1 / 1200, dlon=1 / 1200)
    box = dataclasses.replace(dem.bounds, south=46.4, north=46.6, west=6.4, east=6.7)
    shaded = shade(dem, box)
    png = shaded.png
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = np.frombuffer(png[16:24], dtype=">u4")
    assert (width, height) == (shaded.width, shaded.height)
    assert max(width, height) <= 1500 and width > height  # 0.3 deg wide, 0.2 deg tall
    raw = np.frombuffer(zlib.decompress(png[41:-12]), dtype=np.uint8)
    rows = raw.reshape(height, 1 + 3 * width)
    assert np.all(rows[:, 0] == 2)  # the Up filter
    rgb = np.cumsum(rows[:, 1:].astype(np.int64), axis=0) % 256
    ridge = int(round((6.53 - 6.4) / 0.3 * width))
    assert rgb[:, ridge].std() < 1.0  # a north-south ridge: each column one colour
    assert rgb[height // 2].std() > 5.0  # lit and dark flanks across it
    assert shaded.low_m == 400.0 and shaded.high_m == pytest.approx(650.0, abs=2.0)


def test_a_300_item_mission_over_a_whole_rough_tile_stays_under_5_mb():
    rng = np.random.default_rng(7)
    side = 3601  # 1" posts over one degree
    x = np.linspace(0.0, 1.0, side)
    heights = (900.0 + 400.0 * np.sin(9 * x)[None, :] * np.cos(7 * x)[:, None]
               + rng.normal(0.0, 15.0, (side, side)))  # rough, hard to compress
    dem = Dem(heights, lat0=47.0, lon0=6.0, dlat=1 / 3600, dlon=1 / 3600)
    t = np.linspace(0.0, 1.0, 296)
    nodes = np.column_stack([46.02 + 0.96 * t, 6.02 + 0.96 * (np.sin(40 * t) + 1) / 2,
                             np.full(t.size, 3000.0)])
    mission = build_mission(nodes, Home.from_deg(46.02, 6.5, float(dem.height_at(46.02, 6.5))),
                            BuildOptions(takeoff_alt_m=50.0, finish=Finish.RTL))
    assert len(mission.items) >= 298
    legs = mission_legs(mission, dem)
    page = page_html(MapView("big", mission, judge(legs, ClearanceLimit(30.0)), dem,
                             "N46E006.tif"))
    data = embedded(page)
    assert len(data["items"]) == len(mission.items)
    assert max(data["base"]["bounds"][1][0] - data["base"]["bounds"][0][0], 0) > 0.9
    assert len(page.encode("utf-8")) < 5_000_000


def test_write_page_checks_the_output_first(demo, tmp_path):
    with pytest.raises(InputError, match="--html writes .html or .htm"):
        write_page(plan_view(demo), tmp_path / "page.txt", field="--html")
    assert list(tmp_path.iterdir()) == []
    out = write_page(plan_view(demo), tmp_path / "page.html")
    assert page_data(plan_view(demo))["items"] == embedded(out.read_text("utf-8"))["items"]
