"""Exact height above ground along the straight legs of a geodetic path over a DEM.

A leg runs linearly in (lat, lon, alt) with its fraction t. Cut at every post row and column
it crosses (and at tile edges and seams), each piece lies inside one DEM cell, where the
bilinear ground is a quadratic of t; the clearance ``alt - ground`` then has its extremes at
a piece's ends or its vertex, in closed form. So the lowest clearance of a leg is exact, not
sampled: no crest can hide between samples. ``sample_legs`` remains for drawing and for
independent (brute-force) checks; no sampler decides safety.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import FunctionType

import numpy as np
import pymap3d
from numpy.typing import ArrayLike, NDArray

from gcs_planner.jit import compiled, inlined
from gcs_planner.terrain.dem import EDGE_TOLERANCE, Dem, Terrain, TileSet
from gcs_planner.terrain.interp import cell_bilinear

__all__ = ["LegClearance", "LegSamples", "PathClearance", "VERTICAL_LEG_M", "leg_clearance",
           "segment_clearance", "terminal_legs", "sample_legs"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

VERTICAL_LEG_M = 1.0
"""The takeoff and landing legs are the leading (trailing) legs that stay within this distance,
horizontally, of the path's first (last) point: the climb over home to the first waypoint, a
final descent over the landing point. They are judged only for staying above ground, since
being below the clearance there is the point of taking off and landing."""


def _frozen(a: ArrayLike, dtype: type) -> NDArray:
    out: NDArray = np.array(a, dtype=dtype)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True)
class LegSamples:
    """Points every <= ``step_m`` along each leg, both ends included; all arrays ``(S,)``.

    ``leg`` is the leg index (0 = points[0] -> points[1]), ``fraction`` runs 0..1 along it;
    ``lat``/``lon`` degrees and ``alt_amsl_m`` metres vary linearly along the leg.
    """

    leg: IntArray
    fraction: FloatArray
    lat: FloatArray
    lon: FloatArray
    alt_amsl_m: FloatArray
    starts: IntArray  # (L,) index of each leg's first sample
    horizontal_m: FloatArray  # (L,) ground distance of each leg


@dataclass(frozen=True, slots=True)
class LegClearance:
    """Clearance of one leg; the ``min_*`` position is NaN when no part had ground data."""

    index: int
    min_clearance_m: float
    min_lat: float
    min_lon: float
    min_fraction: float
    ground_m: float
    max_agl_m: float
    horizontal_m: float
    length_m: float
    unknown: bool
    terminal: bool


@dataclass(frozen=True, slots=True)
class PathClearance:
    """Per-leg clearance of a path; every array is read-only with shape ``(L,)`` for L legs.

    Attributes
    ----------
    min_clearance_m : exact lowest ``alt - ground`` over the leg's known ground, metres
        (negative = below ground; NaN if no part of the leg had ground data).
    min_lat, min_lon, min_fraction : where that minimum lies (degrees; 0..1 along the leg).
    ground_m : DEM height there, metres.
    max_agl_m : exact highest ``alt - ground`` over the leg's known ground (-inf: no data).
    horizontal_m : ground distance of the leg (WGS84, local ENU at its start), metres.
    length_m : 3-D length, ``hypot(horizontal_m, climb)``, metres.
    n_pieces : pieces the leg was cut into (one per DEM cell it passes through).
    unknown : True if any part of the leg lies on a void or off the DEM (not proven).
    terminal : True for the takeoff and landing legs (``VERTICAL_LEG_M``), which must only
        stay above ground.
    """

    min_clearance_m: FloatArray
    min_lat: FloatArray
    min_lon: FloatArray
    min_fraction: FloatArray
    ground_m: FloatArray
    max_agl_m: FloatArray
    horizontal_m: FloatArray
    length_m: FloatArray
    n_pieces: IntArray
    unknown: BoolArray
    terminal: BoolArray

    @property
    def n_legs(self) -> int:
        return int(self.min_clearance_m.shape[0])

    @property
    def min_clearance(self) -> float:
        """Lowest clearance over the en-route (non-terminal) legs, metres; NaN if none known."""
        values = self.min_clearance_m[~self.terminal]
        known = values[~np.isnan(values)]
        return float(known.min()) if known.size else math.nan

    @property
    def lowest_leg(self) -> int | None:
        """Index of the en-route leg with the lowest known clearance (None if there is none)."""
        values = np.where(self.terminal | np.isnan(self.min_clearance_m), np.inf,
                          self.min_clearance_m)
        return int(np.argmin(values)) if np.isfinite(values).any() else None

    def violations(self, required_m: float) -> BoolArray:
        """Legs that do not prove their clearance: en-route legs below ``required_m``,
        terminal legs below ground, and any leg on a void or off the DEM."""
        need = np.where(self.terminal, 0.0, required_m)
        low = ~(self.min_clearance_m >= need)  # NaN counts as a violation
        return low | self.unknown

    def leg(self, i: int) -> LegClearance:
        """The scalar record of leg ``i`` (for tables and messages)."""
        return LegClearance(
            index=i,
            min_clearance_m=float(self.min_clearance_m[i]),
            min_lat=float(self.min_lat[i]),
            min_lon=float(self.min_lon[i]),
            min_fraction=float(self.min_fraction[i]),
            ground_m=float(self.ground_m[i]),
            max_agl_m=float(self.max_agl_m[i]),
            horizontal_m=float(self.horizontal_m[i]),
            length_m=float(self.length_m[i]),
            unknown=bool(self.unknown[i]),
            terminal=bool(self.terminal[i]),
        )

    def legs(self) -> tuple[LegClearance, ...]:
        return tuple(self.leg(i) for i in range(self.n_legs))


def _check_legs(a: FloatArray, b: FloatArray) -> None:
    for ends in (a, b):
        if not np.all(np.isfinite(ends)):
            raise ValueError("points must be finite")
        if np.any(np.abs(ends[:, 0]) > 90):
            raise ValueError("latitudes must lie in -90..90 degrees")
    if np.any(np.abs(b[:, 1] - a[:, 1]) > 180):
        raise ValueError("legs must not cross the antimeridian (longitude jump > 180 degrees)")


def _check_points(points: ArrayLike) -> FloatArray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2:
        raise ValueError(f"points must have shape (N >= 2, 3) as (lat, lon, alt), got {p.shape}")
    _check_legs(p[:-1], p[1:])
    return p


def sample_legs(points: ArrayLike, *, step_m: float) -> LegSamples:
    """Sample every leg of ``points`` ``(N, 3)`` (lat deg, lon deg, alt AMSL m) every <= step_m.

    Positions interpolate linearly in lat/lon, as autopilots track a leg in a local flat
    north-east frame; for legs under 10 km this is within ~2 m of the geodesic.

    Raises ``ValueError`` for a malformed path or ``step_m <= 0``.
    """
    if not step_m > 0:
        raise ValueError(f"step_m must be > 0, got {step_m}")
    p = _check_points(points)
    a, b = p[:-1], p[1:]
    e, n, _ = pymap3d.geodetic2enu(b[:, 0], b[:, 1], 0.0, a[:, 0], a[:, 1], 0.0)
    horizontal = np.hypot(e, n)
    counts = np.maximum(np.ceil(horizontal / step_m).astype(np.intp) + 1, 2)
    starts = np.concatenate(([0], np.cumsum(counts)[:-1])).astype(np.intp)
    leg = np.repeat(np.arange(len(counts), dtype=np.intp), counts)
    fraction = (np.arange(leg.size) - starts[leg]) / (counts[leg] - 1.0)
    pos = a[leg] + fraction[:, None] * (b - a)[leg]
    return LegSamples(
        leg=_frozen(leg, np.intp), fraction=_frozen(fraction, np.float64),
        lat=_frozen(pos[:, 0], np.float64), lon=_frozen(pos[:, 1], np.float64),
        alt_amsl_m=_frozen(pos[:, 2], np.float64), starts=_frozen(starts, np.intp),
        horizontal_m=_frozen(horizontal, np.float64),
    )


def _tiles(terrain: Terrain) -> tuple[Dem, ...]:
    if isinstance(terrain, TileSet):
        return terrain.tiles
    if isinstance(terrain, Dem):
        return (terrain,)
    raise TypeError(f"exact clearance needs a Dem or TileSet, got {type(terrain).__name__}")


def _crossings(ua: FloatArray, ub: FloatArray, lo: float, hi: float
               ) -> tuple[IntArray, FloatArray]:
    """(leg, t) wherever ``u = ua + t (ub - ua)`` passes an integer in ``[lo, hi]``."""
    low = np.maximum(np.ceil(np.minimum(ua, ub)), lo)
    high = np.minimum(np.floor(np.maximum(ua, ub)), hi)
    count = np.where(ua != ub, np.maximum(high - low + 1.0, 0.0), 0.0).astype(np.intp)
    leg = np.repeat(np.arange(ua.size), count)
    first = np.repeat(np.cumsum(count) - count, count)
    k = low[leg] + (np.arange(leg.size) - first)
    return leg, (k - ua[leg]) / (ub - ua)[leg]


def _levels(ua: FloatArray, ub: FloatArray, levels: tuple[float, ...]
            ) -> tuple[IntArray, FloatArray]:
    """(leg, t) wherever ``u`` passes one of ``levels`` strictly inside the leg."""
    legs, ts = [], []
    for c in levels:
        hit = np.flatnonzero((ua - c) * (ub - c) < 0)
        legs.append(hit)
        ts.append((c - ua[hit]) / (ub - ua)[hit])
    return np.concatenate(legs), np.concatenate(ts)


def _hand_overs(a: FloatArray, b: FloatArray, tiles: tuple[Dem, ...]
                ) -> tuple[IntArray, FloatArray]:
    """Leg fractions where the tile answering the ground may change, sorted by leg then t.

    Both ends of every leg, whole degrees of lat/lon (a tile set hands each 1-degree cell to
    its own tile) and each tile's outer edge (with its tolerance band); between two of these
    one tile, or none, owns the whole stretch.
    """
    n = a.shape[0]
    legs = [np.arange(n), np.arange(n)]
    ts = [np.zeros(n), np.ones(n)]
    for u, lo, hi in ((0, -90.0, 90.0), (1, -180.0, 360.0)):
        leg, t = _crossings(a[:, u], b[:, u], lo, hi)
        legs.append(leg)
        ts.append(t)
    for dem in tiles:
        rows, cols = dem.shape
        ra, rb = (dem.lat0 - a[:, 0]) / dem.dlat, (dem.lat0 - b[:, 0]) / dem.dlat
        ca, cb = (a[:, 1] - dem.lon0) / dem.dlon, (b[:, 1] - dem.lon0) / dem.dlon
        for ua, ub, size in ((ra, rb, rows), (ca, cb, cols)):
            leg, t = _levels(ua, ub, (-EDGE_TOLERANCE, size - 1 + EDGE_TOLERANCE))
            legs.append(leg)
            ts.append(t)
    leg = np.concatenate(legs)
    t = np.clip(np.concatenate(ts), 0.0, 1.0)
    order = np.lexsort((t, leg))
    return leg[order], t[order]


# ``cell_bilinear`` itself, inlined into the walk under a name of this module (numba calls
# only compiled functions, and ``inlined`` binds the compiled one to the module's name).
_cell = inlined(FunctionType(cell_bilinear.__code__, globals(), "_cell"))


@compiled
def _walk_cells(heights: FloatArray, lat0: float, lon0: float, dlat: float, dlon: float,
                a: FloatArray, d: FloatArray, t0: FloatArray, t1: FloatArray,
                out: FloatArray, unknown: BoolArray, pieces: IntArray
                ) -> None:  # pragma: no cover - compiled
    """Exact extremes of ``alt - ground`` on stretches ``[t0, t1]`` of legs ``a + t d``.

    Each stretch is cut at every post row and column it crosses (two merged, ordered runs of
    crossings); inside one cell the bilinear ground is ``A + B fr + C fc + D fr fc`` with fr,
    fc linear in the piece's own fraction s, so ``alt - ground`` is ``q2 s^2 + q1 s + q0``,
    whose extremes lie at s = 0, s = 1 or the vertex ``-q1 / (2 q2)``. Writes, per stretch,
    ``out[i] = (lowest, its t, ground there, highest)`` over cells with four known posts,
    ``unknown[i]`` if some cell had a void post, and ``pieces[i]``. Queries are clamped to
    the posts (the tolerance band at the tile's edge), as ``Dem.height`` clamps them, and the
    ground in a cell is ``Dem.height``'s own formula (``terrain.interp``).
    """
    rows, cols = heights.shape
    for i in range(a.shape[0]):
        ra, rd = (lat0 - a[i, 0]) / dlat, -d[i, 0] / dlat
        ca, cd = (a[i, 1] - lon0) / dlon, d[i, 1] / dlon
        ta, tb = t0[i], t1[i]
        # crossings of post rows (k_r) and columns (k_c), walked in increasing t
        r_lo, r_hi = min(ra + ta * rd, ra + tb * rd), max(ra + ta * rd, ra + tb * rd)
        c_lo, c_hi = min(ca + ta * cd, ca + tb * cd), max(ca + ta * cd, ca + tb * cd)
        kr0, kr1 = max(math.ceil(r_lo), 0), min(math.floor(r_hi), rows - 1)
        kc0, kc1 = max(math.ceil(c_lo), 0), min(math.floor(c_hi), cols - 1)
        nr = max(kr1 - kr0 + 1, 0) if rd != 0.0 else 0
        nc = max(kc1 - kc0 + 1, 0) if cd != 0.0 else 0
        jr, jc = 0, 0
        low, low_t, low_g, high = math.inf, ta, math.nan, -math.inf
        void = False
        count = 0
        start = ta
        while True:
            tr = math.inf
            if jr < nr:
                k = kr0 + jr if rd > 0 else kr1 - jr
                tr = (k - ra) / rd
            tc = math.inf
            if jc < nc:
                k = kc0 + jc if cd > 0 else kc1 - jc
                tc = (k - ca) / cd
            if tr <= tc:
                stop = tr
                jr += 1
            else:
                stop = tc
                jc += 1
            last = not stop < tb
            if last:
                stop = tb
            stop = max(stop, start)
            if stop > start:
                count += 1
            tm = 0.5 * (start + stop)
            rm = min(max(ra + tm * rd, 0.0), rows - 1.0)
            cm = min(max(ca + tm * cd, 0.0), cols - 1.0)
            r0, c0 = min(int(rm), rows - 2), min(int(cm), cols - 2)
            h00, h01 = heights[r0, c0], heights[r0, c0 + 1]
            h10, h11 = heights[r0 + 1, c0], heights[r0 + 1, c0 + 1]
            if math.isnan(h00) or math.isnan(h01) or math.isnan(h10) or math.isnan(h11):
                void = True
            else:
                fra = min(max(min(max(ra + start * rd, 0.0), rows - 1.0) - r0, 0.0), 1.0)
                frb = min(max(min(max(ra + stop * rd, 0.0), rows - 1.0) - r0, 0.0), 1.0)
                fca = min(max(min(max(ca + start * cd, 0.0), cols - 1.0) - c0, 0.0), 1.0)
                fcb = min(max(min(max(ca + stop * cd, 0.0), cols - 1.0) - c0, 0.0), 1.0)
                dfr, dfc = frb - fra, fcb - fca
                cb, cc, cdd = h10 - h00, h01 - h00, h00 - h01 - h10 + h11
                q2 = -cdd * dfr * dfc
                q1 = (stop - start) * d[i, 2] - cb * dfr - cc * dfc - cdd * (fra * dfc + fca * dfr)
                vertex = 0.0
                if q2 != 0.0:
                    vertex = min(max(-q1 / (2.0 * q2), 0.0), 1.0)
                for j in range(3):
                    sj = 0.0 if j == 0 else (1.0 if j == 1 else vertex)
                    ground = _cell(h00, h01, h10, h11, fra + sj * dfr, fca + sj * dfc)
                    t = start + sj * (stop - start)
                    value = a[i, 2] + t * d[i, 2] - ground
                    if value < low:
                        low, low_t, low_g = value, t, ground
                    if value > high:
                        high = value
            if last:
                break
            start = stop
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = low, low_t, low_g, high
        unknown[i] = void
        pieces[i] = max(count, 1)


@dataclass(frozen=True, slots=True)
class _Stretches:
    """Stretches of legs owned by one tile (or none): their leg, the lowest and highest
    clearance on each and where (leg fraction), whether any ground was unknown; ``(K,)``."""

    leg: IntArray
    low: FloatArray
    low_t: FloatArray
    low_ground: FloatArray
    high: FloatArray
    unknown: BoolArray
    pieces: IntArray


def _stretches(a: FloatArray, b: FloatArray, terrain: Terrain) -> _Stretches:
    tiles = _tiles(terrain)
    leg, t = _hand_overs(a, b, tiles)
    same = leg[1:] == leg[:-1]
    leg, t0, t1 = leg[:-1][same], t[:-1][same], t[1:][same]
    d = b - a
    mid = 0.5 * (t0 + t1)
    lat_m, lon_m = a[leg, 0] + mid * d[leg, 0], a[leg, 1] + mid * d[leg, 1]
    if isinstance(terrain, TileSet):
        owner = terrain.owner(lat_m, lon_m)
    else:
        owner = np.where(tiles[0].contains(lat_m, lon_m), 0, -1)
    k = leg.size
    out = np.full((k, 4), np.nan)
    out[:, 1] = mid
    unknown, pieces = owner < 0, np.ones(k, dtype=np.intp)
    for i in np.unique(owner[owner >= 0]):
        sel = np.flatnonzero(owner == i)
        dem = tiles[i]
        part, void, count = np.empty((sel.size, 4)), np.empty(sel.size, bool), np.empty(
            sel.size, np.intp)
        _walk_cells(dem.heights, dem.lat0, dem.lon0, dem.dlat, dem.dlon,
                    np.ascontiguousarray(a[leg[sel]]), np.ascontiguousarray(d[leg[sel]]),
                    t0[sel], t1[sel], part, void, count)
        out[sel], unknown[sel], pieces[sel] = part, void, count
    low = np.where(np.isfinite(out[:, 0]), out[:, 0], np.nan)
    high = np.where(np.isfinite(out[:, 3]), out[:, 3], np.nan)
    return _Stretches(leg, low, out[:, 1], out[:, 2], high, unknown, pieces)


def terminal_legs(points: ArrayLike) -> BoolArray:
    """(L,) the takeoff and landing legs of a path (N, 3): the leading (trailing) legs that
    stay within ``VERTICAL_LEG_M`` horizontally of its first (last) point."""
    p = _check_points(points)

    def near(origin: FloatArray) -> BoolArray:
        e, n, _ = pymap3d.geodetic2enu(p[:, 0], p[:, 1], 0.0, origin[0], origin[1], 0.0)
        return np.hypot(e, n) < VERTICAL_LEG_M

    lead = np.logical_and.accumulate(near(p[0])[1:])
    trail = np.logical_and.accumulate(near(p[-1])[:-1][::-1])[::-1]
    return lead | trail


def leg_clearance(points: ArrayLike, terrain: Terrain) -> PathClearance:
    """Exact lowest (and highest) height above the DEM along each straight leg of a path.

    Parameters
    ----------
    points : (N, 3) array of (lat deg, lon deg, alt AMSL m), N >= 2; leg i joins points i,
        i+1 and runs linearly in lat, lon and altitude (as autopilots track it in a local
        flat frame; within ~2 m of the geodesic for legs under 10 km).
    terrain : a ``Dem`` or ``TileSet``; its bilinear surface is the ground (tile seams are
        handed over where ``TileSet.height`` hands them over, never averaged).

    Returns
    -------
    PathClearance
        Per leg: the exact minimum and where it lies, the highest AGL, lengths, whether any
        part of the leg lies on a void or off the DEM (``unknown``), and which legs are the
        takeoff and landing legs over the path's first and last point (``terminal``).

    Raises
    ------
    ValueError
        If ``points`` is malformed (shape, non-finite, latitude range, antimeridian).
    TypeError
        If ``terrain`` is neither a ``Dem`` nor a ``TileSet``.
    """
    p = _check_points(points)
    return segment_clearance(p[:-1], p[1:], terrain, terminal=terminal_legs(p))


def segment_clearance(a: ArrayLike, b: ArrayLike, terrain: Terrain, *,
                      terminal: ArrayLike | None = None) -> PathClearance:
    """``leg_clearance`` of separate legs ``a[i] -> b[i]``, (L, 3) each (e.g. a DO_JUMP's
    leg back, or chords that share no ends); ``terminal`` marks takeoff/landing legs
    (default none)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3 or a.shape != b.shape or a.shape[0] < 1:
        raise ValueError(f"leg ends must be two (L >= 1, 3) arrays, got {a.shape}, {b.shape}")
    _check_legs(a, b)
    n = a.shape[0]
    e, nn, _ = pymap3d.geodetic2enu(b[:, 0], b[:, 1], 0.0, a[:, 0], a[:, 1], 0.0)
    horizontal = np.hypot(e, nn)
    pieces = _stretches(a, b, terrain)
    starts = np.searchsorted(pieces.leg, np.arange(n))
    known = np.where(np.isnan(pieces.low), np.inf, pieces.low)
    order = np.lexsort((known, pieces.leg))  # per leg, the lowest stretch first
    first = order[starts]
    found = np.isfinite(known[first])
    t = pieces.low_t[first]
    d = b - a

    def pick(values: FloatArray) -> FloatArray:
        return _frozen(np.where(found, values, np.nan), np.float64)

    high = np.fmax.reduceat(np.where(np.isnan(pieces.high), -np.inf, pieces.high), starts)
    flags = np.zeros(n, bool) if terminal is None else np.asarray(terminal, dtype=bool)
    return PathClearance(
        min_clearance_m=pick(pieces.low[first]), min_lat=pick(a[:, 0] + t * d[:, 0]),
        min_lon=pick(a[:, 1] + t * d[:, 1]), min_fraction=pick(t),
        ground_m=pick(pieces.low_ground[first]), horizontal_m=_frozen(horizontal, np.float64),
        length_m=_frozen(np.hypot(horizontal, d[:, 2]), np.float64),
        n_pieces=_frozen(np.add.reduceat(pieces.pieces, starts), np.intp),
        unknown=_frozen(np.logical_or.reduceat(pieces.unknown, starts), bool),
        max_agl_m=_frozen(high, np.float64), terminal=_frozen(flags, bool),
    )
