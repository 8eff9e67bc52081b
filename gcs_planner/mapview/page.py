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
from gcs_planner.mapview.data import FleetView, MapView, fleet_page_data, page_data
from gcs_planner.mapview.shade import RAMP, Shaded, shade, window
from gcs_planner.mission.legs import clearance_text
from gcs_planner.mission.model import Mission

__all__ = ["page_html", "check_tiles", "base_layer", "PageExtra", "View"]

View = MapView | FleetView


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


def base_layer(view: View) -> Shaded | None:
    """The DEM shaded around everything the page shows (None: no DEM, or none of it
    under the mission)."""
    if view.terrain is None:
        return None
    lats, lons = _extent(view)
    if not lats:
        return None
    box = window(view.terrain, np.array(lats), np.array(lons))
    return None if box is None else shade(view.terrain, box)


def _missions(view: View) -> list[Mission]:
    if isinstance(view, FleetView):
        return [v.view.mission for v in view.vehicles]
    return [view.mission]


def _extent(view: View) -> tuple[list[float], list[float]]:
    """Latitudes and longitudes of the items, the homes and the zones' vertices/centres."""
    lats: list[float] = []
    lons: list[float] = []
    for mission in _missions(view):
        for item in mission.items:
            if item.positional and (item.x or item.y):
                lats.append(item.lat_deg)
                lons.append(item.lon_deg)
        home = mission.home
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


def _low_span(low: float, ident: str) -> str:
    """A clearance as ``clearance_text`` writes it, the exact figure in ``data-value``."""
    exact = "" if math.isnan(low) else repr(float(low))
    return (f"<span id='{ident}' data-value='{exact}'>"
            f"{clearance_text(low)}</span>")


def _verdict(status: str) -> str:
    return (f"<span class='{'unsafe' if status == 'unsafe' else 'safe'}' id='verdict'>"
            f"{html.escape(status)}</span>")


def _header(view: View, doc: dict[str, Any]) -> str:
    dem = f"<span>DEM: <b id='dem-name'>{html.escape(view.dem_name or 'none')}</b></span>"
    if isinstance(view, FleetView):
        facts = [dem, _fleet_facts(view)]
    else:
        judged = view.judged
        facts = [
            dem,
            f"<span>{len(view.mission.items)} items, "
            f"{html.escape(view.mission.firmware.name)}</span>",
            f"<span>lowest clearance <b>{_low_span(judged.min_clearance_m, 'lowest-clearance')}"
            " m</b> (exact, en route)</span>",
            f"<span>required {judged.required_m:g} m</span>",
            _verdict(judged.status.value),
        ]
    if doc["zones"]:
        facts.append(f"<span>{len(doc['zones'])} zones</span>")
    if doc["rally"]:
        facts.append(f"<span>{len(doc['rally'])} rally points</span>")
    return (f"<header><h1 id='title'>{html.escape(view.title)}</h1>"
            f"<div class='facts'>{''.join(facts)}</div></header>")


def _fleet_facts(fleet: FleetView) -> str:
    """The fleet's lowest clearance, its least separation and whether it is separated."""
    close = [p for p in fleet.pairs if math.isfinite(p.horizontal_m)]
    least = min(close, key=lambda p: p.horizontal_m, default=None)
    separated = all(p.separated for p in fleet.pairs)
    required = {v.view.judged.required_m for v in fleet.vehicles}
    parts = [f"<span>{len(fleet.vehicles)} vehicles</span>",
             f"<span>lowest clearance <b>{_low_span(fleet.min_clearance_m, 'lowest-clearance')}"
             " m</b> (exact, en route)</span>",
             f"<span>required {'/'.join(f'{r:g}' for r in sorted(required))} m</span>"]
    if least is not None:
        parts.append(f"<span>least separation <b><span id='least-separation' data-value='"
                     f"{least.horizontal_m!r}'>{least.horizontal_m:.1f}</span> m</b> "
                     f"({html.escape(least.a)}-{html.escape(least.b)}; minimum "
                     f"{fleet.separation_m:g} m or {fleet.vertical_separation_m:g} m above)"
                     "</span>")
    parts.append(_verdict("separated" if separated else "unsafe"))
    return "".join(parts)


def _fleet_panel(fleet: FleetView, doc: dict[str, Any]) -> str:
    """Under the map: the time slider, each vehicle's figures and each pair's minimum
    (a click moves the slider to it)."""
    rows = []
    for v, data in zip(fleet.vehicles, doc["vehicles"], strict=True):
        low = _low_span(v.view.judged.min_clearance_m, f"clearance-{v.name}")
        rows.append(
            f"<tr class='vehicle' data-name='{html.escape(v.name)}'><td><i style='background:"
            f"{data['colour']}'></i>{html.escape(v.name)}</td><td>hold {v.delay_s:g} s</td>"
            f"<td>lowest clearance {low} m</td><td class='where'></td></tr>")
    pairs = []
    for k, p in enumerate(fleet.pairs):
        ident = html.escape(f"{p.a}-{p.b}")
        if not math.isfinite(p.horizontal_m):
            pairs.append(f"<tr class='pair' data-pair='{k}'><td>{ident}</td>"
                         "<td colspan='3'>never airborne together</td></tr>")
            continue
        within = ("" if p.vertical_within_m is None else
                  f", {p.vertical_within_m:.1f} m apart vertically while closer than "
                  f"{fleet.separation_m:g} m")
        pairs.append(
            f"<tr class='pair' data-pair='{k}' title='show it on the map and the slider'>"
            f"<td>{ident}</td><td><span class='separation' data-value='{p.horizontal_m!r}'>"
            f"{p.horizontal_m:.1f}</span> m apart</td><td>at {p.at_s:.0f} s, "
            f"{p.vertical_m:.1f} m height difference{within}</td>"
            f"<td class='{'safe' if p.separated else 'unsafe'}'>"
            f"{'separated' if p.separated else 'NOT separated'}</td></tr>")
    return ("<div id='timeline'><button id='play' type='button'>\u25B6</button>"
            "<input id='time-slider' type='range' min='0' step='0.5' value='0'>"
            "<span id='time-readout'></span></div>"
            f"<div id='fleet'><table id='vehicles'>{''.join(rows)}</table>"
            f"<table id='pairs'><caption>least horizontal distance of each pair on the "
            f"schedule</caption>{''.join(pairs)}</table></div>")


def page_html(view: View, extras: Sequence[PageExtra] = ()) -> str:
    """The whole page as one string (what ``app.map`` writes, and notebooks can show),
    with each of ``extras`` after the page's own layers; ``view`` one vehicle's or a
    fleet's."""
    check_tiles(view.tiles)
    fleet = isinstance(view, FleetView)
    doc = fleet_page_data(view) if isinstance(view, FleetView) else page_data(view)
    doc["base"] = _base_json(base_layer(view))
    doc["tiles_host"] = urlsplit(view.tiles).netloc if view.tiles else None
    title = html.escape(f"{view.title} over {view.dem_name}" if view.dem_name else view.title)
    survey = doc.get("survey")  # a survey's layers and figures: a route's page has none
    panel = ""
    if survey:
        from gcs_planner.mapview.survey import survey_panel

        panel = survey_panel(survey["figures"])
    return "\n".join([
        "<!DOCTYPE html>",
        "<html lang='en'><head><meta charset='utf-8'>",
        "<meta name='viewport' content='width=device-width, initial-scale=1'>",
        f"<meta name='generator' content='gcs-planner, Leaflet {assets.LEAFLET_VERSION}'>",
        f"<title>{title}</title>",
        f"<style>{assets.leaflet_css()}</style>",
        f"<style>{assets.page_css()}</style>",
        f"<style>{assets.survey_css()}</style>" if survey else "",
        "</head><body class='fleet'>" if fleet else "</head><body>",
        _header(view, doc),
        "<div id='map'></div>",
        _fleet_panel(view, doc) if isinstance(view, FleetView) else "",
        panel,
        "<div id='profile'></div>",
        f"<script type='application/json' id='map-data'>{_script_json(doc)}</script>",
        f"<script>{assets.leaflet_js()}</script>",
        f"<script>{assets.page_js()}</script>",
        f"<script>{assets.survey_js()}</script>" if survey else "",
        *(f"<script type='application/json' id='extra-{html.escape(extra.name)}'>"
          f"{_script_json(extra.data)}</script><script>{extra.script}</script>"
          for extra in extras),
        "</body></html>",
        "",
    ])
