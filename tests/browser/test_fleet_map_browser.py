"""The fleet's map page in a real headless Chromium with the network off: it loads nothing
but itself, logs no error, draws every vehicle's path, moves each vehicle along its timed
path with the slider, and shows plan --json's pair minima and clearances."""

from __future__ import annotations

import contextlib
import io
import json
import shutil
import time
from pathlib import Path

import pytest

from gcs_planner.cli import main
from gcs_planner.mission.legs import clearance_text

pytestmark = pytest.mark.browser

OFFLINE = ("file:", "data:")
FLEET = Path(__file__).resolve().parents[2] / "missions" / "fleet.toml"


@pytest.fixture(scope="module")
def fleet_page(tmp_path_factory):
    """``plan fleet.toml --html`` (its files in a copy's out/) and its ``--json``."""
    folder = tmp_path_factory.mktemp("fleet")
    request = folder / "fleet.toml"
    shutil.copy(FLEET, request)
    page = folder / "fleet.html"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["plan", str(request), "--html", str(page), "--json", "-q"]) == 0
    return page, json.loads(out.getvalue())


def assert_offline_and_clean(opened):
    assert opened.failed == []
    assert [url for url in opened.requested if not url.startswith(OFFLINE)] == []
    assert [e for e in opened.console if e["level"] in ("SEVERE", "WARNING")] == []


def marker_places(chrome):
    return chrome.execute_script(
        "return gcsMap.markers.map(function (m) { var p = m.getLatLng(); "
        "return [p.lat, p.lng]; })")


def slide_to(chrome, seconds):
    """Move the slider as a user does: set its value, fire its input event."""
    chrome.execute_script("var s = document.getElementById('time-slider'); s.value = "
                          "arguments[0]; s.dispatchEvent(new Event('input'));", seconds)


def test_every_vehicle_is_drawn_in_its_colour_offline_with_plan_jsons_figures(
        chrome, open_page, fleet_page):
    page, plan = fleet_page
    opened = open_page(page)
    assert_offline_and_clean(opened)
    names = [v["name"] for v in plan["vehicles"]]
    assert chrome.find_element("id", "title").text == plan["fleet"]
    colours = set()
    for k, vehicle in enumerate(plan["vehicles"]):
        legs = chrome.find_elements("css selector", f"path.leg-line.vehicle-{k}")
        assert len(legs) == len(vehicle["result"]["legs"])
        assert all(len(leg.get_attribute("d")) > 5 for leg in legs)
        colours |= {leg.get_attribute("stroke") for leg in legs}
        shown = chrome.find_element("id", f"clearance-{vehicle['name']}")
        low = vehicle["result"]["min_clearance_m"]
        assert float(shown.get_attribute("data-value")) == low
        assert shown.text == clearance_text(low)
    assert len(colours) == len(names)  # each its own (all its legs kept the clearance)
    lowest = min(v["result"]["min_clearance_m"] for v in plan["vehicles"])
    assert float(chrome.find_element("id", "lowest-clearance").get_attribute(
        "data-value")) == lowest
    shown = [float(e.get_attribute("data-value"))
             for e in chrome.find_elements("css selector", "#pairs .separation")]
    assert shown == [p["horizontal_m"] for p in plan["pairs"]]
    least = chrome.find_element("id", "least-separation")
    assert float(least.get_attribute("data-value")) == min(shown)
    assert len(chrome.find_elements("css selector", "path.pair-line")) == len(plan["pairs"])
    assert len(chrome.find_elements("css selector", "path.vehicle-marker")) == len(names)
    legend = chrome.find_element("css selector", ".legend").text
    assert all(name in legend for name in names) and "takeoff" in legend


def test_the_slider_moves_each_vehicle_along_its_timed_path(chrome, open_page, fleet_page):
    page, plan = fleet_page
    open_page(page)
    homes = [(v["result"]["path"][0][0], v["result"]["path"][0][1]) for v in plan["vehicles"]]
    start = marker_places(chrome)
    for (lat, lon), (home_lat, home_lon) in zip(start, homes, strict=True):
        assert lat == pytest.approx(home_lat, abs=1e-6)  # on the pad
        assert lon == pytest.approx(home_lon, abs=1e-6)
    drawn = [e.get_attribute("d") for e in
             chrome.find_elements("css selector", "path.vehicle-marker")]
    slide_to(chrome, 300)
    later = marker_places(chrome)
    assert all(a != b for a, b in zip(start, later, strict=True))  # all three flew on
    assert [e.get_attribute("d") for e in chrome.find_elements(
        "css selector", "path.vehicle-marker")] != drawn  # and the map shows it
    assert chrome.find_element("id", "time-slider").get_attribute("value") == "300"
    assert "300 s" in chrome.find_element("id", "time-readout").text
    # charlie waits on the pad for its hold, then leaves
    held = next(k for k, v in enumerate(plan["vehicles"]) if v["delay_s"] > 0)
    slide_to(chrome, plan["vehicles"][held]["delay_s"] / 2)
    assert marker_places(chrome)[held] == pytest.approx(list(homes[held]), abs=1e-6)
    assert "on the pad" in chrome.find_elements("css selector", "#vehicles .where")[held].text
    # play runs the clock on from where the slider is, and stops when clicked again
    from selenium.webdriver.support.ui import WebDriverWait

    chrome.find_element("id", "play").click()
    WebDriverWait(chrome, 5).until(lambda d: float(d.execute_script(
        "return document.body.dataset.time")) > plan["vehicles"][held]["delay_s"])
    chrome.find_element("id", "play").click()
    stopped = chrome.execute_script("return document.body.dataset.time")
    time.sleep(0.3)  # some 12 s of the schedule a third of a second while playing
    assert chrome.execute_script("return document.body.dataset.time") == stopped


def test_a_pairs_row_jumps_the_slider_to_its_closest_approach(chrome, open_page, fleet_page):
    page, plan = fleet_page
    open_page(page)
    closest = min(range(len(plan["pairs"])), key=lambda k: plan["pairs"][k]["horizontal_m"])
    pair = plan["pairs"][closest]
    chrome.find_elements("css selector", "#pairs tr.pair")[closest].click()
    assert float(chrome.execute_script("return document.body.dataset.time")) == \
        pytest.approx(pair["horizontal_s"], abs=1e-9)
    names = [v["name"] for v in plan["vehicles"]]
    places = marker_places(chrome)
    a, b = places[names.index(pair["a"])], places[names.index(pair["b"])]
    mid = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
    assert mid == pytest.approx(tuple(pair["horizontal_at"][:2]), abs=2e-6)  # about 20 cm
    image = pytest.importorskip("PIL.Image")
    shot = image.open(io.BytesIO(chrome.get_screenshot_as_png())).convert("RGB")
    colours = shot.getcolors(maxcolors=1 << 20)
    assert colours is not None and len(colours) > 200  # shaded ground, not a blank page
    assert max(count for count, _ in colours) < 0.5 * shot.width * shot.height
