"""``fly --map`` on our simulator, the served page opened in a real headless Chromium with
the network off (127.0.0.1 only): the vehicle's marker and trail move while it flies, the
readout shows its mode, armed and altitude, nothing is fetched from elsewhere, nothing
fails, no console error, and the page hears the end when the flight is over."""

from __future__ import annotations

import json
import socket
import time

import pytest

from gcs_planner.cli import main
from gcs_planner.testing.background import BackgroundCall

pytestmark = pytest.mark.browser

ROUTE = """
[route]
start = { lat = 46.06, lon = -29.94, alt_m = 40 }
goal = { lat = 46.10, lon = -29.90, alt_m = 40 }
[planner]
iterations = 120
"""


def free_tcp_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def wait_listening(port: int, flying: BackgroundCall, timeout_s: float = 90.0) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        assert flying.is_alive() or flying.error is None, flying.error
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            return
        except OSError:
            time.sleep(0.1)
    raise AssertionError(f"nothing listened on {port} within {timeout_s} s")


def test_the_live_page_moves_the_vehicle_while_our_simulator_flies(live_chrome, tmp_path,
                                                                   capsys, sim_udp):
    from selenium.webdriver.support.ui import WebDriverWait

    from gcs_planner.link.sim import ARDUPILOT
    from gcs_planner.mission import Home
    from gcs_planner.terrain.default_tile import default_dem

    chrome = live_chrome
    home = Home.from_deg(46.06, -29.94, round(default_dem().height_at(46.06, -29.94), 2))
    _, _, connection = sim_udp(ARDUPILOT.with_timing(rerequest_s=0.02, abort_s=1.0),
                               speedup=80.0, position_s=0.05, home=home, terrain=default_dem())
    (tmp_path / "req.toml").write_text(ROUTE)
    port = free_tcp_port()
    flying = BackgroundCall(lambda: main(["--quiet", "fly", str(tmp_path / "req.toml"),
                                          "--connect", connection, "--map-port", str(port),
                                          "--json"]))
    flying.start()
    try:
        wait_listening(port, flying)
        chrome.get_log("browser")
        chrome.get_log("performance")
        chrome.get(f"http://127.0.0.1:{port}/")
        wait = WebDriverWait(chrome, 60, poll_frequency=0.05)
        wait.until(lambda d: d.execute_script("return document.body.dataset.liveReady") == "1")
        assert chrome.find_elements("css selector", "path.leg-line")  # the plan beneath

        def where():
            box = chrome.find_element("id", "live-readout")
            lat, lon = box.get_attribute("data-lat"), box.get_attribute("data-lon")
            return None if lat is None else (float(lat), float(lon))

        wait.until(lambda d: where() is not None)
        seen = [where()]
        wait.until(lambda d: chrome.find_element("id", "live-armed").text == "ARMED")
        for _ in range(3):  # it moves, several times, while it flies
            wait.until(lambda d: where() != seen[-1])
            seen.append(where())
        assert len(set(seen)) == 4
        assert chrome.find_element("id", "live-mode").text == "AUTO"
        assert float(chrome.find_element("id", "live-amsl").text) > 0
        agl = chrome.find_element("id", "live-agl").text
        assert agl != "-" and float(agl) > -5  # over our DEM
        assert chrome.find_elements("css selector", ".live-icon")
        trail = chrome.find_element("css selector", "path.live-trail").get_attribute("d")
        assert trail.startswith("M") and "L" in trail  # drawn
        assert int(chrome.execute_script("return document.body.dataset.liveTrail")) >= 4
        updates = int(chrome.execute_script("return document.body.dataset.liveUpdates"))
        assert updates >= 4
        image = pytest.importorskip("PIL.Image")
        shot = tmp_path / "live.png"
        chrome.save_screenshot(str(shot))
        colours = image.open(shot).convert("RGB").getcolors(maxcolors=1 << 20)
        assert colours is not None and len(colours) > 200  # the map drawn, not blank
    finally:
        flying.join(timeout=300)
    assert not flying.is_alive() and flying.error is None and flying.result == 0
    out = capsys.readouterr()
    assert f"live map: http://127.0.0.1:{port}/" in out.err
    assert json.loads(out.out)["flight"]["landed"]
    WebDriverWait(chrome, 10).until(
        lambda d: d.execute_script("return document.body.dataset.liveEnded") == "1")
    console = chrome.get_log("browser")
    assert [e for e in console if e["level"] in ("SEVERE", "WARNING")] == []
    requested, failed = [], []
    for entry in chrome.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message["method"] == "Network.requestWillBeSent":
            requested.append(message["params"]["request"]["url"])
        elif message["method"] == "Network.loadingFailed":
            failed.append(message["params"].get("errorText", "failed"))
    assert failed == []
    ours = (f"http://127.0.0.1:{port}/", "data:")
    assert requested and [url for url in requested if not url.startswith(ours)] == []
    with pytest.raises(OSError):  # the server stopped with the flight
        socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
