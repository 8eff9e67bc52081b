"""Where a leg is cut before the walk: tile hand-overs, degree lines, terrain-follow pieces.

Between two consecutive cuts one tile (or none) answers the ground of the whole stretch, so
the walk of a stretch reads one tile's posts; cuts are returned as ``(leg, t)`` pairs,
sorted by leg, then by the leg fraction ``t``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gcs_planner.terrain.dem import EDGE_TOLERANCE, Dem
from gcs_planner.terrain.terrain_follow import MAX_PIECE_M

__all__ = ["crossings", "hand_overs", "piece_cuts", "split", "sorted_cuts"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]


def crossings(ua: FloatArray, ub: FloatArray, lo: float, hi: float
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


def sorted_cuts(leg: IntArray, t: FloatArray) -> tuple[IntArray, FloatArray]:
    """``(leg, t)`` sorted by leg, then by t."""
    order = np.lexsort((t, leg))
    return leg[order], t[order]


def hand_overs(a: FloatArray, b: FloatArray, tiles: tuple[Dem, ...]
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
        leg, t = crossings(a[:, u], b[:, u], lo, hi)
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
    return sorted_cuts(np.concatenate(legs), np.clip(np.concatenate(ts), 0.0, 1.0))


def piece_cuts(leg: IntArray, t: FloatArray, follow: BoolArray, horizontal: FloatArray
               ) -> tuple[IntArray, FloatArray]:
    """``leg, t`` (sorted) with terrain-following legs also cut every ``MAX_PIECE_M``."""
    parts = np.where(follow, np.ceil(horizontal / MAX_PIECE_M), 1.0).astype(np.intp)
    extra = np.maximum(parts - 1, 0)
    cut_leg = np.repeat(np.arange(parts.size), extra)
    k = np.arange(cut_leg.size) - np.repeat(np.cumsum(extra) - extra, extra) + 1
    return sorted_cuts(np.concatenate([leg, cut_leg]), np.concatenate([t, k / parts[cut_leg]]))


def split(leg: IntArray, t: FloatArray) -> tuple[IntArray, FloatArray, FloatArray]:
    """Stretches ``[t0, t1]`` between consecutive cuts (sorted by leg then t) of one leg."""
    same = leg[1:] == leg[:-1]
    return leg[:-1][same], t[:-1][same], t[1:][same]
