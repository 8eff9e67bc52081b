"""The exact clearance proof over a ``ProjectedDem``: legs mapped onto the grid's own posts.

A leg runs linearly in (lat, lon, alt) with its fraction t, but its image ``P(t)`` in the
grid's (row, col) is curved (meridian convergence, scale change: a 5 km east-west leg at 45
degrees bows ~0.5 m off its chord in UTM). So each leg is cut into chords in t, and on a
chord ``[ta, tb]`` the post indices are taken linear in t between the exact images
``P(ta)``, ``P(tb)`` (pyproj, the same transformer ``ProjectedDem.height`` uses); the
altitude stays the leg's own, linear in t. On these chords the compiled cell walk
(``walk``) is exact as it is for a ``Dem``: cut at every post row and column, the ground of
each piece is a quadratic of t.

How close the chords are: a chord is halved until its deviation from ``P`` at its quarter
points and midpoint (same t, in grid metres) is at most ``CHORD_TOLERANCE_M / 2``. The
deviation of a chord from a curve is ``-(h^2/2) s(1-s) P''`` to second order, largest at
the midpoint; where ``P''`` changes sign on the chord the cubic term ``s(1-s)(1/2-s)``
takes over, whose largest value is within 3% of its value at the quarter points; higher
terms are smaller by the chord's length over the Earth's radius. So the chord in (row,
col) lies within ``delta = CHORD_TOLERANCE_M`` (1 mm, grid metres) of ``P(t)`` at every t:
position and parameterisation error together, since both are measured at the same t.

The bound this leaves: the ground is Lipschitz with the steepest slope ``G`` of the
bilinear surface (grid metres per grid metre, ``max_slope``), so every clearance the proof
reports, its minimum included, is within ``G * delta`` of the true clearance of the leg
(``clearance_bound_m``: 1 cm even on 84-degree cliffs). A chord, pyproj point or stretch
that leaves the posts (past ``EDGE_TOLERANCE``, the grid's edges are cut exactly on the
chords) or meets a NODATA post is unknown, as over a ``Dem``.

Swaths (``swath_clearance``): the argument of ``swath`` carries over on the grid. In one
cell, ``alt - ground`` is an affine function of lat/lon less a bilinear one of (x, y); over
a cell the affine part is affine in (x, y) within ``eps`` = climb gradient x cell
diagonal^2 x |D^2 F^-1| / 8 (micrometres for 30 m cells), so the minimum over the swath is
on its four edges (``segment_clearance`` above, ``G * delta``) or at a post strictly
inside it (``swath_candidates``: every post near the swath mapped back to lat/lon exactly
and tested in the swath's own frame), within ``G * delta + 2 eps``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from gcs_planner.terrain.clearance.cuts import _levels, sorted_cuts, split
from gcs_planner.terrain.clearance.follow import follow_cuts
from gcs_planner.terrain.clearance.stretches import (
    Grid,
    Stretches,
    horizontal_or_zero,
    leg_profile,
    walk_stretches,
)
from gcs_planner.terrain.dem import EDGE_TOLERANCE
from gcs_planner.terrain.interp import bilinear
from gcs_planner.terrain.projected import ProjectedDem
from gcs_planner.terrain.terrain_follow import FollowedLegs

if TYPE_CHECKING:
    from gcs_planner.terrain.clearance.swath import _Rects

__all__ = ["CHORD_TOLERANCE_M", "Chords", "chords", "clearance_bound_m", "max_slope",
           "projected_stretches", "swath_candidates"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

CHORD_TOLERANCE_M = 1e-3
"""delta: how far (grid metres) a chord in (row, col) may lie from the leg's true image."""

_MAX_HALVINGS = 48  # t resolution 2^-48: far below any chord that meets the tolerance
_PROBES = (0.25, 0.5, 0.75)  # where a chord's deviation is measured
_POSTS_PER_BATCH = 1 << 21  # swath candidates enumerated at once (memory)


class Chords:
    """Chords ``[t0, t1]`` of legs ``leg`` (sorted by leg, then t) and the exact post
    indices ``(row, col)`` of the leg at both ends (``p0``, ``p1``, (K, 2); NaN or inf
    where pyproj could not map the point)."""

    __slots__ = ("leg", "t0", "t1", "p0", "p1")

    def __init__(self, leg: IntArray, t0: FloatArray, t1: FloatArray, p0: FloatArray,
                 p1: FloatArray) -> None:
        self.leg, self.t0, self.t1, self.p0, self.p1 = leg, t0, t1, p0, p1

    def slope(self) -> FloatArray:
        """(K, 2) d(row, col)/dt on each chord."""
        return (self.p1 - self.p0) / (self.t1 - self.t0)[:, None]


def _index(dem: ProjectedDem, a: FloatArray, d: FloatArray, leg: IntArray, t: FloatArray
           ) -> FloatArray:
    """(K, 2) fractional (row, col) of legs ``a + t d`` at fractions ``t``."""
    r, c = dem.grid_index(a[leg, 0] + t * d[leg, 0], a[leg, 1] + t * d[leg, 1])
    return np.column_stack([r, c])


def chords(dem: ProjectedDem, a: FloatArray, b: FloatArray,
           tolerance_m: float = CHORD_TOLERANCE_M) -> Chords:
    """Cut legs ``a[i] -> b[i]`` (L, 3) into chords within ``tolerance_m`` (grid metres)
    of their image in the grid (module docstring). A chord whose ends or probes pyproj
    cannot map, or that lies wholly off the grid beyond its own deviation, is kept as it
    is (its ground is unknown either way)."""
    d = b - a
    metres = np.array(dem.spacing_m)  # (row, col) post spacing, grid metres
    rows, cols = dem.shape
    n = a.shape[0]
    leg = np.arange(n)
    t0, t1 = np.zeros(n), np.ones(n)
    p0, p1 = _index(dem, a, d, leg, t0), _index(dem, a, d, leg, t1)
    done: list[tuple[IntArray, FloatArray, FloatArray, FloatArray, FloatArray]] = []
    for level in range(_MAX_HALVINGS + 1):
        probes = [_index(dem, a, d, leg, t0 + s * (t1 - t0)) for s in _PROBES]
        dev = np.zeros(leg.size)
        for s, p in zip(_PROBES, probes, strict=True):
            off = (p - (p0 + s * (p1 - p0))) * metres
            dev = np.maximum(dev, np.hypot(off[:, 0], off[:, 1]))
        mid = probes[1]
        mapped = np.isfinite(dev)
        reach = 2.0 * np.where(mapped, dev, 0.0) / metres.min() + EDGE_TOLERANCE
        lo, hi = np.minimum(p0, p1), np.maximum(p0, p1)
        off_grid = ((hi[:, 0] < -reach) | (lo[:, 0] > rows - 1 + reach)
                    | (hi[:, 1] < -reach) | (lo[:, 1] > cols - 1 + reach))
        keep = ~mapped | off_grid | (dev <= 0.5 * tolerance_m) | (level == _MAX_HALVINGS)
        done.append((leg[keep], t0[keep], t1[keep], p0[keep], p1[keep]))
        split_ = ~keep
        if not split_.any():
            break
        tm = 0.5 * (t0 + t1)[split_]
        leg = np.concatenate([leg[split_], leg[split_]])
        t0, t1 = np.concatenate([t0[split_], tm]), np.concatenate([tm, t1[split_]])
        p0 = np.concatenate([p0[split_], mid[split_]])
        p1 = np.concatenate([mid[split_], p1[split_]])
    leg, t0, t1, p0, p1 = (np.concatenate(parts) for parts in zip(*done, strict=True))
    order = np.lexsort((t0, leg))
    return Chords(leg[order], t0[order], t1[order], p0[order], p1[order])


def _edge_cuts(dem: ProjectedDem, ch: Chords) -> tuple[IntArray, FloatArray]:
    """(leg, t) where chords pass the grid's outer edge (with its tolerance band)."""
    legs, ts = [], []
    for axis, size in enumerate(dem.shape):
        at, s = _levels(ch.p0[:, axis], ch.p1[:, axis],
                        (-EDGE_TOLERANCE, size - 1 + EDGE_TOLERANCE))
        legs.append(ch.leg[at])
        ts.append(ch.t0[at] + s * (ch.t1 - ch.t0)[at])
    return np.concatenate(legs), np.concatenate(ts)


def _chord_of(ch: Chords, leg: IntArray, t: FloatArray) -> IntArray:
    """Index of the chord holding fraction ``t`` of ``leg`` (chords sorted, tiling [0, 1])."""
    first = np.searchsorted(ch.leg, leg, "left")
    last = np.searchsorted(ch.leg, leg, "right") - 1
    # chords of one leg are contiguous and sorted by t0: bisect inside the leg's run
    lo, hi = first.copy(), last.copy()
    while np.any(lo < hi):
        mid = (lo + hi + 1) // 2
        right = ch.t0[mid] <= t
        lo = np.where(right, mid, lo)
        hi = np.where(right, hi, mid - 1)
    return lo


def projected_stretches(a: FloatArray, b: FloatArray, dem: ProjectedDem,
                        follow: FollowedLegs | None = None,
                        horizontal: FloatArray | None = None) -> Stretches:
    """``stretches.stretches`` over a ``ProjectedDem``: every stretch lies on one chord, on
    or off the grid, with its post indices linear in t (module docstring)."""
    d = b - a
    ch = chords(dem, a, b)
    edge_leg, edge_t = _edge_cuts(dem, ch)
    leg, t = sorted_cuts(np.concatenate([ch.leg, ch.leg[ch.t1 == 1.0], edge_leg]),
                         np.concatenate([ch.t0, np.ones(int(np.sum(ch.t1 == 1.0))), edge_t]))
    if follow is not None:
        leg, t = follow_cuts(follow, a, d, leg, t, horizontal_or_zero(a, horizontal))
    leg, t0, t1 = split(leg, t)
    mid = 0.5 * (t0 + t1)
    j = _chord_of(ch, leg, mid)
    slope = ch.slope()[j]
    start = ch.p0[j] - ch.t0[j][:, None] * slope  # (row, col) = start + t slope
    rows, cols = dem.shape
    at = start + mid[:, None] * slope
    tol = EDGE_TOLERANCE
    inside = ((at[:, 0] >= -tol) & (at[:, 0] <= rows - 1 + tol)
              & (at[:, 1] >= -tol) & (at[:, 1] <= cols - 1 + tol)
              & np.isfinite(slope).all(axis=1))
    owner = np.where(inside, 0, -1).astype(np.intp)
    profile, climb = leg_profile(a, d, follow)
    # the walk reads row = (0 - u) / 1 and col = (v - 0) / 1 of its (u, v) = base + t step
    base = np.column_stack([-start[:, 0], start[:, 1], profile[leg, 2]])
    step = np.column_stack([-slope[:, 0], slope[:, 1], climb[leg, 2]])
    grid = Grid(dem.heights, 0.0, 0.0, 1.0, 1.0)  # as stored: the walk reads float32 too
    return walk_stretches([grid], owner, leg, t0, t1, base, step, a, d, follow)


def max_slope(dem: ProjectedDem) -> float:
    """G: the steepest slope of the bilinear ground, grid metres per grid metre (NODATA
    cells left out). In a cell the gradient's components lie between those of its two
    edges along each axis, so G is the largest ``hypot`` of the cell's steepest edges."""
    h = dem.heights
    dy_m, dx_m = dem.spacing_m
    gx = np.abs(np.diff(h, axis=1)) / dx_m  # (rows, cols-1)
    gy = np.abs(np.diff(h, axis=0)) / dy_m  # (rows-1, cols)
    cell = np.hypot(np.fmax(gx[:-1], gx[1:]), np.fmax(gy[:, :-1], gy[:, 1:]))
    return float(np.nanmax(cell)) if np.isfinite(cell).any() else 0.0


def clearance_bound_m(dem: ProjectedDem, tolerance_m: float = CHORD_TOLERANCE_M) -> float:
    """``G * delta``: how far a clearance the proof reports over ``dem`` may be from the
    true one (metres)."""
    return max_slope(dem) * tolerance_m


def swath_candidates(r: _Rects, dem: ProjectedDem
                     ) -> tuple[IntArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """The posts strictly inside the swath rectangles ``r``: (leg, clearance, lat, lon,
    ground), ground NaN where a NODATA post is next to it (``swath._candidates``'s).

    Each rectangle is cut along track into near-square pieces; the posts of the box around
    a piece's mapped corners, edge midpoints and centre (one post and twice the edges'
    bow wider) are mapped back to lat/lon and kept where they lie in the piece in the
    rectangle's own flat frame (the test ``swath._inside`` makes)."""
    rows, cols = dem.shape
    spacing = dem.min_spacing_m
    wide = np.flatnonzero((r.width > 0) & (r.length > 0))
    size = np.maximum(2.0 * r.width[wide], 16.0 * spacing)
    count = np.ceil(r.length[wide] / size).astype(np.intp)
    rect = np.repeat(wide, count)
    k = np.arange(rect.size) - np.repeat(np.cumsum(count) - count, count)
    n_of = np.repeat(count, count)
    s0, s1 = k / n_of * r.length[rect], (k + 1) / n_of * r.length[rect]
    along = (r.p1 - r.p0)[rect] / r.length[rect][:, None]  # degrees per metre
    off = r.across[rect] * r.width[rect][:, None]
    grid = np.empty((rect.size, 3, 3, 2))
    for i, s in enumerate((s0, 0.5 * (s0 + s1), s1)):
        for j, w in enumerate((-1.0, 0.0, 1.0)):
            lat_lon = r.p0[rect] + s[:, None] * along + w * off
            grid[:, i, j] = np.column_stack(dem.grid_index(lat_lon[:, 0], lat_lon[:, 1]))
    bow = np.abs(grid[:, 1, :] - 0.5 * (grid[:, 0, :] + grid[:, 2, :])).max(axis=(1, 2))
    bow = np.maximum(bow, np.abs(grid[:, :, 1] - 0.5 * (grid[:, :, 0] + grid[:, :, 2]))
                     .max(axis=(1, 2)))
    mapped = np.isfinite(bow)
    margin = 1.0 + 2.0 * np.where(mapped, bow, 0.0)
    flat = np.where(mapped[:, None, None], grid.reshape(rect.size, 9, 2), 0.0)
    top = [rows - 1, cols - 1]
    lo = np.clip(np.ceil(flat.min(axis=1) - margin[:, None]), 0, top).astype(np.intp)
    hi = np.clip(np.floor(flat.max(axis=1) + margin[:, None]), 0, top).astype(np.intp)
    nc = hi[:, 1] - lo[:, 1] + 1
    posts = np.where(mapped, (hi[:, 0] - lo[:, 0] + 1) * nc, 0)
    none = np.zeros(0)
    out: list[tuple[IntArray, FloatArray, FloatArray, FloatArray, FloatArray]] = [
        (np.zeros(0, np.intp), none, none, none, none)]
    total = np.cumsum(posts)
    start = 0
    while start < rect.size:
        done = total[start - 1] if start else 0
        stop = max(int(np.searchsorted(total, done + _POSTS_PER_BATCH, "right")), start + 1)
        out.append(_posts_in(r, dem, rect, s0, s1, lo, nc, posts, np.arange(start, stop)))
        start = stop
    leg, clear, lat, lon, ground = (np.concatenate(parts) for parts in zip(*out, strict=True))
    return leg.astype(np.intp), clear, lat, lon, ground


def _posts_in(r: _Rects, dem: ProjectedDem, rect: IntArray, s0: FloatArray, s1: FloatArray,
              lo: IntArray, nc: IntArray, posts: IntArray, p: IntArray
              ) -> tuple[IntArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """The candidates of pieces ``p``: posts of their boxes (corner ``lo``, ``nc`` columns,
    ``posts`` in all) inside the piece ``s0 <= s < s1`` of their rectangle ``rect``."""
    cnt = posts[p]
    piece = np.repeat(p, cnt)
    local = np.arange(piece.size) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    rr = lo[piece, 0] + local // nc[piece]
    cc = lo[piece, 1] + local % nc[piece]
    lat, lon = dem.post_lat_lon(rr, cc)
    q = rect[piece]
    north = (lat - r.p0[q, 0]) * r.k[q, 0]
    east = (lon - r.p0[q, 1]) * r.k[q, 1]
    s = east * r.u[q, 0] + north * r.u[q, 1]
    w = north * r.u[q, 0] - east * r.u[q, 1]
    keep = ((s > 0) & (s < r.length[q]) & (np.abs(w) < r.width[q])
            & (s >= s0[piece]) & ((s < s1[piece]) | (s1[piece] >= r.length[q])))
    q, rr, cc, s, lat, lon = q[keep], rr[keep], cc[keep], s[keep], lat[keep], lon[keep]
    ground = bilinear(dem.heights, rr, cc)
    z = r.z0[q] + (r.z1[q] - r.z0[q]) * (s / r.length[q])
    return r.leg[q].astype(np.intp), z - ground, lat, lon, ground
