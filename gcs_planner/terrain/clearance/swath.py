"""Exact lowest height above ground over a swath: a corridor of half-width W around a leg.

A fixed-wing strays sideways from its line by up to W (turn overshoot, wind) and may fly on
past the leg's ends by E; the swath is the rectangle ``-E <= s <= L + E``, ``|w| <= W`` in a
local flat frame at the leg's start (``s`` along track, ``w`` across, metres; east is
``dlon * cos(lat)`` scaled by the WGS84 radii of ``dem.local_radii_m``, as
``dem.flat_distance_m`` measures). The altitude is affine in ``s``: the leg's line for
``0 <= s <= L``, its start altitude before the start and its end altitude after the end, so
the swath is up to three rectangles (before, main, after), each with an affine altitude.

Why the minimum is exact, not sampled: in one DEM cell the ground ``g`` is bilinear and the
altitude ``z`` affine, so ``c = z - g`` has Hessian ``-H_g``, indefinite or zero: ``c`` has
no strict interior minimum, and its minimum over (cell and rectangle) lies on the boundary.
That is either a rectangle edge, a straight line with linear altitude (``segment_clearance``,
exact), or a grid line inside the rectangle, along which ``g`` is linear and ``z`` affine, so
``c`` is linear there and lowest at an end: a post strictly inside the rectangle or a
crossing with an edge (already covered). So the minimum over a rectangle is the least of
``segment_clearance`` over its four edges and ``c`` at every post strictly inside it.

Over a ``TileSet`` the ground is each tile's own surface on the region that tile owns
(``TileSet.owner``: 1-degree cells, then each tile's reach ``EDGE_TOLERANCE`` past its
posts). Those ownership lines are axis-aligned too, and along them a tile's ground is
linear between its post lines, so the argument repeats with them as extra grid lines: the
candidates of a tile are the crossings of its post lines and the ownership lines strictly
inside the rectangle, wherever the tile owns ground right beside the crossing (each side of
a seam is the limit of its own tile, as ``segment_clearance`` takes it). A rectangle edge
lying exactly on a seam is the one case left to ``segment_clearance``'s own hand-over.

Corners are mapped back to lat/lon linearly, so the rectangle is a parallelogram in lat/lon
whose edges are the straight lat/lon lines ``segment_clearance`` checks. A leg with no
horizontal length (vertical) has no track direction: its swath is the square of half-width
``hypot(W, E)`` around the point (north-south, east-west sides; it holds every direction of
the rectangle), at the lower of its two altitudes. ``W == 0`` and ``E == 0`` give exactly
``segment_clearance`` of the leg.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gcs_planner.terrain.clearance.exact import segment_clearance
from gcs_planner.terrain.clearance.geometry import check_legs
from gcs_planner.terrain.clearance.projected import swath_candidates
from gcs_planner.terrain.clearance.results import frozen
from gcs_planner.terrain.clearance.stretches import _owner, _tiles
from gcs_planner.terrain.dem import EDGE_TOLERANCE, Dem, Terrain, TileSet, local_radii_m
from gcs_planner.terrain.interp import bilinear
from gcs_planner.terrain.projected import ProjectedDem

__all__ = ["SwathClearance", "swath_clearance"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

POINT_LEG_M = 1e-6
"""A leg shorter than this horizontally has no track direction: its swath is a square."""

_NUDGE = 1e-6  # post units: the step beside a candidate at which tile ownership is read
_SNAP = 1e-9  # post units: an ownership line this close to a post line is that line


@dataclass(frozen=True, slots=True)
class SwathClearance:
    """Per-leg clearance of a swath; every array is read-only with shape ``(L,)``.

    Attributes
    ----------
    min_clearance_m : exact lowest ``alt - ground`` over the swath's known ground, metres
        (NaN if no part of the swath had ground data).
    min_lat, min_lon : where that minimum lies, degrees; ground_m : the DEM height there.
    unknown : True if part of the swath lies on a void or off the DEM (not proven), as
        ``PathClearance.unknown``; the minimum is then over the known part only.
    """

    min_clearance_m: FloatArray
    min_lat: FloatArray
    min_lon: FloatArray
    ground_m: FloatArray
    unknown: BoolArray


@dataclass(frozen=True, slots=True)
class _Rects:
    """Rectangles ``(K,)`` of swaths: their leg, centre line ``p0 -> p1`` (lat, lon deg) of
    ``length`` metres with altitude ``z0 -> z1``, half-width ``width`` metres, along-track
    unit ``u`` (east, north), across-track ``across`` (lat, lon degrees per metre, left of
    track) and metres per degree ``k`` (north, east) of the leg's frame."""

    leg: IntArray
    p0: FloatArray
    p1: FloatArray
    z0: FloatArray
    z1: FloatArray
    length: FloatArray
    width: FloatArray
    u: FloatArray
    across: FloatArray
    k: FloatArray

    def corners(self) -> FloatArray:
        """(K, 4, 2) lat/lon of each rectangle's corners."""
        off = self.across * self.width[:, None]
        return np.stack([self.p0 + off, self.p0 - off, self.p1 + off, self.p1 - off], axis=1)


def _per_leg(value: float | ArrayLike, n: int, name: str) -> FloatArray:
    v = np.broadcast_to(np.asarray(value, dtype=np.float64), (n,))
    if not np.all(np.isfinite(v) & (v >= 0)):
        raise ValueError(f"{name} must be finite and >= 0")
    return v


def _rects(a: FloatArray, b: FloatArray, half: FloatArray, extend: FloatArray) -> _Rects:
    n = a.shape[0]
    k = np.radians(np.array([local_radii_m(float(lat)) for lat in a[:, 0]]).reshape(n, 2))
    d = b[:, :2] - a[:, :2]
    east, north = d[:, 1] * k[:, 1], d[:, 0] * k[:, 0]
    length = np.hypot(east, north)
    radius = np.hypot(half, extend)
    point = (length < POINT_LEG_M) & (radius > 0)
    safe = np.where(length > 0, length, 1.0)
    u = np.where(point[:, None], [1.0, 0.0], np.column_stack([east, north]) / safe[:, None])
    step = np.where(point[:, None], np.column_stack([np.zeros(n), 1.0 / k[:, 1]]),
                    d / safe[:, None])  # lat, lon degrees per metre along track
    across = np.column_stack([u[:, 0] / k[:, 0], -u[:, 1] / k[:, 1]])
    width = np.where(point, radius, half)
    line, ext = ~point, ~point & (extend > 0)
    lowest = np.minimum(a[:, 2], b[:, 2])
    ends = extend[:, None] * step
    # (legs, p0, p1, z0, z1, length): before the start, the leg, after the end, squares
    parts = [
        (ext, a[:, :2] - ends, a[:, :2], a[:, 2], a[:, 2], extend),
        (line, a[:, :2], b[:, :2], a[:, 2], b[:, 2], length),
        (ext, b[:, :2], b[:, :2] + ends, b[:, 2], b[:, 2], extend),
        (point, a[:, :2] - radius[:, None] * step, a[:, :2] + radius[:, None] * step,
         lowest, lowest, 2.0 * radius),
    ]
    leg = np.concatenate([np.flatnonzero(m) for m, *_ in parts])

    def cat(i: int) -> FloatArray:
        return np.concatenate([p[i][p[0]] for p in parts])

    return _Rects(leg, cat(1), cat(2), cat(3), cat(4), cat(5), width[leg], u[leg],
                  across[leg], k[leg])


def _edges(r: _Rects) -> tuple[FloatArray, FloatArray, IntArray]:
    """Edges of the rectangles as legs (M, 3) and their swath; a zero-width rectangle is
    its centre line alone."""
    off = r.across * r.width[:, None]
    wide = r.width > 0
    lo, hi = r.p0 - off, r.p1 - off
    starts = [r.p0 + off, lo[wide], lo[wide], hi[wide]]
    stops = [r.p1 + off, hi[wide], (r.p0 + off)[wide], (r.p1 + off)[wide]]
    z_start = [r.z0, r.z0[wide], r.z0[wide], r.z1[wide]]
    z_stop = [r.z1, r.z1[wide], r.z0[wide], r.z1[wide]]
    legs = [r.leg] + [r.leg[wide]] * 3
    a = np.column_stack([np.concatenate(starts), np.concatenate(z_start)])
    b = np.column_stack([np.concatenate(stops), np.concatenate(z_stop)])
    return a, b, np.concatenate(legs)


def _lines(dem: Dem, tiles: tuple[Dem, ...], tile_set: bool, axis: int) -> FloatArray:
    """Sorted fractional post indices along ``axis`` (0 rows, 1 columns) of ``dem``'s post
    lines and of the ownership lines that cross its reach."""
    size = dem.shape[axis]
    tol = EDGE_TOLERANCE
    if axis == 0:
        def index(deg: FloatArray) -> FloatArray:
            return (dem.lat0 - deg) / dem.dlat
    else:
        def index(deg: FloatArray) -> FloatArray:
            return (deg - dem.lon0) / dem.dlon
    def reach(q: Dem) -> tuple[float, float]:
        b, spacing = q.bounds, (q.dlat if axis == 0 else q.dlon)
        low, high = (b.south, b.north) if axis == 0 else (b.west, b.east)
        return low - tol * spacing, high + tol * spacing

    extra = index(np.array([e for q in (tiles if tile_set else (dem,)) for e in reach(q)]))
    if tile_set:  # the 1-degree cells that hand the ground from tile to tile
        low, high = reach(dem)
        extra = np.concatenate([extra, index(np.arange(np.ceil(low), np.floor(high) + 1.0))])
    extra = extra[(extra >= -tol) & (extra <= size - 1 + tol)]
    extra = np.where(np.abs(extra - np.rint(extra)) < _SNAP, np.rint(extra), extra)
    return np.unique(np.concatenate([np.arange(size, dtype=np.float64), extra]))


def _inside(r: _Rects, dem: Dem, rows: FloatArray, cols: FloatArray
            ) -> tuple[IntArray, FloatArray, FloatArray, FloatArray]:
    """Crossings of ``rows`` x ``cols`` (post indices) strictly inside each rectangle:
    (rectangle, row index, column index, along-track metres from its ``p0``)."""
    corners = r.corners()
    ri = (dem.lat0 - corners[..., 0]) / dem.dlat
    ci = (corners[..., 1] - dem.lon0) / dem.dlon
    i0, i1 = np.searchsorted(rows, ri.min(1), "left"), np.searchsorted(rows, ri.max(1), "right")
    j0, j1 = np.searchsorted(cols, ci.min(1), "left"), np.searchsorted(cols, ci.max(1), "right")
    nr, nc = np.maximum(i1 - i0, 0), np.maximum(j1 - j0, 0)
    count = np.where((r.width > 0) & (r.length > 0), nr * nc, 0)
    rect = np.repeat(np.arange(count.size), count)
    local = np.arange(rect.size) - np.repeat(np.cumsum(count) - count, count)
    rr = rows[i0[rect] + local // nc[rect]]
    cc = cols[j0[rect] + local % nc[rect]]
    north = (dem.lat0 - rr * dem.dlat - r.p0[rect, 0]) * r.k[rect, 0]
    east = (dem.lon0 + cc * dem.dlon - r.p0[rect, 1]) * r.k[rect, 1]
    u = r.u[rect]
    s = east * u[:, 0] + north * u[:, 1]
    w = north * u[:, 0] - east * u[:, 1]
    keep = (s > 0) & (s < r.length[rect]) & (np.abs(w) < r.width[rect])
    return rect[keep], rr[keep], cc[keep], s[keep]


def _candidates(r: _Rects, terrain: Terrain, tiles: tuple[Dem, ...]
                ) -> tuple[IntArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Every tile's candidates strictly inside the rectangles: (leg, clearance, lat, lon,
    ground), ground NaN where a void post is next to it."""
    tile_set = isinstance(terrain, TileSet)
    out: list[tuple[IntArray, FloatArray, FloatArray, FloatArray, FloatArray]] = []
    for index, dem in enumerate(tiles):
        rows, cols = _lines(dem, tiles, tile_set, 0), _lines(dem, tiles, tile_set, 1)
        rect, rr, cc, s = _inside(r, dem, rows, cols)
        if tile_set and rect.size:
            owned = np.zeros(rect.size, dtype=bool)
            for dr, dc in ((-1, -1), (-1, 1), (1, -1), (1, 1)):
                lat, lon = dem.post_lat_lon(rr + dr * _NUDGE, cc + dc * _NUDGE)
                owned |= _owner(terrain, tiles, lat, lon) == index
            rect, rr, cc, s = rect[owned], rr[owned], cc[owned], s[owned]
        lat, lon = dem.post_lat_lon(rr, cc)
        ground = bilinear(dem.heights, rr, cc)
        z = r.z0[rect] + (r.z1[rect] - r.z0[rect]) * (s / r.length[rect])
        out.append((r.leg[rect], z - ground, lat, lon, ground))
    leg, clear, lat, lon, ground = (np.concatenate(parts) for parts in zip(*out, strict=True))
    return leg, clear, lat, lon, ground


def swath_clearance(a: ArrayLike, b: ArrayLike, terrain: Terrain, *,
                    half_width_m: float | ArrayLike, extend_m: float | ArrayLike = 0.0
                    ) -> SwathClearance:
    """Exact lowest ``alt - ground`` over the swath of each leg ``a[i] -> b[i]``.

    Parameters
    ----------
    a, b : (L, 3) arrays of (lat deg, lon deg, alt AMSL m), as ``segment_clearance``.
    terrain : a ``Dem``, ``TileSet`` or ``ProjectedDem`` (whose swath is proven on its own
        grid within ``projected.clearance_bound_m`` and micrometres: ``projected``).
    half_width_m : W, metres either side of the leg (scalar or (L,), >= 0).
    extend_m : E, metres before the start (at the start altitude) and after the end (at
        the end altitude) (scalar or (L,), >= 0).

    Raises ``ValueError`` for malformed legs or a negative or non-finite W or E, and
    ``TypeError`` if ``terrain`` is not a ``Dem``, ``TileSet`` or ``ProjectedDem``.
    """
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3 or a.shape != b.shape or a.shape[0] < 1:
        raise ValueError(f"leg ends must be two (L >= 1, 3) arrays, got {a.shape}, {b.shape}")
    check_legs(a, b)
    n = a.shape[0]
    half = _per_leg(half_width_m, n, "half_width_m")
    extend = _per_leg(extend_m, n, "extend_m")
    tiles = () if isinstance(terrain, ProjectedDem) else _tiles(terrain)
    rects = _rects(a, b, half, extend)
    ea, eb, edge_leg = _edges(rects)
    edges = segment_clearance(ea, eb, terrain)
    if isinstance(terrain, ProjectedDem):
        leg, clear, lat, lon, ground = swath_candidates(rects, terrain)
    else:
        leg, clear, lat, lon, ground = _candidates(rects, terrain, tiles)
    unknown = np.zeros(n, dtype=bool)
    np.logical_or.at(unknown, edge_leg, edges.unknown)
    unknown[leg[np.isnan(ground)]] = True
    # edges first: on a tie the edge's point is reported (W = 0 is segment_clearance's)
    leg = np.concatenate([edge_leg, leg])
    clear = np.concatenate([edges.min_clearance_m, clear])
    lat = np.concatenate([edges.min_lat, lat])
    lon = np.concatenate([edges.min_lon, lon])
    ground = np.concatenate([edges.ground_m, ground])
    known = np.where(np.isnan(clear), np.inf, clear)
    order = np.lexsort((known, leg))
    first = order[np.searchsorted(leg[order], np.arange(n))]
    found = np.isfinite(known[first])

    def pick(values: FloatArray) -> FloatArray:
        return frozen(np.where(found, values[first], np.nan), np.float64)

    return SwathClearance(min_clearance_m=pick(clear), min_lat=pick(lat), min_lon=pick(lon),
                          ground_m=pick(ground), unknown=frozen(unknown, bool))
