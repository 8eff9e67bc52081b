"""``fly --track`` on our simulator, the page opened in a real headless Chromium with the
network off: it loads nothing but itself, logs no error, draws the flown track over the
plan, and its lowest AGL is the flight outcome's; a flight that ends badly (the link lost)
still writes its track, with the error as the outcome."""

from __future__ import annotations

import json
import threading
import time

import pytest

from gcs_planner.cli import main

pytestmark = pytest.mark.browser

ROUTE = """
[route]
start = { lat = 46.06, lon = -29.94, alt_m = 40 }
goal = { lat = 46.10, lon = -29.90, alt_m = 40 }
[planner]
iterations = 120
"""
OFFLINE = ("file:", "data:")


def fast_sim(sim_udp, speedup=400.0):
    """An ArduPilot-profile simulator at the route's start, its ground our DEM."""
    from gcs_planner.link.sim import ARDUPILOT
    from gcs_planner.mission import Home
    from gcs_planner.terrain.default_tile import default_dem

    fast = ARDUPILOT.with_timing(rerequest_s=0.02, abort_s=1.0)
    home = Home.from_deg(46.06, -29.94, round(default_dem().height_at(46.06, -29.94), 2))
    return sim_udp(fast, speedup=speedup, position_s=0.05, home=home, terrain=default_dem())


def assert_offline_and_clean(opened):
    assert opened.failed == []
    assert [url for url in opened.requested if not url.startswith(OFFLINE)] == []
    assert [e for e in opened.console if e["level"] in ("SEVERE", "WARNING")] == []


def wait_track(chrome):
    from selenium.webdriver.support.ui import WebDriverWait

    WebDriverWait(chrome, 10).until(
        lambda d: d.execute_script("return document.body.dataset.trackReady") == "1")


def test_the_flown_track_page_shows_the_outcomes_lowest_agl_offline(chrome, open_page,
                                                                    tmp_path, capsys, sim_udp):
    _, _, connection = fast_sim(sim_udp)
    (tmp_path / "req.toml").write_text(ROUTE)
    track = tmp_path / "track.html"
    code = main(["--quiet", "fly", str(tmp_path / "req.toml"), "--connect", connection,
                 "--track", str(track), "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    flight = json.loads(out.out)["flight"]
    assert f"wrote {track}" in out.err
    opened = open_page(track)
    wait_track(chrome)
    opened.console += chrome.get_log("browser")
    assert_offline_and_clean(opened)
    low = chrome.find_element("id", "track-lowest-agl")
    assert float(low.get_attribute("data-value")) == flight["min_agl_m"]
    assert low.text == f"{flight['min_agl_m']:.2f}"
    lines = chrome.find_elements("css selector", "path.track-line")
    assert len(lines) >= 2 and all(len(line.get_attribute("d")) > 5 for line in lines)
    colours = {line.get_attribute("stroke") for line in lines}
    assert len(colours) >= 2  # the climb and the cruise are in different bands
    assert chrome.execute_script("return JSON.parse(document.getElementById('extra-track')"
                                 ".textContent).lat.length") == flight["positions"]
    assert chrome.find_element("id", "track-reached").text == str(len(flight["reached"]))
    assert "flown to the end" in chrome.find_element("id", "track-outcome").text
    assert chrome.find_elements("css selector", ".track-low-icon")
    assert chrome.find_elements("css selector", "path.leg-line")  # the plan beneath
    deviation = float(chrome.find_element("id", "track-deviation").get_attribute("data-value"))
    assert 0.0 <= deviation < 200.0  # the simulator follows the plan


def test_a_flight_that_loses_its_link_still_writes_its_track(chrome, open_page, tmp_path,
                                                             capsys, sim_udp):
    vehicle, server, connection = fast_sim(sim_udp, speedup=30.0)
    (tmp_path / "req.toml").write_text(ROUTE)
    track = tmp_path / "track.html"

    def cut_the_link() -> None:  # once the vehicle is on its way: it goes silent
        end = time.monotonic() + 60
        while len(vehicle.reached) < 2 and time.monotonic() < end:
            time.sleep(0.05)
        server.stop()

    cutter = threading.Thread(target=cut_the_link, daemon=True)
    cutter.start()
    code = main(["--quiet", "fly", str(tmp_path / "req.toml"), "--connect", connection,
                 "--track", str(track)])
    cutter.join(timeout=5)
    err = capsys.readouterr().err
    assert code == 1
    line = [x for x in err.splitlines() if "LINK_LOST" in x or "silent" in x]
    assert line, err
    open_page(track)
    wait_track(chrome)
    outcome = chrome.find_element("id", "track-outcome")
    assert outcome.get_attribute("class") == "bad" and "LINK_LOST" in outcome.text
    lines = chrome.find_elements("css selector", "path.track-line")
    assert lines and all(len(x.get_attribute("d")) > 5 for x in lines)
    reached = int(chrome.find_element("id", "track-reached").text)
    assert reached >= 2
    assert [e for e in chrome.get_log("browser") if e["level"] == "SEVERE"] == []
