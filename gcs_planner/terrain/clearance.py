"""Exact height above ground along the straight legs of a geodetic path over a DEM.

A leg runs linearly in (lat, lon, alt) with its fraction t. Cut at every post row and column
it crosses (and at tile edges and seams), each piece lies inside one DEM cell, where the
bilinear ground is a quadratic of t; the clearance ``alt - ground`` then has its extremes at
a piece's ends or its vertex, in closed form. So the lowest clearance of a leg is exact, not
sampled: no crest can hide between samples. A leg flown above the vehicle's own terrain
(frame 10, ``terrain.terrain_follow``) is cut at the post lines of the vehicle's grid too,
where its altitude is piecewise quadratic as well, and is as exact. ``sample_legs`` remains
for drawing and for independent (brute-force) checks; no sampler decides safety.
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
from gcs_planner.terrain.terrain_follow import (
    MAX_PIECE_M,
    FollowedLegs,
    VehicleTerrain,
    grid_cell,
)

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


@inlined
def _axis_cell(u0: float, du: float, start: float, stop: float, size: int
               ) -> tuple[int, float, float]:  # pragma: no cover - compiled
    """Along one grid axis (index ``u0 + t du`` of ``size`` posts): the cell of the piece
    ``[start, stop]`` (taken at its middle, so a piece ending on a post line stays in its
    cell) and the piece's fractions in that cell at its two ends, clamped onto the posts."""
    um = min(max(u0 + 0.5 * (start + stop) * du, 0.0), size - 1.0)
    k = min(int(um), size - 2)
    fa = min(max(min(max(u0 + start * du, 0.0), size - 1.0) - k, 0.0), 1.0)
    fb = min(max(min(max(u0 + stop * du, 0.0), size - 1.0) - k, 0.0), 1.0)
    return k, fa, fb


@compiled
def _walk_cells(heights: FloatArray, lat0: float, lon0: float, dlat: float, dlon: float,
                own: FloatArray, a: FloatArray, d: FloatArray, oa: FloatArray, od: FloatArray,
                t0: FloatArray, t1: FloatArray, out: FloatArray, unknown: BoolArray,
                pieces: IntArray) -> None:  # pragma: no cover - compiled
    """Exact extremes of ``alt - ground`` on stretches ``[t0, t1]`` of legs ``a + t d``.

    ``alt`` is ``a[i, 2] + t d[i, 2]`` plus the bilinear surface of the grid ``own`` at
    fractional indices ``oa[i] + t od[i]``: the vehicle's own terrain for a leg flown above
    it (``terrain.terrain_follow``), a 2x2 grid of zeros with ``od = 0`` for a straight leg.
    Each stretch is cut at every post row and column of both grids it crosses (four merged,
    ordered runs of crossings); inside one cell of each, both bilinear surfaces are
    ``A + B fr + C fc + D fr fc`` with fr, fc linear in the piece's own fraction s, so
    ``alt - ground`` is ``q2 s^2 + q1 s + q0``, whose extremes lie at s = 0, s = 1 or the
    vertex ``-q1 / (2 q2)``. Writes, per stretch, ``out[i] = (lowest, its t, ground there,
    highest)`` over pieces with eight known posts, ``unknown[i]`` if some piece had a void
    post, and ``pieces[i]``. Queries are clamped to the posts (the tolerance band at the
    tile's edge), as ``Dem.height`` clamps them, and the ground in a cell is ``Dem.height``'s
    own formula (``terrain.interp``).
    """
    size = np.array([heights.shape[0], heights.shape[1], own.shape[0], own.shape[1]])
    base, slope = np.empty(4), np.empty(4)
    first, count_k, done = np.empty(4, np.int64), np.empty(4, np.int64), np.empty(4, np.int64)
    for i in range(a.shape[0]):
        base[0], slope[0] = (lat0 - a[i, 0]) / dlat, -d[i, 0] / dlat
        base[1], slope[1] = (a[i, 1] - lon0) / dlon, d[i, 1] / dlon
        base[2], slope[2], base[3], slope[3] = oa[i, 0], od[i, 0], oa[i, 1], od[i, 1]
        ta, tb = t0[i], t1[i]
        for k in range(4):  # the post lines each axis crosses, walked in increasing t
            ua, ub = base[k] + ta * slope[k], base[k] + tb * slope[k]
            lo, hi = max(math.ceil(min(ua, ub)), 0), min(math.floor(max(ua, ub)), size[k] - 1)
            first[k] = lo if slope[k] > 0 else hi
            count_k[k] = max(hi - lo + 1, 0) if slope[k] != 0.0 else 0
            done[k] = 0
        low, low_t, low_g, high = math.inf, ta, math.nan, -math.inf
        void = False
        count = 0
        start = ta
        while True:
            stop, axis = math.inf, -1
            for k in range(4):
                if done[k] < count_k[k]:
                    line = first[k] + done[k] if slope[k] > 0 else first[k] - done[k]
                    tk = (line - base[k]) / slope[k]
                    if tk < stop:
                        stop, axis = tk, k
            if axis >= 0:
                done[axis] += 1
            last = not stop < tb
            if last:
                stop = tb
            stop = max(stop, start)
            if stop > start:
                count += 1
            r0, fra, frb = _axis_cell(base[0], slope[0], start, stop, size[0])
            c0, fca, fcb = _axis_cell(base[1], slope[1], start, stop, size[1])
            x0, fxa, fxb = _axis_cell(base[2], slope[2], start, stop, size[2])
            y0, fya, fyb = _axis_cell(base[3], slope[3], start, stop, size[3])
            h00, h01 = heights[r0, c0], heights[r0, c0 + 1]
            h10, h11 = heights[r0 + 1, c0], heights[r0 + 1, c0 + 1]
            v00, v01, v10, v11 = own[x0, y0], own[x0, y0 + 1], own[x0 + 1, y0], own[x0 + 1, y0 + 1]
            if math.isnan(h00 + h01 + h10 + h11 + v00 + v01 + v10 + v11):
                void = True
            else:
                dfr, dfc, dfx, dfy = frb - fra, fcb - fca, fxb - fxa, fyb - fya
                gd, vd = h00 - h01 - h10 + h11, v00 - v01 - v10 + v11
                q2 = vd * dfx * dfy - gd * dfr * dfc
                q1 = ((stop - start) * d[i, 2]
                      + (v10 - v00) * dfx + (v01 - v00) * dfy + vd * (fxa * dfy + fya * dfx)
                      - (h10 - h00) * dfr - (h01 - h00) * dfc - gd * (fra * dfc + fca * dfr))
                vertex = 0.0
                if q2 != 0.0:
                    vertex = min(max(-q1 / (2.0 * q2), 0.0), 1.0)
                for j in range(3):
                    sj = 0.0 if j == 0 else (1.0 if j == 1 else vertex)
                    ground = _cell(h00, h01, h10, h11, fra + sj * dfr, fca + sj * dfc)
                    lift = _cell(v00, v01, v10, v11, fxa + sj * dfx, fya + sj * dfy)
                    t = start + sj * (stop - start)
                    value = a[i, 2] + t * d[i, 2] + lift - ground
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


def _piece_cuts(leg: IntArray, t: FloatArray, follow: BoolArray, horizontal: FloatArray
                ) -> tuple[IntArray, FloatArray]:
    """``leg, t`` (sorted) with terrain-following legs also cut every ``MAX_PIECE_M``."""
    parts = np.where(follow, np.ceil(horizontal / MAX_PIECE_M), 1.0).astype(np.intp)
    extra = np.maximum(parts - 1, 0)
    cut_leg = np.repeat(np.arange(parts.size), extra)
    k = np.arange(cut_leg.size) - np.repeat(np.cumsum(extra) - extra, extra) + 1
    leg, t = np.concatenate([leg, cut_leg]), np.concatenate([t, k / parts[cut_leg]])
    order = np.lexsort((t, leg))
    return leg[order], t[order]


_FLAT = np.zeros((2, 2))  # the vehicle's own terrain under a straight leg: none


def _split(leg: IntArray, t: FloatArray) -> tuple[IntArray, FloatArray, FloatArray]:
    """Stretches ``[t0, t1]`` between consecutive cuts (sorted by leg then t) of one leg."""
    same = leg[1:] == leg[:-1]
    return leg[:-1][same], t[:-1][same], t[1:][same]


@dataclass(frozen=True, slots=True)
class _Own:
    """Stretches of terrain-following legs in the vehicle's grid: the degree cell (``cell``,
    (K, 2)) of each, and its fractional post indices (north, east) at both ends (``xa``,
    ``xb``, (K, 2))."""

    cell: NDArray[np.int64]
    xa: FloatArray
    xb: FloatArray


def _own_ends(vehicle: VehicleTerrain, a: FloatArray, d: FloatArray, leg: IntArray,
              t0: FloatArray, t1: FloatArray) -> _Own:
    mid = 0.5 * (t0 + t1)
    lat_deg, lon_deg = grid_cell(a[leg, 0] + mid * d[leg, 0], a[leg, 1] + mid * d[leg, 1])
    ends = [np.column_stack(vehicle.post_index(a[leg, 0] + t * d[leg, 0],
                                               a[leg, 1] + t * d[leg, 1], lat_deg, lon_deg))
            for t in (t0, t1)]
    return _Own(np.column_stack([lat_deg, lon_deg]), ends[0], ends[1])


def _block_cuts(vehicle: VehicleTerrain, own: _Own, leg: IntArray, t0: FloatArray,
                t1: FloatArray) -> tuple[IntArray, FloatArray]:
    """Leg fractions where stretches pass from one of the vehicle's grid blocks to the next
    (its posts there may differ: ``VehicleTerrain``)."""
    legs, ts = [], []
    for axis, period in enumerate(vehicle.block_posts):
        at, frac = _crossings(own.xa[:, axis] / period, own.xb[:, axis] / period,
                              -math.inf, math.inf)
        legs.append(leg[at])
        ts.append(t0[at] + frac * (t1 - t0)[at])
    return np.concatenate(legs), np.concatenate(ts)


def _own_terrain(vehicle: VehicleTerrain, own: _Own, t0: FloatArray, t1: FloatArray,
                 block: tuple[int, int]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The vehicle's posts under stretches in one degree cell and grid block, and each
    stretch's post indices into them as ``oa + t od`` (leg fraction t), linear between the
    stretch's ends (``MAX_PIECE_M``)."""
    # the block's own cells only: an end a hair outside it (the vehicle's 1e-7 degree
    # positions) is clamped onto its edge, as the walk clamps onto the posts
    first = np.array(block) * np.array(vehicle.block_posts)
    last = first + np.array(vehicle.block_posts) - 1
    x0 = np.clip(np.floor(np.minimum(own.xa, own.xb).min(axis=0)), first, last).astype(np.int64)
    top = np.clip(np.floor(np.maximum(own.xa, own.xb).max(axis=0)), first, last).astype(np.int64)
    grid = vehicle.post_heights(int(own.cell[0, 0]), int(own.cell[0, 1]), block, int(x0[0]),
                                int(x0[1]), int(top[0] - x0[0]) + 2, int(top[1] - x0[1]) + 2)
    width = (t1 - t0)[:, None]
    od = np.where(width > 0, (own.xb - own.xa) / np.where(width > 0, width, 1.0), 0.0)
    oa = own.xa - x0 - t0[:, None] * od
    return np.ascontiguousarray(grid, dtype=np.float64), oa, od


def _stretches(a: FloatArray, b: FloatArray, terrain: Terrain,
               follow: FollowedLegs | None = None, horizontal: FloatArray | None = None
               ) -> _Stretches:
    tiles = _tiles(terrain)
    leg, t = _hand_overs(a, b, tiles)
    d = b - a
    base, step = a.copy(), d.copy()
    own: _Own | None = None
    flw = np.zeros(0, bool)
    if follow is not None:
        following = follow.legs
        horizontal = np.zeros(a.shape[0]) if horizontal is None else horizontal
        leg, t = _piece_cuts(leg, t, following, horizontal)
        s_leg, s_t0, s_t1 = _split(leg, t)
        on = following[s_leg]
        leg_f, t0_f, t1_f = s_leg[on], s_t0[on], s_t1[on]
        cut_leg, cut_t = _block_cuts(follow.vehicle, _own_ends(follow.vehicle, a, d, leg_f,
                                                               t0_f, t1_f), leg_f, t0_f, t1_f)
        order = np.lexsort((np.concatenate([t, cut_t]), np.concatenate([leg, cut_leg])))
        leg, t = np.concatenate([leg, cut_leg])[order], np.concatenate([t, cut_t])[order]
        agl = np.where(following[:, None], follow.agl_m, 0.0)
        base[:, 2] = np.where(following, agl[:, 0] + follow.offset_m, a[:, 2])
        step[:, 2] = np.where(following, agl[:, 1] - agl[:, 0], d[:, 2])
    leg, t0, t1 = _split(leg, t)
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
    # one kernel call per tile and, for terrain-following stretches, per cell and grid block
    keys = np.zeros((k, 6), np.int64)
    keys[:, 0] = owner
    if follow is not None:
        flw = follow.legs[leg]
        own = _own_ends(follow.vehicle, a, d, leg[flw], t0[flw], t1[flw])
        block = np.floor(0.5 * (own.xa + own.xb) / np.array(follow.vehicle.block_posts))
        keys[flw, 1:3], keys[flw, 3:5], keys[flw, 5] = own.cell, block, 1
    rank: IntArray = np.cumsum(flw).astype(np.intp) - 1
    for key in np.unique(keys[owner >= 0], axis=0):
        sel = np.flatnonzero((keys == key).all(axis=1))
        dem = tiles[key[0]]
        if key[5] and follow is not None and own is not None:
            j = rank[sel]
            grid, oa, od = _own_terrain(
                follow.vehicle, _Own(own.cell[j], own.xa[j], own.xb[j]), t0[sel], t1[sel],
                (int(key[3]), int(key[4])))
        else:
            grid, oa, od = _FLAT, np.zeros((sel.size, 2)), np.zeros((sel.size, 2))
        part, void, count = np.empty((sel.size, 4)), np.empty(sel.size, bool), np.empty(
            sel.size, np.intp)
        _walk_cells(dem.heights, dem.lat0, dem.lon0, dem.dlat, dem.dlon, grid,
                    np.ascontiguousarray(base[leg[sel]]), np.ascontiguousarray(step[leg[sel]]),
                    oa, od, t0[sel], t1[sel], part, void, count)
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
                      terminal: ArrayLike | None = None, follow: FollowedLegs | None = None
                      ) -> PathClearance:
    """``leg_clearance`` of separate legs ``a[i] -> b[i]``, (L, 3) each (e.g. a DO_JUMP's
    leg back, or chords that share no ends); ``terminal`` marks takeoff/landing legs
    (default none).

    ``follow`` marks legs flown above the vehicle's own terrain (frame 10,
    ``terrain.terrain_follow``): their altitude is the vehicle's bilinear terrain plus a
    height linear along the leg, not the line between ``a`` and ``b`` (whose altitudes then
    only give the leg's 3-D length), and the minimum is as exact as for a straight leg: the
    leg is cut at the post lines of both grids."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3 or a.shape != b.shape or a.shape[0] < 1:
        raise ValueError(f"leg ends must be two (L >= 1, 3) arrays, got {a.shape}, {b.shape}")
    _check_legs(a, b)
    n = a.shape[0]
    e, nn, _ = pymap3d.geodetic2enu(b[:, 0], b[:, 1], 0.0, a[:, 0], a[:, 1], 0.0)
    horizontal = np.hypot(e, nn)
    if follow is not None and follow.agl_m.shape != (n, 2):
        raise ValueError(f"follow.agl_m must have shape ({n}, 2), got {follow.agl_m.shape}")
    pieces = _stretches(a, b, terrain, follow, horizontal)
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
