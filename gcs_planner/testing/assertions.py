"""Assertions over a flown track, failing with where and by how much."""

from __future__ import annotations

import numpy as np

from gcs_planner.terrain.dem import HeightSource, flat_distance_m
from gcs_planner.testing.track import TrackLike, track_array

__all__ = ["assert_ended_near", "assert_flew_above"]


def _where(lat: float, lon: float) -> str:
    return f"{lat:.6f}, {lon:.6f}"


def assert_flew_above(track: TrackLike, dem: HeightSource, min_agl_m: float) -> float:
    """Every recorded position at least ``min_agl_m`` above the ground of ``dem``.

    Parameters
    ----------
    track
        A ``FlownTrack`` or ``(N, 3)`` lat (deg), lon (deg), altitude AMSL (m) rows.
    dem
        Ground heights AMSL (a ``Dem``, ``TileSet`` or anything with ``height``).
    min_agl_m
        The least height above the ground allowed, metres.

    Returns
    -------
    float
        The lowest height above the ground flown, metres.

    Raises
    ------
    AssertionError
        The track is empty, a position lies outside the DEM, or one is too low: the message
        names the lowest point (index, lat, lon, altitude, ground), the shortfall in metres
        and how many points were too low.
    """
    points = track_array(track)
    if len(points) == 0:
        raise AssertionError("the track has no recorded positions")
    ground = dem.height(points[:, 0], points[:, 1])
    outside = np.flatnonzero(~np.isfinite(ground))
    if len(outside):
        k = int(outside[0])
        raise AssertionError(f"{len(outside)} of {len(points)} positions have no ground height "
                             f"in the DEM (outside it or a void), first point {k} at "
                             f"{_where(points[k, 0], points[k, 1])}")
    agl = points[:, 2] - ground
    k = int(np.argmin(agl))
    lowest = float(agl[k])
    if lowest < min_agl_m:
        low = int(np.count_nonzero(agl < min_agl_m))
        raise AssertionError(
            f"flew {min_agl_m - lowest:.1f} m below the required {min_agl_m:g} m above ground: "
            f"lowest {lowest:.1f} m AGL at point {k} of {len(points)} "
            f"({_where(points[k, 0], points[k, 1])}, {points[k, 2]:.1f} m AMSL over ground "
            f"{ground[k]:.1f} m); {low} positions too low")
    return lowest


def assert_ended_near(track: TrackLike, lat: float, lon: float, within_m: float) -> float:
    """The last recorded position within ``within_m`` (horizontally) of ``lat``, ``lon``.

    Returns
    -------
    float
        The horizontal distance from the last position to the point, metres.

    Raises
    ------
    AssertionError
        The track is empty, or it ended farther away: the message gives where it ended,
        the distance and the excess in metres.
    """
    points = track_array(track)
    if len(points) == 0:
        raise AssertionError("the track has no recorded positions")
    end_lat, end_lon, end_alt = (float(v) for v in points[-1])
    away = flat_distance_m(end_lat, end_lon, lat, lon)
    if away > within_m:
        raise AssertionError(
            f"ended {away:.1f} m from {_where(lat, lon)}, {away - within_m:.1f} m more than "
            f"the {within_m:g} m allowed: last position {_where(end_lat, end_lon)}, "
            f"{end_alt:.1f} m AMSL ({len(points)} positions)")
    return away
