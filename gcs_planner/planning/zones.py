"""Airspace zones in the planner's cost: how far a point of the route frame intrudes on a zone
and its margin, so that the optimizer routes around keep-out zones (or over and under them
where their floor and ceiling allow) and stays inside the keep-in zone (issue 23 point 2).

The optimizer checks points at fixed x (the planes and the segment samples, as it checks the
ground), so the zones are turned once into profiles across the corridor at those x: at each,
``need - d(y)`` on rows ``ROW_M`` apart, with ``d`` the signed horizontal distance to the
zone's edge (positive on the side the route must keep to) and ``need`` the margin plus what
keeps the legs clear between the checked points:

- between rows the profile is linear, while ``d`` is 1-Lipschitz: it may exceed the line by
  ``ROW_M / 2`` at a corner;
- between two samples ``s`` apart that both keep ``m + b`` from a corner, the chord keeps
  ``sqrt((m + b)^2 - (s/2)^2)``, at least ``m`` when ``b = sqrt(m^2 + (s/2)^2) - m``;
- a mission's leg runs linearly in lat/lon, not straight in the route's tangent plane: it
  bows off the chord by under ``BOW_M`` over the routes we plan.

A point's intrusion (metres, > 0 when it breaks the margin) is added to the height excess
the cost already sums, so a zone weighs like ground. This is the planner's guide; the
verdict is ``airspace.distance``'s exact one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import shapely
from numpy.typing import NDArray

from gcs_planner.airspace.model import Airspace, AltRef, Circle, Keep, Zone
from gcs_planner.geo import RouteFrame, geodetic_to_route
from gcs_planner.planning.problem import ColumnProfiles

if TYPE_CHECKING:
    from gcs_planner.planning.route import Endpoint

__all__ = ["ROW_M", "BOW_M", "DETOUR_SLACK_M", "RouteZone", "ZoneTerm", "route_zones",
           "zone_term", "detour_half_width_m", "guide_track"]

FloatArray = NDArray[np.float64]
ROW_M = 2.0
BOW_M = 2.0
VERTICAL_M = 5.0
"""How far above a ceiling (or below a floor) a point must be to pass over (under) a zone."""
DETOUR_SLACK_M = 200.0
"""How much wider than the shortest way round the zones reaches the corridor is, each side."""
_FAR = -1.0  # what a row far from every zone holds (any value <= 0 is clear; clamped up)


@dataclass(frozen=True, slots=True)
class RouteZone:
    """One zone in the route frame: its shape (a shapely geometry, or a circle's centre and
    radius), whether the route keeps out of it, and its vertical band (None: the whole
    column), floor/ceiling in metres AMSL or above ground (``agl``)."""

    zone: Zone
    circle: tuple[float, float, float] | None
    polygon: shapely.Polygon | None
    band: tuple[float, float] | None
    agl: bool

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) in the route frame."""
        if self.circle is not None:
            x, y, r = self.circle
            return x - r, y - r, x + r, y + r
        assert self.polygon is not None
        return tuple(self.polygon.bounds)

    def distance(self, x: FloatArray, y: FloatArray) -> FloatArray:
        """Signed horizontal distance to the edge, positive on the side the route keeps."""
        if self.circle is not None:
            cx, cy, r = self.circle
            d = np.hypot(x - cx, y - cy) - r
        else:
            assert self.polygon is not None
            d = shapely.distance(self.polygon.exterior, shapely.points(x, y))
            d = np.where(shapely.contains_xy(self.polygon, x, y), -d, d)
        return d if self.zone.keep is Keep.OUT else -d


def route_zones(airspace: Airspace, frame: RouteFrame) -> tuple[RouteZone, ...]:
    """The zones of ``airspace`` in the route frame."""
    out = []
    for zone in airspace.zones:
        band = None
        if zone.vertical:
            band = (-math.inf if zone.floor_m is None else zone.floor_m,
                    math.inf if zone.ceiling_m is None else zone.ceiling_m)
        agl = zone.alt_ref is AltRef.AGL
        if isinstance(zone.shape, Circle):
            c = zone.shape
            x, y, _ = geodetic_to_route(c.lat, c.lon, 0.0, frame)
            out.append(RouteZone(zone, (float(x), float(y), c.radius_m), None, band, agl))
        else:
            lat, lon = np.array(zone.shape.vertices).T
            x, y, _ = geodetic_to_route(lat, lon, 0.0, frame)
            out.append(RouteZone(zone, None, shapely.Polygon(np.column_stack([x, y])), band,
                                 agl))
    return tuple(out)


def _need(margin_m: float, sample_step_m: float) -> float:
    m = margin_m
    return math.sqrt(m * m + (0.5 * sample_step_m) ** 2) + 0.5 * ROW_M + BOW_M


def _columns(zone: RouteZone, xs: FloatArray, ys: FloatArray, need: float) -> FloatArray:
    """(len(xs), len(ys)) of ``need - d``, clamped below at ``_FAR``; only the points
    within reach of the zone are measured (the rest are far from it)."""
    out = np.full((xs.size, ys.size), _FAR)
    x0, y0, x1, y1 = zone.bounds
    reach = need - _FAR
    if zone.zone.keep is Keep.IN:  # every point outside it intrudes
        cols, rows = np.arange(xs.size), np.arange(ys.size)
    else:
        cols = np.flatnonzero((xs >= x0 - reach) & (xs <= x1 + reach))
        rows = np.flatnonzero((ys >= y0 - reach) & (ys <= y1 + reach))
    if cols.size and rows.size:
        gx, gy = np.meshgrid(xs[cols], ys[rows], indexing="ij")
        d = zone.distance(gx.ravel(), gy.ravel()).reshape(gx.shape)
        out[np.ix_(cols, rows)] = np.maximum(need - d, _FAR)
    return out


class ZoneTerm:
    """The zones' intrusion at a fixed set of x columns (``select`` keeps some of them).

    ``full`` holds the zones that fill their whole column, merged (the deepest intrusion);
    each zone with a floor or ceiling keeps its own profile and band."""

    def __init__(self, full: ColumnProfiles | None,
                 banded: tuple[tuple[ColumnProfiles, tuple[float, float], bool], ...]) -> None:
        self.full = full
        self.banded = banded

    def select(self, index: NDArray[np.intp]) -> ZoneTerm:
        return ZoneTerm(None if self.full is None else self.full.select(index),
                        tuple((p.select(index), band, agl) for p, band, agl in self.banded))

    def excess(self, y: FloatArray, z: FloatArray | None = None,
               ground: FloatArray | None = None) -> FloatArray:
        """Intrusion (metres, > 0 breaks a zone) at ``(xs[k], y[k, ...])``, at heights ``z``
        over ``ground`` (both None: every zone counts as filling its column)."""
        out = np.full(np.shape(y), _FAR)
        if self.full is not None:
            out = self.full.ground(y)
        for profile, (floor, ceiling), agl in self.banded:
            value = profile.ground(y)
            if z is not None:
                base = ground if agl and ground is not None else 0.0
                inside = (z > base + floor - VERTICAL_M) & (z < base + ceiling + VERTICAL_M)
                value = np.where(inside, value, _FAR)
            out = np.maximum(out, value)
        return out


def zone_term(zones: tuple[RouteZone, ...], y_bounds: tuple[float, float], *,
              margin_m: float, sample_step_m: float) -> Callable[[FloatArray], ZoneTerm]:
    """A factory of the zones' term at given x columns (the ``PathProblem`` calls it with
    its planes and samples), over rows ``ROW_M`` apart across ``y_bounds``."""
    need = _need(margin_m, sample_step_m)
    lo, hi = y_bounds
    ys = np.arange(math.floor(lo / ROW_M), math.ceil(hi / ROW_M) + 1, dtype=np.float64) * ROW_M

    def build(xs: FloatArray) -> ZoneTerm:
        xs = np.asarray(xs, dtype=np.float64)
        merged = None
        banded = []
        for zone in zones:
            columns = _columns(zone, xs, ys, need)
            if zone.band is None:
                merged = columns if merged is None else np.maximum(merged, columns)
            else:
                banded.append((ColumnProfiles.of(columns, float(ys[0]), ROW_M), zone.band,
                               zone.agl))
        full = None if merged is None else ColumnProfiles.of(merged, float(ys[0]), ROW_M)
        return ZoneTerm(full, tuple(banded))

    return build


def guide_track(airspace: Airspace, start: Endpoint, goal: Endpoint, sample_step_m: float
                ) -> FloatArray | None:
    """(k, 2) the shortest horizontal way from ``start`` to ``goal`` round the zones at the
    margin the planner keeps (``airspace.visibility``), in the route frame; None when none
    keeps it (the planner then searches without a guide and the verdict decides)."""
    from gcs_planner.airspace.visibility import shortest_path
    from gcs_planner.errors import InputError

    kept = Airspace(airspace.zones, _need(airspace.margin_m, sample_step_m))
    try:
        return shortest_path((start.lat, start.lon), (goal.lat, goal.lon), kept).xy
    except InputError:
        return None


def detour_half_width_m(zones: tuple[RouteZone, ...], length_m: float, *, margin_m: float,
                        slack_m: float = DETOUR_SLACK_M) -> float:
    """Half the corridor a route needs to pass the keep-out zones across its line: of the
    zones (and runs of overlapping ones) that the straight line from (0, 0) to
    (``length_m``, 0) meets within the margin, the farther side's reach past it on the
    nearer side, plus ``slack_m``; 0 when none is across the line."""
    spans = []
    for zone in zones:
        if zone.zone.keep is not Keep.OUT:
            continue
        x0, y0, x1, y1 = zone.bounds
        if x1 + margin_m < 0.0 or x0 - margin_m > length_m:
            continue
        spans.append((y0 - margin_m, y1 + margin_m))
    spans.sort()
    merged: list[list[float]] = []
    for a, b in spans:
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    across = [(a, b) for a, b in merged if a < 0.0 < b]
    if not across:
        return 0.0
    a, b = across[0]
    return min(-a, b) + slack_m
