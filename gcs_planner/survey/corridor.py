"""Corridor lines: offsets of a polyline (a road, a pipeline, a power line) across its
width, as QGroundControl's corridor scan flies them, and the corridor as an area to cover.

``n = ceil(width / spacing)`` lines are centred across the width (at most half a spacing
from each side). Each offset line is lengthened at its end so its last photo lies at or
past the corridor's end (``lines.Line``).
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from gcs_planner.survey.lines import TAIL, Line

__all__ = ["corridor_area", "corridor_lines"]


def corridor_area(centre: shapely.LineString, width_m: float) -> shapely.Polygon:
    """The corridor: ``width_m`` wide about ``centre``, cut square at its ends."""
    area = centre.buffer(width_m / 2.0, cap_style="flat", join_style="mitre", mitre_limit=10)
    return shapely.Polygon(area.exterior) if isinstance(area, shapely.Polygon) else area


def _extend(coords: np.ndarray, metres: float, at_end: bool) -> np.ndarray:
    """``coords`` with its last (first) vertex pushed ``metres`` further along its leg."""
    out = coords.copy()
    a, b = (coords[-2], coords[-1]) if at_end else (coords[1], coords[0])
    u = (b - a) / np.hypot(*(b - a))
    out[-1 if at_end else 0] = b + metres * u
    return out


def corridor_lines(centre: shapely.LineString, width_m: float, spacing_m: float,
                   trigger_m: float, turnaround_m: float) -> list[Line]:
    """The offset lines across the corridor (ENU metres), in lawnmower order: the left-most
    first, flown along the polyline's direction."""
    n = max(1, math.ceil(width_m / spacing_m - 1e-9))
    first = -((n - 1) * spacing_m) / 2.0
    lines = []
    for k in range(n):
        offset = first + k * spacing_m
        curve = centre if abs(offset) < 1e-9 else centre.offset_curve(
            -offset, join_style="mitre", mitre_limit=10)
        coords = np.asarray(curve.coords, dtype=np.float64)
        length = float(shapely.LineString(coords).length)
        steps = max(0, math.ceil(length / trigger_m - 1e-9))
        coords = _extend(coords, steps * trigger_m - length, at_end=True)
        beyond = turnaround_m + TAIL * trigger_m
        before = _extend(coords[:2], beyond, at_end=False)[0]
        after = _extend(coords[-2:], beyond, at_end=True)[-1]
        path = tuple((float(x), float(y)) for x, y in coords)
        line = Line(path, (float(before[0]), float(before[1])),
                    (float(after[0]), float(after[1])), steps + 1)
        lines.append(line.reversed() if k % 2 else line)
    return lines
