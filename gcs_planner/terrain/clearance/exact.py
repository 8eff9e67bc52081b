"""The two entries of the exact check: the legs of a path, and separate legs."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gcs_planner.terrain.clearance.geometry import (
    check_legs,
    check_points,
    horizontal_m,
    terminal_legs,
)
from gcs_planner.terrain.clearance.projected import projected_stretches
from gcs_planner.terrain.clearance.results import PathClearance, frozen
from gcs_planner.terrain.clearance.stretches import stretches
from gcs_planner.terrain.dem import Terrain
from gcs_planner.terrain.projected import ProjectedDem
from gcs_planner.terrain.terrain_follow import FollowedLegs

__all__ = ["leg_clearance", "segment_clearance"]

FloatArray = NDArray[np.float64]


def leg_clearance(points: ArrayLike, terrain: Terrain) -> PathClearance:
    """Exact lowest (and highest) height above the DEM along each straight leg of a path.

    Parameters
    ----------
    points : (N, 3) array of (lat deg, lon deg, alt AMSL m), N >= 2; leg i joins points i,
        i+1 and runs linearly in lat, lon and altitude (as autopilots track it in a local
        flat frame; within ~2 m of the geodesic for legs under 10 km).
    terrain : a ``Dem`` or ``TileSet``; its bilinear surface is the ground (tile seams are
        handed over where ``TileSet.height`` hands them over, never averaged). Or a
        ``ProjectedDem``: the bilinear surface of its own posts in the grid's (x, y), the
        legs mapped onto it within ``projected.CHORD_TOLERANCE_M`` (every clearance within
        ``projected.clearance_bound_m`` of the true one).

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
        If ``terrain`` is not a ``Dem``, ``TileSet`` or ``ProjectedDem``.
    """
    p = check_points(points)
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
    check_legs(a, b)
    n = a.shape[0]
    horizontal = horizontal_m(a, b)
    if follow is not None and follow.agl_m.shape != (n, 2):
        raise ValueError(f"follow.agl_m must have shape ({n}, 2), got {follow.agl_m.shape}")
    if isinstance(terrain, ProjectedDem):
        pieces = projected_stretches(a, b, terrain, follow, horizontal)
    else:
        pieces = stretches(a, b, terrain, follow, horizontal)
    starts = np.searchsorted(pieces.leg, np.arange(n))
    known = np.where(np.isnan(pieces.low), np.inf, pieces.low)
    order = np.lexsort((known, pieces.leg))  # per leg, the lowest stretch first
    first = order[starts]
    found = np.isfinite(known[first])
    t = pieces.low_t[first]
    d = b - a

    def pick(values: FloatArray) -> FloatArray:
        return frozen(np.where(found, values, np.nan), np.float64)

    high = np.fmax.reduceat(np.where(np.isnan(pieces.high), -np.inf, pieces.high), starts)
    flags = np.zeros(n, bool) if terminal is None else np.asarray(terminal, dtype=bool)
    return PathClearance(
        min_clearance_m=pick(pieces.low[first]), min_lat=pick(a[:, 0] + t * d[:, 0]),
        min_lon=pick(a[:, 1] + t * d[:, 1]), min_fraction=pick(t),
        ground_m=pick(pieces.low_ground[first]), horizontal_m=frozen(horizontal, np.float64),
        length_m=frozen(np.hypot(horizontal, d[:, 2]), np.float64),
        n_pieces=frozen(np.add.reduceat(pieces.pieces, starts), np.intp),
        unknown=frozen(np.logical_or.reduceat(pieces.unknown, starts), bool),
        max_agl_m=frozen(high, np.float64), terminal=frozen(flags, bool),
    )
