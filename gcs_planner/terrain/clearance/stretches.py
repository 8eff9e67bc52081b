"""The lowest and highest clearance on every stretch of a set of legs, tile by tile.

A stretch lies between two consecutive cuts (``cuts``, ``follow``) and is owned by one tile
or none; the compiled walk (``walk``) runs once per tile and, for terrain-following
stretches, once per cell and block of the vehicle's grid. ``walk_stretches`` (the walk
of stretches already cut, on any post grid) is shared with ``projected``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs_planner.terrain.clearance.cuts import hand_overs, split
from gcs_planner.terrain.clearance.follow import (
    OwnEnds,
    follow_cuts,
    followed_profile,
    own_ends,
    own_terrain,
)
from gcs_planner.terrain.clearance.walk import walk_cells
from gcs_planner.terrain.dem import Dem, Terrain, TileSet
from gcs_planner.terrain.terrain_follow import FollowedLegs

__all__ = ["Grid", "Stretches", "horizontal_or_zero", "leg_profile", "stretches",
           "walk_stretches"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

_FLAT = np.zeros((2, 2))  # the vehicle's own terrain under a straight leg: none


@dataclass(frozen=True, slots=True)
class Stretches:
    """Stretches of legs owned by one tile (or none): their leg, the lowest and highest
    clearance on each and where (leg fraction), whether any ground was unknown; ``(K,)``."""

    leg: IntArray
    low: FloatArray
    low_t: FloatArray
    low_ground: FloatArray
    high: FloatArray
    unknown: BoolArray
    pieces: IntArray


def _tiles(terrain: Terrain) -> tuple[Dem, ...]:
    if isinstance(terrain, TileSet):
        return terrain.tiles
    if isinstance(terrain, Dem):
        return (terrain,)
    raise TypeError(f"exact clearance needs a Dem or TileSet, got {type(terrain).__name__}")


def _owner(terrain: Terrain, tiles: tuple[Dem, ...], lat: FloatArray, lon: FloatArray
           ) -> IntArray:
    """(K,) the tile that answers the ground at each point, -1 where none does."""
    if isinstance(terrain, TileSet):
        return np.asarray(terrain.owner(lat, lon), dtype=np.intp)
    return np.where(tiles[0].contains(lat, lon), 0, -1)


def stretches(a: FloatArray, b: FloatArray, terrain: Terrain,
              follow: FollowedLegs | None = None, horizontal: FloatArray | None = None
              ) -> Stretches:
    """Every stretch of legs ``a[i] -> b[i]`` (L, 3) over ``terrain``, sorted by leg then t;
    ``follow`` marks legs flown above the vehicle's terrain, ``horizontal`` (L,) their
    lengths in metres (for the ``MAX_PIECE_M`` cuts)."""
    tiles = _tiles(terrain)
    leg, t = hand_overs(a, b, tiles)
    d = b - a
    if follow is not None:
        leg, t = follow_cuts(follow, a, d, leg, t, horizontal_or_zero(a, horizontal))
    leg, t0, t1 = split(leg, t)
    mid = 0.5 * (t0 + t1)
    owner = _owner(terrain, tiles, a[leg, 0] + mid * d[leg, 0], a[leg, 1] + mid * d[leg, 1])
    base, step = leg_profile(a, d, follow)
    grids = [Grid(dem.heights, dem.lat0, dem.lon0, dem.dlat, dem.dlon) for dem in tiles]
    return walk_stretches(grids, owner, leg, t0, t1, base[leg], step[leg], a, d, follow)


def horizontal_or_zero(a: FloatArray, horizontal: FloatArray | None) -> FloatArray:
    """The legs' horizontal lengths, zeros when not given (no ``MAX_PIECE_M`` cuts)."""
    return np.zeros(a.shape[0]) if horizontal is None else horizontal


def leg_profile(a: FloatArray, d: FloatArray, follow: FollowedLegs | None
                ) -> tuple[FloatArray, FloatArray]:
    """(L, 3) each: the legs ``a + t d``, with the altitude column replaced by the height
    above the vehicle's terrain on terrain-following legs (``followed_profile``)."""
    base, step = a.copy(), d.copy()
    if follow is not None:
        base[:, 2], step[:, 2] = followed_profile(follow, a, d)
    return base, step


@dataclass(frozen=True, slots=True)
class Grid:
    """One grid of posts as the walk reads it: the post indices of a stretch are
    ``((lat0 - u) / dlat, (v - lon0) / dlon)`` for its points ``(u, v) = base + t step``."""

    heights: NDArray[np.floating]  # as stored: float32 or float64
    lat0: float
    lon0: float
    dlat: float
    dlon: float


def walk_stretches(grids: list[Grid], owner: IntArray, leg: IntArray, t0: FloatArray,
                   t1: FloatArray, base: FloatArray, step: FloatArray, a: FloatArray,
                   d: FloatArray, follow: FollowedLegs | None) -> Stretches:
    """The compiled walk over stretches ``[t0, t1]`` (K,) of legs ``leg``, each read from
    ``grids[owner]`` (-1: none, unknown) along ``base + t step`` (K, 3): post coordinates
    and altitude (or height above the vehicle's terrain) linear in the leg fraction t.
    ``a``, ``d`` (L, 3) are the legs themselves, where the vehicle's own grid is read."""
    k = leg.size
    out = np.full((k, 4), np.nan)
    out[:, 1] = 0.5 * (t0 + t1)
    unknown, pieces = owner < 0, np.ones(k, dtype=np.intp)
    # one kernel call per tile and, for terrain-following stretches, per cell and grid block
    keys = np.zeros((k, 6), np.int64)
    keys[:, 0] = owner
    flw = np.zeros(0, bool)
    own: OwnEnds | None = None
    if follow is not None:
        flw = follow.legs[leg]
        own = own_ends(follow.vehicle, a, d, leg[flw], t0[flw], t1[flw])
        block = np.floor(0.5 * (own.xa + own.xb) / np.array(follow.vehicle.block_posts))
        keys[flw, 1:3], keys[flw, 3:5], keys[flw, 5] = own.cell, block, 1
    rank: IntArray = np.cumsum(flw).astype(np.intp) - 1
    for key in np.unique(keys[owner >= 0], axis=0):
        sel = np.flatnonzero((keys == key).all(axis=1))
        g = grids[key[0]]
        if key[5] and follow is not None and own is not None:
            grid, oa, od = own_terrain(follow.vehicle, own.take(rank[sel]), t0[sel], t1[sel],
                                       (int(key[3]), int(key[4])))
        else:
            grid, oa, od = _FLAT, np.zeros((sel.size, 2)), np.zeros((sel.size, 2))
        part, void = np.empty((sel.size, 4)), np.empty(sel.size, bool)
        count = np.empty(sel.size, np.intp)
        walk_cells(g.heights, g.lat0, g.lon0, g.dlat, g.dlon, grid,
                   np.ascontiguousarray(base[sel]), np.ascontiguousarray(step[sel]),
                   oa, od, t0[sel], t1[sel], part, void, count)
        out[sel], unknown[sel], pieces[sel] = part, void, count
    low = np.where(np.isfinite(out[:, 0]), out[:, 0], np.nan)
    high = np.where(np.isfinite(out[:, 3]), out[:, 3], np.nan)
    return Stretches(leg, low, out[:, 1], out[:, 2], high, unknown, pieces)
