"""The path's shape before any ground: checks, the takeoff and landing legs, samples to draw."""

from __future__ import annotations

import numpy as np
import pymap3d
from numpy.typing import ArrayLike, NDArray

from gcs_planner.terrain.clearance.results import LegSamples, frozen

__all__ = ["VERTICAL_LEG_M", "check_legs", "check_points", "horizontal_m", "terminal_legs",
           "sample_legs"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

VERTICAL_LEG_M = 1.0
"""The takeoff and landing legs are the leading (trailing) legs that stay within this distance,
horizontally, of the path's first (last) point: the climb over home to the first waypoint, a
final descent over the landing point. They are judged only for staying above ground, since
being below the clearance there is the point of taking off and landing."""


def check_legs(a: FloatArray, b: FloatArray) -> None:
    """ValueError unless legs ``a[i] -> b[i]`` (L, 3) are finite, on the globe and do not
    cross the antimeridian."""
    for ends in (a, b):
        if not np.all(np.isfinite(ends)):
            raise ValueError("points must be finite")
        if np.any(np.abs(ends[:, 0]) > 90):
            raise ValueError("latitudes must lie in -90..90 degrees")
    if np.any(np.abs(b[:, 1] - a[:, 1]) > 180):
        raise ValueError("legs must not cross the antimeridian (longitude jump > 180 degrees)")


def check_points(points: ArrayLike) -> FloatArray:
    """``points`` as an (N >= 2, 3) float array of checked legs (ValueError otherwise)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2:
        raise ValueError(f"points must have shape (N >= 2, 3) as (lat, lon, alt), got {p.shape}")
    check_legs(p[:-1], p[1:])
    return p


def horizontal_m(a: FloatArray, b: FloatArray) -> FloatArray:
    """(L,) ground distance of legs ``a[i] -> b[i]`` (WGS84, local ENU at the start), metres."""
    e, n, _ = pymap3d.geodetic2enu(b[:, 0], b[:, 1], 0.0, a[:, 0], a[:, 1], 0.0)
    return np.asarray(np.hypot(e, n), dtype=np.float64)


def terminal_legs(points: ArrayLike) -> BoolArray:
    """(L,) the takeoff and landing legs of a path (N, 3): the leading (trailing) legs that
    stay within ``VERTICAL_LEG_M`` horizontally of its first (last) point."""
    p = check_points(points)

    def near(origin: FloatArray) -> BoolArray:
        e, n, _ = pymap3d.geodetic2enu(p[:, 0], p[:, 1], 0.0, origin[0], origin[1], 0.0)
        return np.hypot(e, n) < VERTICAL_LEG_M

    lead = np.logical_and.accumulate(near(p[0])[1:])
    trail = np.logical_and.accumulate(near(p[-1])[:-1][::-1])[::-1]
    return lead | trail


def sample_legs(points: ArrayLike, *, step_m: float) -> LegSamples:
    """Sample every leg of ``points`` ``(N, 3)`` (lat deg, lon deg, alt AMSL m) every <= step_m.

    Positions interpolate linearly in lat/lon, as autopilots track a leg in a local flat
    north-east frame; for legs under 10 km this is within ~2 m of the geodesic.

    Raises ``ValueError`` for a malformed path or ``step_m <= 0``.
    """
    if not step_m > 0:
        raise ValueError(f"step_m must be > 0, got {step_m}")
    p = check_points(points)
    a, b = p[:-1], p[1:]
    horizontal = horizontal_m(a, b)
    counts = np.maximum(np.ceil(horizontal / step_m).astype(np.intp) + 1, 2)
    starts = np.concatenate(([0], np.cumsum(counts)[:-1])).astype(np.intp)
    leg = np.repeat(np.arange(len(counts), dtype=np.intp), counts)
    fraction = (np.arange(leg.size) - starts[leg]) / (counts[leg] - 1.0)
    pos = a[leg] + fraction[:, None] * (b - a)[leg]
    return LegSamples(
        leg=frozen(leg, np.intp), fraction=frozen(fraction, np.float64),
        lat=frozen(pos[:, 0], np.float64), lon=frozen(pos[:, 1], np.float64),
        alt_amsl_m=frozen(pos[:, 2], np.float64), starts=frozen(starts, np.intp),
        horizontal_m=frozen(horizontal, np.float64),
    )
