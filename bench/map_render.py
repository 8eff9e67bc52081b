"""Map page bench: a 300-item mission over a whole 1-degree tile, and the 1 km2 survey of
bench/survey_planning.py (default tile, 80 m AGL: about 1100 photo footprints), each page's
size and the time headless Chromium takes to draw it (issue 25: under 5 MB, under 2 s).

The tile is /work/shared/terrain-samples/N44W072.hgt when present (SRTM1, 3601 posts a
side), else the embedded default tile; the mission zigzags across the whole degree at
300 m above the highest ground (nearly 300 items: takeoff, speed, waypoints, RTL), so the
hillshade covers the tile. The render time runs from ``driver.get`` to
``body[data-ready=1]`` (the page's script has drawn everything; a survey's page:
``body[data-survey=1]``, its layers drawn too), with the network off as in
tests/browser; the page is opened once to warm up, then ``--runs`` times (median).

    python bench/map_render.py [--runs 5] [--dem FILE]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

from gcs_planner.app.map import page_html
from gcs_planner.app.terrain import load_terrain
from gcs_planner.mapview import MapView
from gcs_planner.mission import BuildOptions, Finish, build_mission
from gcs_planner.mission.legs import ClearanceLimit, judge
from gcs_planner.mission.model import Home
from gcs_planner.mission.track import mission_legs
from gcs_planner.terrain.default_tile import DEFAULT_TILE_PATH
from gcs_planner.terrain.dem import Terrain

SAMPLE = Path("/work/shared/terrain-samples/N44W072.hgt")
GOAL_MB, GOAL_S = 5.0, 2.0
WAYPOINTS = 296  # + takeoff, speed change and RTL (and the builder's own): ~300 items


@contextmanager
def headless_chrome(width: int = 1280, height: int = 900) -> Iterator[Any]:
    """Headless Chromium via selenium with the network off (tests/browser/conftest.py)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    binary = next((found for name in ("chromium", "chromium-browser", "google-chrome")
                   if (found := shutil.which(name))), None)
    driver = shutil.which("chromedriver")
    if binary is None or driver is None:
        raise SystemExit("needs the Debian packages chromium and chromium-driver")
    options = webdriver.ChromeOptions()
    options.binary_location = binary
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu",
                f"--window-size={width},{height}", "--hide-scrollbars",
                "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE 127.0.0.1",
                "--proxy-server=http://127.0.0.1:9", "--proxy-bypass-list=<-loopback>",
                "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync"):
        options.add_argument(arg)
    browser = webdriver.Chrome(service=Service(driver), options=options)
    try:
        yield browser
    finally:
        browser.quit()


def open_drawn(browser: Any, page: Path, timeout_s: float = 30.0, ready: str = "ready"
               ) -> float:
    """Seconds from ``get`` until the page's script set ``body[data-READY=1]``."""
    from selenium.webdriver.support.ui import WebDriverWait

    browser.get("about:blank")
    started = time.perf_counter()
    browser.get(page.resolve().as_uri())
    WebDriverWait(browser, timeout_s, poll_frequency=0.01).until(
        lambda d: d.execute_script(f"return document.body.dataset.{ready}") == "1")
    return time.perf_counter() - started


def big_view(dem: Path) -> MapView:
    """The 300-item zigzag across the whole tile, judged over it."""
    terrain: Terrain | None = load_terrain(dem)
    assert terrain is not None
    box = terrain.bounds
    t = np.linspace(0.0, 1.0, WAYPOINTS)
    lat = box.south + (box.north - box.south) * (0.02 + 0.96 * t)
    lon = box.west + (box.east - box.west) * (0.02 + 0.96 * (np.sin(40 * t) + 1) / 2)
    top = float(np.nanmax(terrain.height(lat, lon))) + 300.0
    nodes = np.column_stack([lat, lon, np.full(t.size, top)])
    home_lat, home_lon = float(lat[0]), float(lon[0])
    home = Home.from_deg(home_lat, home_lon, float(terrain.height_at(home_lat, home_lon)))
    mission = build_mission(nodes, home, BuildOptions(takeoff_alt_m=50.0, finish=Finish.RTL))
    legs = mission_legs(mission, terrain)
    return MapView("bench-300", mission, judge(legs, ClearanceLimit(30.0)), terrain, dem.name)


def survey_view() -> MapView:
    """bench/survey_planning.py's 1 km2 survey on the default tile, planned whole."""
    from gcs_planner.app import PlannerService
    from gcs_planner.app.map import plan_view
    from gcs_planner.request import parse_request

    lat, lon, side = 46.080, -29.950, 1000.0
    dlat, dlon = side / 111_132.0, side / (111_320.0 * np.cos(np.radians(lat)))
    request = parse_request({"survey": {
        "polygon": [[lat, lon], [lat, lon + dlon], [lat + dlat, lon + dlon * 1.05],
                    [lat + dlat, lon]], "agl_m": 80,
        "camera": {"sensor_w_mm": 13.2, "sensor_h_mm": 8.8, "focal_mm": 8.8,
                   "image_w_px": 5472, "image_h_px": 3648}}})
    return plan_view(PlannerService().plan(request))


def _measure(browser: Any, view: MapView, folder: Path, runs: int, ready: str
             ) -> tuple[float, float, list[float]]:
    """Page MB, build s and the render times of ``runs`` opens (after one warm-up)."""
    started = time.perf_counter()
    html = page_html(view)
    build_s = time.perf_counter() - started
    page = folder / f"{view.title}.html"
    page.write_text(html, encoding="utf-8")
    open_drawn(browser, page, ready=ready)  # warm-up: Chromium's start-up is not the page's
    return (page.stat().st_size / 1e6, build_s,
            [open_drawn(browser, page, ready=ready) for _ in range(runs)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--dem", type=Path,
                        default=SAMPLE if SAMPLE.exists() else DEFAULT_TILE_PATH)
    args = parser.parse_args()
    started = time.perf_counter()
    view = big_view(args.dem)
    judged_s = time.perf_counter() - started
    survey = survey_view()
    assert survey.survey is not None
    table = Table(title=f"Map pages, render median of {args.runs}")
    for column in ("page", "items", "legs", "photos", "page MB", "goal MB", "build s",
                   "render s", "min s", "max s", "goal s", "ok"):
        table.add_column(column, justify="right")
    with tempfile.TemporaryDirectory() as folder, headless_chrome() as browser:
        for name, shown, ready in ((f"{view.title} over {view.dem_name}", view, "ready"),
                                   (f"survey 1 km2 over {survey.dem_name}", survey, "survey")):
            size_mb, build_s, times = _measure(browser, shown, Path(folder), args.runs, ready)
            render_s = statistics.median(times)
            ok = size_mb < GOAL_MB and render_s < GOAL_S
            photos = "-" if shown.survey is None else str(shown.survey.photo_count)
            table.add_row(name, str(len(shown.mission.items)), str(len(shown.judged.legs)),
                          photos, f"{size_mb:.2f}", f"{GOAL_MB:g}", f"{build_s:.2f}",
                          f"{render_s:.3f}", f"{min(times):.3f}", f"{max(times):.3f}",
                          f"{GOAL_S:g}", "yes" if ok else "NO")
    console = Console(width=150)
    console.print(table)
    console.print(f"(judging the 300 items over the tile: {judged_s:.1f} s, not part of the "
                  "page)")


if __name__ == "__main__":
    main()
