"""The vendored Leaflet and the page's own script and style, read from the package and made
ready to inline (vendor/README.md says what was taken from where).

A page must name no address it could fetch: Leaflet's CSS comments (links to browser bug
trackers) are dropped, its ``images/*.png`` become data URIs, and Leaflet's own address in
its notice and default attribution is written without the scheme. What is left of
``http://`` is the SVG namespace, an identifier no browser fetches (``ALLOWED_URLS``).
"""

from __future__ import annotations

import base64
import re
from functools import cache
from importlib import resources

__all__ = ["leaflet_js", "leaflet_css", "page_js", "page_css", "survey_js", "survey_css",
           "ALLOWED_URLS", "LEAFLET_VERSION"]

LEAFLET_VERSION = "1.9.4"
ALLOWED_URLS = ("http://www.w3.org/2000/svg",)  # an XML namespace, never fetched
_COMMENT = re.compile(r"/\*.*?\*/", re.DOTALL)
_IMAGE = re.compile(r"url\(images/([a-z0-9-]+\.png)\)")


def _text(*parts: str) -> str:
    return resources.files("gcs_planner.mapview").joinpath(*parts).read_text(encoding="utf-8")


def _image_uri(name: str) -> str:
    raw = resources.files("gcs_planner.mapview").joinpath("vendor", "images", name).read_bytes()
    return "data:image/png;base64," + base64.b64encode(raw).decode("ascii")


@cache
def leaflet_js() -> str:
    """Leaflet's script, its own address without the scheme."""
    return _text("vendor", "leaflet.js").replace("https://leafletjs.com", "leafletjs.com")


@cache
def leaflet_css() -> str:
    """Leaflet's style without comments, its images inlined."""
    css = _COMMENT.sub("", _text("vendor", "leaflet.css"))
    return _IMAGE.sub(lambda m: f"url({_image_uri(m.group(1))})", css)


@cache
def page_js() -> str:
    return _text("static", "map.js")


@cache
def page_css() -> str:
    return _text("static", "map.css")


@cache
def survey_js() -> str:
    """The survey layers' script (only a survey's page carries it)."""
    return _text("static", "survey.js")


@cache
def survey_css() -> str:
    return _text("static", "survey.css")
