"""The planner's geometry of its path: the turn at each node, the climb of each leg, and the
exact clearance of each leg on the DEM.

This is what the planner optimized and lifts; it judges nothing. The verdict on the path (and
on the mission built from it) is ``mission.legs.judge``, one layer up, which takes the turn
and climb from here because those limits hold on the optimizer's own geometry.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from gcs_planner.terrain.clearance import PathClearance, leg_clearance
from gcs_planner.terrain.dem import Terrain

__all__ = ["segment_geometry", "turn_angles_deg", "climb_angles_deg"]

FloatArray = NDArray[np.float64]


def turn_angles_deg(xy: FloatArray) -> FloatArray:
    """(n,) horizontal turn at every node of an (n, 2) track, degrees (0 at both ends)."""
    d = np.diff(xy, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    dot = (d[:-1] * d[1:]).sum(axis=1)
    out = np.zeros(xy.shape[0])
    out[1:-1] = np.degrees(np.arctan2(np.abs(cross), dot))
    return out


def climb_angles_deg(rise_m: FloatArray, horizontal_m: FloatArray) -> FloatArray:
    """(L,) flight-path angle of legs rising (or sinking) ``rise_m`` over ``horizontal_m``,
    degrees (90 for a vertical leg)."""
    return np.degrees(np.arctan2(np.abs(rise_m), horizontal_m))


def segment_geometry(route_xyz: FloatArray, geodetic: FloatArray, terrain: Terrain
                     ) -> tuple[FloatArray, FloatArray, PathClearance]:
    """(turn_deg, climb_deg, clearance) of the n - 1 legs of a path given in both frames,
    (n, 3) each.

    Turn and climb are on the optimizer's geometry (``route_xyz``: route frame, altitudes
    before rounding; rounding up to the centimetre steepens a 250 m leg by at most 0.002
    deg); a leg's turn is the larger one at its two ends. The exact clearance is of the
    geodetic legs as the vehicle flies them (``geodetic``, as the mission stores them).
    """
    turns = turn_angles_deg(route_xyz[:, :2])
    step = np.diff(route_xyz, axis=0)
    climb = climb_angles_deg(step[:, 2], np.hypot(step[:, 0], step[:, 1]))
    return np.maximum(turns[:-1], turns[1:]), climb, leg_clearance(geodetic, terrain)
