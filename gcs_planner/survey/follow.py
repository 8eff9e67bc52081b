"""Hold a survey path at a height above our DEM, proven over the whole path, not only at
its waypoints.

The path's horizontal course is given (the survey lines and the legs between them). Each
waypoint sits ``agl_m`` above the ground under it; the exact clearance walk
(``terrain.clearance.segment_clearance``) then gives every leg's true lowest and highest
height above the bilinear ground between its ends. A leg that leaves the band
``agl_m +- tolerance_m`` is cut in two, at its lowest point when that is what failed (and it
is not at an end), else at its middle, and the new waypoint is put ``agl_m`` above the
ground again; until every leg stays in the band. The points are quantized as the mission
stores them (``geo.quantize_geodetic``) before each check, so the proof is of what is sent.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs_planner.geo import quantize_geodetic
from gcs_planner.terrain.clearance import PathClearance, segment_clearance
from gcs_planner.terrain.dem import Terrain

__all__ = ["FollowedPath", "follow_terrain", "MIN_LEG_M"]

FloatArray = NDArray[np.float64]

MIN_LEG_M = 1.0
"""A leg this short that still leaves the band is refused: the ground changes faster than
the vehicle could follow (a cliff or a DEM spike)."""
_MAX_ROUNDS = 64


@dataclass(frozen=True, slots=True)
class FollowedPath:
    """The held path: (N, 3) lat, lon, alt AMSL as stored; ``source[i]``: the index of the
    given course vertex waypoint i is, -1 for a waypoint added to hold the height; the
    proof of every leg."""

    points: FloatArray
    source: NDArray[np.intp]
    clearance: PathClearance


class CannotFollow(ValueError):
    """The band cannot be held (a leg shorter than ``MIN_LEG_M`` leaves it), or part of the
    course has no ground data; ``lat``/``lon`` say where."""

    def __init__(self, message: str, lat: float, lon: float) -> None:
        super().__init__(message)
        self.lat, self.lon = lat, lon


def _placed(latlon: FloatArray, terrain: Terrain, agl_m: float) -> FloatArray:
    ground = np.asarray(terrain.height(latlon[:, 0], latlon[:, 1]), dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(ground))
    if bad.size:
        lat, lon = latlon[bad[0]]
        raise CannotFollow(f"no ground data at {lat:.6f}, {lon:.6f}", float(lat), float(lon))
    return quantize_geodetic(np.column_stack([latlon, ground + agl_m]))


def follow_terrain(course: FloatArray, terrain: Terrain, agl_m: float, tolerance_m: float
                   ) -> FollowedPath:
    """``course`` (M >= 2, 2) lat/lon vertices flown in order, held ``agl_m`` +-
    ``tolerance_m`` above ``terrain`` on every leg (CannotFollow if it cannot be)."""
    course = np.asarray(course, dtype=np.float64)
    points = _placed(course, terrain, agl_m)
    source = np.arange(len(course), dtype=np.intp)
    low_limit, high_limit = agl_m - tolerance_m, agl_m + tolerance_m
    for _ in range(_MAX_ROUNDS):
        proof = segment_clearance(points[:-1], points[1:], terrain)
        if proof.unknown.any():
            k = int(np.flatnonzero(proof.unknown)[0])
            lat, lon = points[k, :2]
            raise CannotFollow(f"the leg from {lat:.6f}, {lon:.6f} crosses ground the DEM "
                               "does not have (a void or its edge)", float(lat), float(lon))
        low, high = proof.min_clearance_m, proof.max_agl_m
        too_low, too_high = low < low_limit, high > high_limit
        bad = np.flatnonzero(too_low | too_high)
        if not bad.size:
            return FollowedPath(points, source, proof)
        short = bad[proof.horizontal_m[bad] < 2.0 * MIN_LEG_M]
        if short.size:
            k = int(short[0])
            lat, lon = float(proof.min_lat[k]), float(proof.min_lon[k])
            raise CannotFollow(
                f"cannot hold {agl_m:g} +- {tolerance_m:g} m above the ground near "
                f"{lat:.6f}, {lon:.6f}: it changes by more within {2 * MIN_LEG_M:g} m "
                f"(the leg reaches {low[k]:.1f}..{high[k]:.1f} m above it)", lat, lon)
        t = np.where(too_low[bad] & (proof.min_fraction[bad] > 0.1)
                     & (proof.min_fraction[bad] < 0.9), proof.min_fraction[bad], 0.5)
        a, b = points[bad, :2], points[bad + 1, :2]
        new = _placed(a + t[:, None] * (b - a), terrain, agl_m)
        points = np.insert(points, bad + 1, new, axis=0)
        source = np.insert(source, bad + 1, -1)
    raise CannotFollow(f"the height band was not held after {_MAX_ROUNDS} rounds of cuts",
                       float(points[0, 0]), float(points[0, 1]))
