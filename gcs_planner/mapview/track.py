"""The flown track as a layer of the map page (``fly --track``): the positions the flight
watch heard, coloured by their height above our DEM, and the flight's summary (docs/map.md).

The colours are bands of AGL from 0 to twice the required clearance (the band that starts
at the required clearance is the first green one), computed here so that the lines and the
legend cannot disagree. The summary's lowest AGL is the flight outcome's figure
(``FlightLog.min_agl_m``: en route, between the first waypoint reached and the last), given
exactly in ``data-value``; where it was is the first position that flew it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

import numpy as np

from gcs_planner.link.flight.state import Position
from gcs_planner.mapview.page import PageExtra

__all__ = ["FlightSummary", "summarize", "max_deviation", "agl_bands", "track_extra",
           "track_js", "BAND_COLOURS", "NO_DEM_COLOUR"]

# red (on the ground) -> orange -> yellow below the required clearance; greens above it
BAND_COLOURS = ("#b71c1c", "#e53935", "#fb8c00", "#fdd835",
                "#9ccc65", "#43a047", "#00897b", "#1e88e5")
NO_DEM_COLOUR = "#9e9e9e"
_EARTH_M = 6371008.8


@dataclass(frozen=True, slots=True)
class FlightSummary:
    """What the page says of the flight: its outcome line (``ended_well``: flown to the
    end), how long the positions span (s, on the vehicle's clock), the wire seqs reached of
    ``items`` in the mission, the lowest AGL en route (the outcome's figure; NaN unknown)
    and where, the farthest the track strayed from the planned path (m; NaN without one)
    and where, and whether it landed and disarmed."""

    outcome: str
    ended_well: bool
    duration_s: float
    reached: tuple[int, ...]
    items: int
    lowest_agl_m: float
    lowest_at: tuple[float, float] | None
    max_deviation_m: float
    deviation_at: tuple[float, float] | None
    landed: bool = False


def _flat(lat: np.ndarray, lon: np.ndarray, lat0: float, lon0: float
          ) -> tuple[np.ndarray, np.ndarray]:
    """East and north metres from (lat0, lon0) on a local flat frame."""
    k = math.pi / 180.0 * _EARTH_M
    return (lon - lon0) * k * math.cos(math.radians(lat0)), (lat - lat0) * k


def max_deviation(positions: Sequence[Position], path: Sequence[Sequence[float]]
                  ) -> tuple[float, tuple[float, float] | None]:
    """The largest horizontal distance (m) from a position to the planned ``path``
    ([lat, lon] vertices, each segment a straight line on a local flat frame) and where;
    NaN and None without positions or a path."""
    if not positions or not path:
        return math.nan, None
    lat = np.array([p.lat_deg for p in positions])
    lon = np.array([p.lon_deg for p in positions])
    plan = np.asarray(path, dtype=float).reshape(-1, 2)
    lat0, lon0 = float(plan[0, 0]), float(plan[0, 1])
    x, y = _flat(lat, lon, lat0, lon0)
    px, py = _flat(plan[:, 0], plan[:, 1], lat0, lon0)
    if len(px) == 1:
        dist = np.hypot(x - px[0], y - py[0])
    else:
        ax, ay, bx, by = px[:-1], py[:-1], px[1:], py[1:]
        dx, dy = bx - ax, by - ay
        seg = dx * dx + dy * dy
        t = ((x[:, None] - ax) * dx + (y[:, None] - ay) * dy) / np.where(seg > 0, seg, 1.0)
        t = np.clip(np.where(seg > 0, t, 0.0), 0.0, 1.0)
        dist = np.hypot(x[:, None] - (ax + t * dx), y[:, None] - (ay + t * dy)).min(axis=1)
    k = int(np.argmax(dist))
    return float(dist[k]), (positions[k].lat_deg, positions[k].lon_deg)


def summarize(positions: Sequence[Position], *, outcome: str, ended_well: bool,
              reached: Sequence[int], items: int, lowest_agl_m: float,
              path: Sequence[Sequence[float]] = (), landed: bool = False) -> FlightSummary:
    """The summary of a flight whose outcome gave ``lowest_agl_m`` (en route)."""
    lowest_at = next(((p.lat_deg, p.lon_deg) for p in positions
                      if not math.isnan(lowest_agl_m) and p.agl_m == lowest_agl_m), None)
    duration = positions[-1].t_s - positions[0].t_s if positions else math.nan
    deviation, deviation_at = max_deviation(positions, path)
    return FlightSummary(outcome, ended_well, duration, tuple(reached), items, lowest_agl_m,
                         lowest_at, deviation, deviation_at, landed)


def agl_bands(required_m: float) -> list[dict[str, Any]]:
    """The colour bands: ``from``/``to`` metres above our DEM (None: open ended) and the
    colour; 0 to twice ``required_m`` in equal steps (at least 10 m wide in all)."""
    top = max(2.0 * required_m, 10.0)
    step = top / len(BAND_COLOURS)
    return [{"from": None if i == 0 else round(i * step, 2),
             "to": None if i == len(BAND_COLOURS) - 1 else round((i + 1) * step, 2),
             "colour": colour} for i, colour in enumerate(BAND_COLOURS)]


def _band(agl: float, bands: list[dict[str, Any]]) -> int:
    """The band of ``agl`` (-1: no DEM there)."""
    if math.isnan(agl):
        return -1
    return next((i for i, b in enumerate(bands) if b["to"] is None or agl < b["to"]),
                len(bands) - 1)


def _num(value: float, digits: int) -> float | None:
    return round(float(value), digits) if math.isfinite(value) else None


def _where(at: tuple[float, float] | None) -> list[float] | None:
    return None if at is None else [round(at[0], 7), round(at[1], 7)]


@cache
def track_js() -> str:
    """static/track.js: draws the track, its legend and the summary."""
    return (resources.files("gcs_planner.mapview").joinpath("static", "track.js")
            .read_text(encoding="utf-8"))


def track_extra(positions: Sequence[Position], summary: FlightSummary, *,
                required_m: float) -> PageExtra:
    """The track layer: per position lat, lon, AMSL, AGL and band, the bands and the
    summary (``lowest_agl_m`` exact)."""
    bands = agl_bands(required_m)
    agl = [p.agl_m for p in positions]
    doc = {
        "lat": [round(p.lat_deg, 7) for p in positions],
        "lon": [round(p.lon_deg, 7) for p in positions],
        "amsl": [_num(p.alt_amsl_m, 1) for p in positions],
        "agl": [_num(a, 1) for a in agl],
        "band": [_band(a, bands) for a in agl],
        "bands": bands, "no_dem_colour": NO_DEM_COLOUR, "required_m": required_m,
        "summary": {
            "outcome": summary.outcome, "ended_well": summary.ended_well,
            "duration_s": _num(summary.duration_s, 1), "reached": list(summary.reached),
            "items": summary.items, "landed": summary.landed,
            "lowest_agl_m": None if math.isnan(summary.lowest_agl_m)
            else float(summary.lowest_agl_m),
            "lowest_at": _where(summary.lowest_at),
            "track_lowest_agl_m": _num(min((a for a in agl if not math.isnan(a)),
                                           default=math.nan), 2),
            "max_deviation_m": _num(summary.max_deviation_m, 1),
            "deviation_at": _where(summary.deviation_at),
        },
    }
    return PageExtra("track", doc, track_js())
