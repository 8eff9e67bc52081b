"""Headless Chromium for the page tests, with the network off: every host name resolves to
nothing (``--host-resolver-rules``) and every proxied request goes to a closed port on
127.0.0.1, so a page that reached for the internet shows a failed request in the
performance log. Skips with the reason when selenium, chromium or chromedriver is absent."""

from __future__ import annotations

import json
import shutil
import socket
from dataclasses import dataclass, field
from pathlib import Path

import pytest

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
DRIVERS = ("chromedriver",)


def _closed_port() -> int:
    """A TCP port on 127.0.0.1 nothing listens on (bound, then let go)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def _first(names: tuple[str, ...]) -> str | None:
    return next((found for name in names if (found := shutil.which(name))), None)


@dataclass
class Opened:
    """What a page did when it loaded: console entries, the URLs it asked for, and those
    that failed."""

    console: list[dict] = field(default_factory=list)
    requested: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)


def _launch(*, loopback_direct: bool):
    """Headless Chromium with the network off. ``loopback_direct``: 127.0.0.1 is reached
    without the (closed) proxy, for pages served there (``fly --map``); otherwise every
    request, loopback included, goes to the closed proxy port."""
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed "
                                    "(pip install '.[browser]')")
    binary, driver = _first(BROWSERS), _first(DRIVERS)
    if binary is None or driver is None:
        pytest.skip("headless Chromium not available: install the Debian packages chromium "
                    "and chromium-driver")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = binary
    closed = _closed_port()  # nothing listens there: a proxied request is refused
    bypass = () if loopback_direct else ("--proxy-bypass-list=<-loopback>",)
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1280,900",
                "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE 127.0.0.1",
                f"--proxy-server=http://127.0.0.1:{closed}", *bypass,
                "--no-first-run", "--disable-background-networking",
                "--disable-component-update", "--disable-sync"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    return webdriver.Chrome(service=Service(driver), options=options)


@pytest.fixture(scope="session")
def chrome():
    browser = _launch(loopback_direct=False)
    try:
        yield browser
    finally:
        browser.quit()


@pytest.fixture(scope="module")
def live_chrome():
    """As ``chrome``, but a page served on 127.0.0.1 is reached directly: every other host
    resolves to nothing and every other request goes to the closed proxy port."""
    browser = _launch(loopback_direct=True)
    try:
        yield browser
    finally:
        browser.quit()


@pytest.fixture
def open_page(chrome):
    """Open a page file and wait until its script has drawn it; returns ``Opened``."""
    from selenium.webdriver.support.ui import WebDriverWait

    def run(page: Path) -> Opened:
        chrome.get_log("browser")  # what earlier pages left
        chrome.get_log("performance")
        chrome.get(page.resolve().as_uri())
        WebDriverWait(chrome, 10).until(
            lambda d: d.execute_script("return document.body.dataset.ready") == "1")
        opened = Opened(console=chrome.get_log("browser"))
        for entry in chrome.get_log("performance"):
            message = json.loads(entry["message"])["message"]
            params = message.get("params", {})
            if message["method"] == "Network.requestWillBeSent":
                opened.requested.append(params["request"]["url"])
            elif message["method"] == "Network.loadingFailed":
                opened.failed.append(params.get("errorText", "failed"))
        return opened

    return run
