"""``plan --html PAGE --tiles URL``: the page offers the named tile server and nothing else;
a bad URL, or --tiles without --html, exits 2 naming --tiles before any planning."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs_planner.cli import main

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
URL = "https://tiles.example.org/{z}/{x}/{y}.png"


def test_the_page_offers_the_named_tiles(tmp_path: Path) -> None:
    page = tmp_path / "demo.html"
    code = main(["--quiet", "plan", str(MISSIONS / "demo.toml"), "--out",
                 str(tmp_path / "demo.waypoints"), "--html", str(page), "--tiles", URL,
                 "--iterations", "60"])
    assert code == 0
    html = page.read_text()
    assert URL.replace("/", "\\/") in html or URL in html
    assert "tiles.example.org" in html


@pytest.mark.parametrize(("extra", "message"), [
    (["--html", "p.html", "--tiles", "ftp://x/{z}/{x}/{y}"], "http(s) tile URL"),
    (["--tiles", URL], "give --html PAGE.html too"),
])
def test_bad_tiles_exit_2_naming_the_option(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                            extra: list[str], message: str) -> None:
    extra = [str(tmp_path / e) if e.endswith(".html") else e for e in extra]
    out = tmp_path / "never.waypoints"
    code = main(["plan", str(MISSIONS / "demo.toml"), "--out", str(out), *extra])
    err = capsys.readouterr().err
    assert code == 2 and "--tiles" in err and message in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists() and not (tmp_path / "p.html").exists()
