"""Legs flown above the vehicle's own terrain (frame 10): its grid under each stretch.

Such a leg's altitude is the vehicle's bilinear terrain plus a height linear along the leg
(``terrain.terrain_follow``). Its stretches are cut where they pass from one of the
vehicle's grid blocks to the next, and the walk reads the block's posts as a second grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs_planner.terrain.clearance.cuts import crossings, piece_cuts, sorted_cuts, split
from gcs_planner.terrain.terrain_follow import FollowedLegs, VehicleTerrain, grid_cell

__all__ = ["OwnEnds", "own_ends", "follow_cuts", "followed_profile", "own_terrain"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


@dataclass(frozen=True, slots=True)
class OwnEnds:
    """Stretches of terrain-following legs in the vehicle's grid: the degree cell (``cell``,
    (K, 2)) of each, and its fractional post indices (north, east) at both ends (``xa``,
    ``xb``, (K, 2))."""

    cell: NDArray[np.int64]
    xa: FloatArray
    xb: FloatArray

    def take(self, j: IntArray) -> OwnEnds:
        """The stretches ``j`` only."""
        return OwnEnds(self.cell[j], self.xa[j], self.xb[j])


def own_ends(vehicle: VehicleTerrain, a: FloatArray, d: FloatArray, leg: IntArray,
             t0: FloatArray, t1: FloatArray) -> OwnEnds:
    """Where stretches ``[t0, t1]`` of legs ``a + t d`` lie in the vehicle's grid."""
    mid = 0.5 * (t0 + t1)
    lat_deg, lon_deg = grid_cell(a[leg, 0] + mid * d[leg, 0], a[leg, 1] + mid * d[leg, 1])
    ends = [np.column_stack(vehicle.post_index(a[leg, 0] + t * d[leg, 0],
                                               a[leg, 1] + t * d[leg, 1], lat_deg, lon_deg))
            for t in (t0, t1)]
    return OwnEnds(np.column_stack([lat_deg, lon_deg]), ends[0], ends[1])


def _block_cuts(vehicle: VehicleTerrain, own: OwnEnds, leg: IntArray, t0: FloatArray,
                t1: FloatArray) -> tuple[IntArray, FloatArray]:
    """Leg fractions where stretches pass from one of the vehicle's grid blocks to the next
    (its posts there may differ: ``VehicleTerrain``)."""
    legs, ts = [], []
    for axis, period in enumerate(vehicle.block_posts):
        at, frac = crossings(own.xa[:, axis] / period, own.xb[:, axis] / period,
                             -math.inf, math.inf)
        legs.append(leg[at])
        ts.append(t0[at] + frac * (t1 - t0)[at])
    return np.concatenate(legs), np.concatenate(ts)


def follow_cuts(follow: FollowedLegs, a: FloatArray, d: FloatArray, leg: IntArray,
                t: FloatArray, horizontal: FloatArray) -> tuple[IntArray, FloatArray]:
    """The cuts ``leg, t`` plus, on terrain-following legs, one every ``MAX_PIECE_M`` and one
    wherever the leg passes into another of the vehicle's grid blocks; sorted."""
    leg, t = piece_cuts(leg, t, follow.legs, horizontal)
    s_leg, s_t0, s_t1 = split(leg, t)
    on = follow.legs[s_leg]
    leg_f, t0_f, t1_f = s_leg[on], s_t0[on], s_t1[on]
    ends = own_ends(follow.vehicle, a, d, leg_f, t0_f, t1_f)
    cut_leg, cut_t = _block_cuts(follow.vehicle, ends, leg_f, t0_f, t1_f)
    return sorted_cuts(np.concatenate([leg, cut_leg]), np.concatenate([t, cut_t]))


def followed_profile(follow: FollowedLegs, a: FloatArray, d: FloatArray
                     ) -> tuple[FloatArray, FloatArray]:
    """(L,) height at the start and its change along each leg, metres: above the vehicle's
    terrain (plus its home offset) on terrain-following legs, the AMSL line elsewhere."""
    following = follow.legs
    agl = np.where(following[:, None], follow.agl_m, 0.0)
    base = np.where(following, agl[:, 0] + follow.offset_m, a[:, 2])
    step = np.where(following, agl[:, 1] - agl[:, 0], d[:, 2])
    return base, step


def own_terrain(vehicle: VehicleTerrain, own: OwnEnds, t0: FloatArray, t1: FloatArray,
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
