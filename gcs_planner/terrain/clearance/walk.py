"""The exact walk of one leg's stretches through the DEM's cells, compiled (numba).

Inside one DEM cell (and one cell of the vehicle's own grid, for a leg flown above it) the
clearance ``alt - ground`` is a quadratic of the leg fraction, so its extremes on a piece
lie at the piece's ends or its vertex, in closed form: the walk is exact, not sampled.
"""

from __future__ import annotations

import math
from types import FunctionType

import numpy as np
from numpy.typing import NDArray

from gcs_planner.jit import compiled, inlined
from gcs_planner.terrain.interp import cell_bilinear

__all__ = ["walk_cells"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]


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
def walk_cells(heights: NDArray[np.floating], lat0: float, lon0: float, dlat: float, dlon: float,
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
            # posts as stored (float32 or float64), the arithmetic always in float64
            h00, h01 = float(heights[r0, c0]), float(heights[r0, c0 + 1])
            h10, h11 = float(heights[r0 + 1, c0]), float(heights[r0 + 1, c0 + 1])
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
