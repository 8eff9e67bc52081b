"""The map pages in a real headless Chromium with the network off: they load nothing but
themselves, log no error, show plan --json's lowest clearance, draw the path and the profile,
link the two, and the screenshot is a picture, not one colour."""

from __future__ import annotations

import dataclasses
import io
import json
import math

import pytest

from gcs_planner.airspace.model import Circle, Keep, Polygon, Zone
from gcs_planner.app.plan import demo_request_path
from gcs_planner.cli import main
from gcs_planner.mission.fence import RallyPoint
from gcs_planner.mission.files import save_mission
from gcs_planner.mission.legs import clearance_text
from gcs_planner.terrain.srtm import write_hgt

pytestmark = pytest.mark.browser

OFFLINE = ("file:", "data:")


def planned_page(tmp_path, capsys):
    """``plan demo.toml --html`` and its ``--json``."""
    page = tmp_path / "demo.html"
    assert main(["plan", str(demo_request_path()), "--html", str(page), "--out",
                 str(tmp_path / "demo.waypoints"), "--json", "-q"]) == 0
    return page, json.loads(capsys.readouterr().out)


def assert_offline_and_clean(opened):
    assert opened.failed == []
    assert [url for url in opened.requested if not url.startswith(OFFLINE)] == []
    assert [e for e in opened.console if e["level"] in ("SEVERE", "WARNING")] == []


def test_the_plans_page_shows_plan_jsons_lowest_clearance_offline(chrome, open_page, tmp_path,
                                                                  capsys):
    page, plan = planned_page(tmp_path, capsys)
    opened = open_page(page)
    assert_offline_and_clean(opened)
    low = chrome.find_element("id", "lowest-clearance")
    assert float(low.get_attribute("data-value")) == plan["min_clearance_m"]
    assert low.text == clearance_text(plan["min_clearance_m"])
    legs = chrome.find_elements("css selector", "path.leg-line")
    assert len(legs) == len(plan["legs"])
    assert all(len(leg.get_attribute("d")) > 5 for leg in legs)
    assert chrome.find_elements("css selector", "#profile polyline")
    assert len(chrome.find_elements("css selector", ".wp-icon")) >= plan["mission_items"] - 1
    assert chrome.find_elements("css selector", ".low-icon")
    assert chrome.find_element("id", "title").text == "demo"
    assert chrome.find_element("id", "dem-name").text == plan["terrain"]
    image = pytest.importorskip("PIL.Image")
    shot = image.open(io.BytesIO(chrome.get_screenshot_as_png())).convert("RGB")
    colours = shot.getcolors(maxcolors=1 << 20)
    assert colours is not None and len(colours) > 200  # shaded ground, not a blank page
    assert max(count for count, _ in colours) < 0.5 * shot.width * shot.height


def test_the_profile_and_the_map_point_at_each_other(chrome, open_page, tmp_path, capsys):
    from selenium.webdriver import ActionChains

    page, plan = planned_page(tmp_path, capsys)
    open_page(page)
    profile = chrome.find_element("css selector", "#profile svg")
    ActionChains(chrome).move_to_element(profile).perform()  # the profile's middle
    assert chrome.find_elements("css selector", "path.highlight")  # shown on the map
    hovered = int(chrome.find_element("id", "profile").get_attribute("data-hover"))
    total = chrome.execute_script("return gcsMap.data.profile.d.length")
    assert 0.3 * total < hovered < 0.7 * total
    ActionChains(chrome).move_to_element(chrome.find_element("id", "title")).perform()
    assert not chrome.find_elements("css selector", "path.highlight")  # left: both cleared
    assert chrome.find_element("id", "profile").get_attribute("data-hover") is None
    # the longest route leg on the map: its middle is on it, between two item markers
    index = max(range(len(plan["legs"])), key=lambda i: plan["legs"][i]["horizontal_m"])
    chrome.execute_script("var leg = gcsMap.data.legs[arguments[0]];"
                          "gcsMap.map.fitBounds([leg.start, leg.end], {animate: false});", index)
    line = chrome.find_elements("css selector", "path.leg-line")[index]
    ActionChains(chrome).move_to_element(line).perform()
    hovered = int(chrome.find_element("id", "profile").get_attribute("data-hover"))
    leg = chrome.execute_script(f"return gcsMap.data.profile.leg[{hovered}]")
    assert leg == plan["legs"][index]["leg"]
    assert chrome.find_element("css selector", "#profile .cursor").get_attribute(
        "visibility") == "visible"


def test_a_files_page_draws_its_zones_and_rally_points(chrome, open_page, tmp_path, capsys):
    from mission_samples import ridge_heights, ridge_mission

    zones = (Zone("tower", Keep.OUT, Circle(46.52, 6.52, 150.0)),
             Zone("area", Keep.IN, Polygon(((46.45, 6.45), (46.45, 6.62), (46.56, 6.62),
                                            (46.56, 6.45)))))
    mission = dataclasses.replace(ridge_mission(), fence=zones,
                                  rally=(RallyPoint(46.51, 6.51, 80.0),))
    path = tmp_path / "ridge.plan"
    save_mission(mission, path)
    dem = write_hgt(ridge_heights(), tmp_path, 46, 6)
    page = tmp_path / "ridge.html"
    assert main(["map", str(path), "--dem", str(dem), "--out", str(page)]) == 0
    opened = open_page(page)
    assert_offline_and_clean(opened)
    assert len(chrome.find_elements("css selector", "path.zone-out")) == 1
    assert len(chrome.find_elements("css selector", "path.zone-in")) == 1
    assert len(chrome.find_elements("css selector", ".wp-icon.rally")) == 1
    assert "keep-out zone" in chrome.find_element("css selector", ".legend").text
    value = chrome.find_element("id", "lowest-clearance").get_attribute("data-value")
    assert math.isfinite(float(value))


def test_online_tiles_are_asked_for_only_when_named_and_the_check_sees_them_fail(
        chrome, open_page, tmp_path, capsys):
    """The network is off: a page given --tiles (and no DEM) asks for them, and fails."""
    from mission_samples import ridge_mission

    path = tmp_path / "ridge.waypoints"
    save_mission(ridge_mission(), path)
    page = tmp_path / "tiles.html"
    assert main(["map", str(path), "--out", str(page), "--tiles",
                 "https://tile.example.org/{z}/{x}/{y}.png"]) == 0
    opened = open_page(page)
    asked = [url for url in opened.requested if not url.startswith(OFFLINE)]
    assert asked and all(url.startswith("https://tile.example.org/") for url in asked)
    assert opened.failed  # refused: no tile came from the internet
