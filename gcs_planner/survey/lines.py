"""Survey lines over a polygon: parallel lines at the camera's spacing, whose photos cover
the line's whole strip of the polygon, flown as a lawnmower.

Everything is in the survey's local tangent plane (ENU metres); the lines run along
``angle_deg`` (a bearing, clockwise from north). Lines are centred across the polygon's
width: ``n = ceil(width / spacing)`` lines leave at most half a spacing to each side, which
an image's half width covers. Each line's photos cover its whole strip ``|x - line| <=
spacing / 2`` of the polygon (not only where the line itself crosses the polygon, as
QGroundControl's do), so slanted and concave edges are covered too: the first photo is taken
``reach_m`` inside the strip's start (at most half an image's length at the lowest height
flown), and photos follow every trigger distance until one lies at least as far inside the
strip's far end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

__all__ = ["Line", "survey_lines", "best_angle", "rotate", "TAIL"]

TAIL = 0.5
"""The camera stays on this many trigger distances past a line's last photo: AP_Camera fires
at the first position at least the distance from the previous photo, so each interval comes
out a little long, and a line ending exactly at its last photo could lose it."""

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Line:
    """One survey line in ENU metres: ``path`` (straight, or a corridor's bends) runs from
    its first photo to its last, one every ``trigger_m`` (``photos`` in all), so flown
    either way it takes the same photos; the camera stays on ``TAIL`` of a trigger distance
    past the last; ``in_at``/``out_at``, that and ``turnaround_m`` beyond the ends, are
    where the vehicle turns."""

    path: tuple[tuple[float, float], ...]
    in_at: tuple[float, float]
    out_at: tuple[float, float]
    photos: int

    @property
    def start(self) -> tuple[float, float]:
        return self.path[0]

    @property
    def end(self) -> tuple[float, float]:
        return self.path[-1]

    def reversed(self) -> Line:
        """The same line flown the other way."""
        return Line(self.path[::-1], self.out_at, self.in_at, self.photos)


def rotate(xy: FloatArray, angle_deg: float) -> FloatArray:
    """``xy`` (N, 2) turned counter-clockwise by ``angle_deg``: a bearing of ``angle_deg``
    becomes north (+y)."""
    a = math.radians(angle_deg)
    c, s = math.cos(a), math.sin(a)
    return np.stack([c * xy[:, 0] - s * xy[:, 1], s * xy[:, 0] + c * xy[:, 1]], axis=-1)


def _strips(polygon: shapely.Polygon, angle_deg: float, spacing_m: float
            ) -> list[tuple[float, float, float]]:
    """(x, y_low, y_high) of each line in the rotated frame, west to east."""
    ring = np.asarray(polygon.exterior.coords)
    turned = shapely.Polygon(rotate(ring, angle_deg))
    x_low, _, x_high, _ = turned.bounds
    width = x_high - x_low
    n = max(1, math.ceil(width / spacing_m - 1e-9))
    first = x_low + (width - (n - 1) * spacing_m) / 2.0
    out = []
    for k in range(n):
        x = first + k * spacing_m
        band = shapely.box(x - spacing_m / 2.0, -1e9, x + spacing_m / 2.0, 1e9)
        piece = turned.intersection(band)
        if piece.is_empty:
            continue
        _, y_low, _, y_high = piece.bounds
        out.append((x, y_low, y_high))
    return out


def best_angle(polygon: shapely.Polygon, spacing_m: float, step_deg: float = 1.0) -> float:
    """The line bearing in [0, 180) that needs the fewest lines (fewest turns), ties broken
    by the shortest total line length, then by the smallest angle."""
    best: tuple[int, float, float] | None = None
    for angle in np.arange(0.0, 180.0, step_deg):
        strips = _strips(polygon, float(angle), spacing_m)
        key = (len(strips), round(sum(hi - lo for _, lo, hi in strips), 3), float(angle))
        if best is None or key < best:
            best = key
    assert best is not None
    return best[2]


def survey_lines(polygon: shapely.Polygon, angle_deg: float, spacing_m: float,
                 trigger_m: float, turnaround_m: float, reach_m: float = 0.0) -> list[Line]:
    """The lines over ``polygon`` (ENU metres), in lawnmower order starting at the western
    (in the rotated frame) line flown northward. ``reach_m``: how far ahead and behind a
    photo covers the ground at the lowest height flown (half its footprint's length), so
    the first and last photos are taken that far inside the strip's ends."""
    lines = []
    for k, (x, y_low, y_high) in enumerate(_strips(polygon, angle_deg, spacing_m)):
        y0, need = y_low + reach_m, y_high - reach_m
        if need < y0:  # one photo covers the strip's length
            y0 = need = (y_low + y_high) / 2.0
        steps = max(0, math.ceil((need - y0) / trigger_m - 1e-9))
        y1 = y0 + steps * trigger_m
        beyond = turnaround_m + TAIL * trigger_m
        ys = [y0 - beyond, y0, y1, y1 + beyond]
        if k % 2:
            ys.reverse()
        pts = rotate(np.array([[x, y] for y in ys]), -angle_deg)
        a, b, c, d = ((float(p[0]), float(p[1])) for p in pts)
        lines.append(Line(path=(b, c), in_at=a, out_at=d, photos=steps + 1))
    return lines
