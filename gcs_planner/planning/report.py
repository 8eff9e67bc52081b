"""Per-segment report of a planned path, judged on the DEM itself, and its verdict.

Clearance comes from ``terrain.clearance.leg_clearance`` on the geodetic legs (samples at
<= half the DEM spacing), not from the optimizer's resampled grid, so a plan is only called
feasible when the real DEM proves the requested clearance along every segment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs_planner.terrain.clearance import PathClearance, leg_clearance
from gcs_planner.terrain.dem import Terrain

__all__ = ["SegmentReport", "Limits", "segment_reports", "verdict", "turn_angles_deg"]

FloatArray = NDArray[np.float64]
_ANGLE_TOLERANCE_DEG = 1e-6


@dataclass(frozen=True, slots=True)
class SegmentReport:
    """One segment (leg) of the path: waypoint ``index`` to ``index + 1``.

    Clearance is the lowest height above the DEM along the leg (metres) and where it occurs
    (degrees, fraction 0..1 along the leg); ``max_agl_m`` the highest; ``turn_deg`` the larger
    horizontal turn at the leg's two ends; ``climb_deg`` the flight-path angle; ``unknown``
    True if some sample fell on a void or off the DEM.
    """

    index: int
    length_m: float
    horizontal_m: float
    min_clearance_m: float
    min_lat: float
    min_lon: float
    min_fraction: float
    max_agl_m: float
    turn_deg: float
    climb_deg: float
    unknown: bool


@dataclass(frozen=True, slots=True)
class Limits:
    """What a plan must satisfy (metres, degrees; None = no limit)."""

    clearance_m: float
    max_turn_deg: float
    max_climb_deg: float
    ceiling_amsl_m: float | None = None
    ceiling_agl_m: float | None = None


def turn_angles_deg(xy: FloatArray) -> FloatArray:
    """(n,) horizontal turn at every node of an (n, 2) track, degrees (0 at both ends)."""
    d = np.diff(xy, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    dot = (d[:-1] * d[1:]).sum(axis=1)
    out = np.zeros(xy.shape[0])
    out[1:-1] = np.degrees(np.arctan2(np.abs(cross), dot))
    return out



def segment_reports(route_xyz: FloatArray, geodetic: FloatArray,
                    terrain: Terrain) -> tuple[tuple[SegmentReport, ...], PathClearance]:
    """Reports for the legs of a path given in both frames, (n, 3) each.

    Turns use the route frame (the optimizer's geometry); lengths, climb and clearance use
    the geodetic legs as the vehicle flies them.
    """
    clear = leg_clearance(geodetic, terrain)
    turns = turn_angles_deg(route_xyz[:, :2])
    leg_turn = np.maximum(turns[:-1], turns[1:])
    climb = np.degrees(np.arctan2(np.abs(np.diff(geodetic[:, 2])), clear.horizontal_m))
    top = clear.max_agl_m
    reports = tuple(
        SegmentReport(i, float(clear.length_m[i]), float(clear.horizontal_m[i]),
                      float(clear.min_clearance_m[i]), float(clear.min_lat[i]),
                      float(clear.min_lon[i]), float(clear.min_fraction[i]), float(top[i]),
                      float(leg_turn[i]), float(climb[i]), bool(clear.unknown[i]))
        for i in range(clear.n_legs))
    return reports, clear


def verdict(segments: tuple[SegmentReport, ...], geodetic: FloatArray,
            limits: Limits) -> tuple[bool, str]:
    """(feasible, reason): the first limit the path breaks, or ``"ok"``."""
    for s in segments:
        at = f"segment {s.index} near ({s.min_lat:.7f}, {s.min_lon:.7f})"
        if s.unknown:
            return False, f"segment {s.index} crosses a DEM void or leaves the DEM"
        if not s.min_clearance_m >= limits.clearance_m:
            return False, (f"{at}: clearance {s.min_clearance_m:.1f} m is below the required "
                           f"{limits.clearance_m:g} m")
    checks = (
        ("turn", [s.turn_deg for s in segments], limits.max_turn_deg, "deg"),
        ("climb angle", [s.climb_deg for s in segments], limits.max_climb_deg, "deg"),
        ("height above ground", [s.max_agl_m for s in segments], limits.ceiling_agl_m, "m"),
    )
    for name, values, limit, unit in checks:
        if limit is not None and max(values) > limit + _ANGLE_TOLERANCE_DEG:
            i = int(np.argmax(values))
            return False, f"segment {i}: {name} {values[i]:.1f} {unit} exceeds {limit:g} {unit}"
    top = float(np.max(geodetic[:, 2]))
    if limits.ceiling_amsl_m is not None and top > limits.ceiling_amsl_m:
        i = int(np.argmax(geodetic[:, 2]))
        return False, (f"waypoint {i}: {top:.1f} m AMSL is above the ceiling "
                       f"{limits.ceiling_amsl_m:g} m")
    return True, "ok"

