"""A survey's page in a real headless Chromium with the network off: it loads nothing but
itself, logs no error, draws every photo's footprint, every photo and every line (each
kind one SVG path: its subpaths are the shapes drawn), lets the footprints be toggled, shows
the figures of plan --json's survey block, and the screenshot is a picture."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from gcs_planner.cli import main

pytestmark = pytest.mark.browser

OFFLINE = ("file:", "data:")
SURVEY_TOML = Path(__file__).resolve().parents[2] / "missions" / "survey.toml"


@pytest.fixture
def survey_page(tmp_path, capsys):
    """``plan survey.toml --html`` and its ``--json``."""
    page = tmp_path / "survey.html"
    assert main(["plan", str(SURVEY_TOML), "--html", str(page), "--out",
                 str(tmp_path / "survey.waypoints"), "--json", "-q"]) == 0
    return page, json.loads(capsys.readouterr().out)


def _drawn(chrome, css: str) -> int:
    """How many subpaths the one path of ``css`` draws (0: not on the map)."""
    paths = chrome.find_elements("css selector", css)
    assert len(paths) <= 1
    return paths[0].get_attribute("d").count("M") if paths else 0


def _open(chrome, open_page, page):
    from selenium.webdriver.support.ui import WebDriverWait

    opened = open_page(page)
    WebDriverWait(chrome, 10).until(
        lambda d: d.execute_script("return document.body.dataset.survey") == "1")
    return opened


def test_the_survey_page_draws_every_footprint_and_shows_plan_jsons_figures(
        chrome, open_page, survey_page):
    page, plan = survey_page
    survey = plan["survey"]
    opened = _open(chrome, open_page, page)
    assert opened.failed == []
    assert [url for url in opened.requested if not url.startswith(OFFLINE)] == []
    assert [e for e in opened.console if e["level"] in ("SEVERE", "WARNING")] == []
    assert _drawn(chrome, "path.survey-footprints") == survey["photos"] == 305
    assert _drawn(chrome, "path.survey-photos") == survey["photos"]
    assert _drawn(chrome, "path.survey-lines") == survey["lines"] == 12
    assert _drawn(chrome, "path.survey-area") == 1
    assert len(chrome.find_elements("css selector", "path.leg-line")) == len(plan["legs"])

    def shown(name: str) -> tuple[float, str]:
        element = chrome.find_element("id", f"survey-{name}")
        return float(element.get_attribute("data-value")), element.text

    assert shown("lines") == (survey["lines"], "12")
    assert shown("photos") == (survey["photos"], "305")
    assert shown("spacing") == (survey["spacing_m"], f"{survey['spacing_m']:.1f}")
    assert shown("trigger") == (survey["trigger_distance_m"],
                                f"{survey['trigger_distance_m']:.1f}")
    assert shown("uncovered") == (survey["uncovered_m2"], "0.00")
    for which in ("min", "median", "max"):
        value = survey["gsd_cm"][which]
        assert shown(f"gsd-{which}") == (value, f"{value:.2f}")
    assert shown("front-overlap")[0] == survey["least_front_overlap_pct"]
    assert shown("side-overlap")[0] == survey["least_side_overlap_pct"]
    image = pytest.importorskip("PIL.Image")
    shot = image.open(io.BytesIO(chrome.get_screenshot_as_png())).convert("RGB")
    colours = shot.getcolors(maxcolors=1 << 20)
    assert colours is not None and len(colours) > 200  # shaded ground, not a blank page
    assert max(count for count, _ in colours) < 0.5 * shot.width * shot.height


def test_the_footprints_layer_can_be_hidden_and_shown_again(chrome, open_page, survey_page):
    page, plan = survey_page
    _open(chrome, open_page, page)
    boxes = chrome.find_elements("css selector", ".leaflet-control-layers-overlays label")
    toggle = next(b for b in boxes if "photo footprints (305)" in b.text)
    toggle.find_element("css selector", "input").click()
    assert _drawn(chrome, "path.survey-footprints") == 0
    assert _drawn(chrome, "path.survey-photos") == plan["survey"]["photos"]  # the others stay
    toggle.find_element("css selector", "input").click()
    assert _drawn(chrome, "path.survey-footprints") == plan["survey"]["photos"]
