"""One self-contained HTML page of a judged mission: Leaflet, its style, the page's script,
the data and the DEM's shaded base layer all inline, so it opens with no network.

The header states the lowest clearance as ``mission.legs.clearance_text`` writes it (rounded
down to the centimetre) and carries the exact figure, the one ``plan --json`` gives as
``min_clearance_m``, in ``data-value``. Online tiles come only from a ``tiles`` URL the
user names.
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlsplit

import numpy as np

from gcs_planner.airspace.model import Circle
from gcs_planner.errors import InputError
from gcs_planner.mapview import assets
from gcs_planner.mapview.data import MapView, page_data
from gcs_planner.mapview.shade import RAMP, Shaded, shade, window
from gcs_planner.mission.legs import clearance_text

__all__ = ["page_html", "check_tiles", "base_layer", "PageExtra"]


@dataclass(frozen=True, slots=True)
class PageExtra:
    """A layer another module adds to the page (the flown track, the live vehicle, ...):
    its data inlined as ``<script type='application/json' id='extra-NAME'>`` and its
    script run after the page's own, which leaves ``window.gcsMap`` (map, data) to it."""

    name: str
    data: dict[str, Any]
    script: str


def check_tiles(url: str | None, *, field: str = "--tiles") -> None:
    """InputError unless ``url`` (None: offline) is an http(s) tile template with {z}, {x}
    and {y}, as Leaflet's ``L.tileLayer`` takes."""
    if url is None:
        return
    parts = urlsplit(url)
    missing = [key for key in ("{z}", "{x}", "{y}") if key not in url]
    if parts.scheme not in ("http", "https") or not parts.netloc or missing:
        raise InputError("give an http(s) tile URL with {z}, {x} and {y}, e.g. "
                         "https://tile.example.org/{z}/{x}/{y}.png", field=field)


def base_layer(view: MapView) -> Shaded | None:
    """The DEM shaded around everything the page shows (None: no DEM, or none of it
    under the mission)."""
    if view.terrain is None:
        return None
    lats, lons = _extent(view)
    if not lats:
        return None
    box = window(view.terrain, np.array(lats), np.array(lons))
    return None if box is None else shade(view.terrain, box)


def _extent(view: MapView) -> tuple[list[float], list[float]]:
    """Latitudes and longitudes of the items, the home and the zones' vertices/centres."""
    lats: list[float] = []
    lons: list[float] = []
    for item in view.mission.items:
        if item.positional and (item.x or item.y):
            lats.append(item.lat_deg)
            lons.append(item.lon_deg)
    home = view.mission.home
    if home is not None:
        lats.append(home.lat_deg)
        lons.append(home.lon_deg)
    for zone in view.zones:
        shape = zone.shape
        points = [(shape.lat, shape.lon)] if isinstance(shape, Circle) else shape.vertices
        for lat, lon in points:
            lats.append(lat)
            lons.append(lon)
    return lats, lons


def _base_json(base: Shaded | None) -> dict[str, Any] | None:
    if base is None:
        return None
    b = base.bounds
    ramp = [f"rgb({r},{g},{bl}) {100 * s:g}%" for s, (r, g, bl) in RAMP]
    return {"uri": base.data_uri, "bounds": [[b.south, b.west], [b.north, b.east]],
            "low": None if math.isnan(base.low_m) else base.low_m,
            "high": None if math.isnan(base.high_m) else base.high_m, "ramp": ramp}


def _script_json(doc: dict[str, Any]) -> str:
    """JSON safe inside a <script> element (no ``</`` closes it early)."""
    return json.dumps(doc, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


def _header(view: MapView, doc: dict[str, Any]) -> str:
    judged = view.judged
    low = judged.min_clearance_m
    exact = "" if math.isnan(low) else repr(float(low))
    shown = clearance_text(low)
    status = judged.status.value
    facts = [
        f"<span>DEM: <b id='dem-name'>{html.escape(view.dem_name or 'none')}</b></span>",
        f"<span>{len(view.mission.items)} items, {html.escape(view.mission.firmware.name)}"
        "</span>",
        f"<span>lowest clearance <b><span id='lowest-clearance' data-value='{exact}'>"
        f"{shown}</span> m</b> (exact, en route)</span>",
        f"<span>required {judged.required_m:g} m</span>",
        f"<span class='{'unsafe' if status == 'unsafe' else 'safe'}' id='verdict'>"
        f"{html.escape(status)}</span>",
    ]
    if doc["zones"]:
        facts.append(f"<span>{len(doc['zones'])} zones</span>")
    if doc["rally"]:
        facts.append(f"<span>{len(doc['rally'])} rally points</span>")
    return (f"<header><h1 id='title'>{html.escape(view.title)}</h1>"
            f"<div class='facts'>{''.join(facts)}</div></header>")


def page_html(view: MapView, extras: Sequence[PageExtra] = ()) -> str:
    """The whole page as one string (what ``app.map`` writes, and notebooks can show),
    with each of ``extras`` after the page's own layers."""
    check_tiles(view.tiles)
    doc = page_data(view)
    doc["base"] = _base_json(base_layer(view))
    doc["tiles_host"] = urlsplit(view.tiles).netloc if view.tiles else None
    title = html.escape(f"{view.title} over {view.dem_name}" if view.dem_name else view.title)
    return "\n".join([
        "<!DOCTYPE html>",
        "<html lang='en'><head><meta charset='utf-8'>",
        "<meta name='viewport' content='width=device-width, initial-scale=1'>",
        f"<meta name='generator' content='gcs-planner, Leaflet {assets.LEAFLET_VERSION}'>",
        f"<title>{title}</title>",
        f"<style>{assets.leaflet_css()}</style>",
        f"<style>{assets.page_css()}</style>",
        "</head><body>",
        _header(view, doc),
        "<div id='map'></div>",
        "<div id='profile'></div>",
        f"<script type='application/json' id='map-data'>{_script_json(doc)}</script>",
        f"<script>{assets.leaflet_js()}</script>",
        f"<script>{assets.page_js()}</script>",
        *(f"<script type='application/json' id='extra-{html.escape(extra.name)}'>"
          f"{_script_json(extra.data)}</script><script>{extra.script}</script>"
          for extra in extras),
        "</body></html>",
        "",
    ])
