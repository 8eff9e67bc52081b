"""The route frame: x along start -> goal, y across it (to the left), z AMSL metres.

East/north come from pymap3d's exact WGS84 ENU at the start with h = 0 (NOTES 4.1-4.2: ENU
only for the horizontal, never for the vertical, so z stays the AMSL height the DEM and the
autopilot use). The frame is rotated so the goal lies on the +x axis at ``(length_m, 0)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymap3d
from numpy.typing import ArrayLike, NDArray

__all__ = ["RouteFrame", "geodetic_to_route", "route_to_geodetic", "enu_to_route",
           "route_to_enu", "ceil_cm", "quantize_geodetic"]

FloatArray = NDArray[np.float64]
_WGS84_A = 6378137.0
_WGS84_E2 = 6.69437999014e-3


@dataclass(frozen=True, slots=True)
class RouteFrame:
    """A start and goal (degrees) defining the route frame.

    Attributes
    ----------
    lat0, lon0 : the start, origin of the frame, degrees.
    lat1, lon1 : the goal, degrees.
    bearing_deg : direction of +x, degrees clockwise from north (0..360).
    length_m : horizontal distance from start to goal in the frame, metres (> 0).
    """

    lat0: float
    lon0: float
    lat1: float
    lon1: float
    bearing_deg: float
    length_m: float

    @classmethod
    def from_endpoints(cls, start_lat: float, start_lon: float, goal_lat: float,
                       goal_lon: float) -> RouteFrame:
        """The frame with origin at the start and +x through the goal.

        Raises
        ------
        ValueError
            If a latitude is outside -90..90 or the goal coincides with the start.
        """
        for lat in (start_lat, goal_lat):
            if not -90.0 <= lat <= 90.0:
                raise ValueError(f"latitude must lie in -90..90 degrees, got {lat}")
        e, n, _ = pymap3d.geodetic2enu(goal_lat, goal_lon, 0.0, start_lat, start_lon, 0.0)
        length = math.hypot(float(e), float(n))
        if not length > 1e-3:
            raise ValueError("start and goal must be at least 1 mm apart")
        bearing = math.degrees(math.atan2(float(e), float(n))) % 360.0
        return cls(float(start_lat), float(start_lon), float(goal_lat), float(goal_lon),
                   bearing, length)

    @property
    def _axes(self) -> tuple[float, float]:
        """(east, north) components of the unit +x vector."""
        b = math.radians(self.bearing_deg)
        return math.sin(b), math.cos(b)


def _mean_radius_m(lat_deg: float) -> float:
    """Gaussian mean radius sqrt(M N) of WGS84 at ``lat_deg``, metres."""
    s = math.sin(math.radians(lat_deg))
    w2 = 1.0 - _WGS84_E2 * s * s
    return _WGS84_A * math.sqrt(1.0 - _WGS84_E2) / w2


def enu_to_route(east_m: ArrayLike, north_m: ArrayLike,
                 frame: RouteFrame) -> tuple[FloatArray, FloatArray]:
    """Rotate east/north offsets from the start (metres) into route (x, y) metres."""
    ue, un = frame._axes
    e = np.asarray(east_m, dtype=np.float64)
    n = np.asarray(north_m, dtype=np.float64)
    # +y is +x turned 90 degrees to the left (counter-clockwise seen from above)
    return e * ue + n * un, -e * un + n * ue


def route_to_enu(x_m: ArrayLike, y_m: ArrayLike,
                 frame: RouteFrame) -> tuple[FloatArray, FloatArray]:
    """Route (x, y) metres back to east/north offsets from the start, metres."""
    ue, un = frame._axes
    x = np.asarray(x_m, dtype=np.float64)
    y = np.asarray(y_m, dtype=np.float64)
    return x * ue - y * un, x * un + y * ue


def geodetic_to_route(lat: ArrayLike, lon: ArrayLike, alt_amsl_m: ArrayLike,
                      frame: RouteFrame) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(lat, lon) degrees and AMSL metres to route (x, y, z) metres; broadcasts.

    z is the AMSL height unchanged; x, y come from ENU at the start with h = 0.
    """
    lat_a, lon_a, alt = np.broadcast_arrays(np.asarray(lat, dtype=np.float64),
                                            np.asarray(lon, dtype=np.float64),
                                            np.asarray(alt_amsl_m, dtype=np.float64))
    e, n, _ = pymap3d.geodetic2enu(lat_a, lon_a, 0.0, frame.lat0, frame.lon0, 0.0)
    x, y = enu_to_route(e, n, frame)
    return np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64), alt.copy()


def route_to_geodetic(x_m: ArrayLike, y_m: ArrayLike, z_m: ArrayLike,
                      frame: RouteFrame) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Route (x, y, z) metres to (lat, lon) degrees and AMSL metres; broadcasts.

    The ENU up offset is set to the ellipsoid's drop ``-d^2/2R`` below the tangent plane, so
    the point lands on the ellipsoid where ``geodetic_to_route`` started (round trip to
    micrometres over 10 km); z is kept as the AMSL height.
    """
    x, y, z = np.broadcast_arrays(np.asarray(x_m, dtype=np.float64),
                                  np.asarray(y_m, dtype=np.float64),
                                  np.asarray(z_m, dtype=np.float64))
    e, n = route_to_enu(x, y, frame)
    drop = -(e * e + n * n) / (2.0 * _mean_radius_m(frame.lat0))
    lat, lon, _ = pymap3d.enu2geodetic(e, n, drop, frame.lat0, frame.lon0, 0.0)
    return np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64), z.copy()


def ceil_cm(value_m: float, base_m: float = 0.0) -> float:
    """The smallest whole-centimetre ``z`` with ``base_m + z >= value_m`` in floats.

    Mission altitudes are rounded up, never to nearest: ArduPilot stores whole centimetres
    and files print a few decimals, and clearance must never shrink on the way. ``base_m``
    is what the altitude is relative to (home, or the ground for the terrain frame), added
    back exactly as the checks add it. A plain ``ceil(v * 100) / 100`` is off by a
    centimetre where ``v * 100`` rounds up in floats (0.07 * 100 = 7.000000000000001), so
    the result is corrected to the smallest such value.
    """
    if not (math.isfinite(value_m) and math.isfinite(base_m)):
        raise ValueError(f"altitude must be finite, got {value_m} above {base_m}")
    k = math.ceil((value_m - base_m) * 100.0)
    while base_m + (k - 1) / 100.0 >= value_m:
        k -= 1
    while base_m + k / 100.0 < value_m:
        k += 1
    return k / 100.0


def quantize_geodetic(points: ArrayLike) -> FloatArray:
    """(N, 3) (lat, lon, alt AMSL) as a mission stores them: degE7 lat/lon, altitudes rounded
    up to the centimetre. Checking this path checks what is written and sent."""
    p = np.array(points, dtype=np.float64)
    out = np.empty_like(p)
    out[..., :2] = np.round(p[..., :2] * 1e7) / 1e7
    out[..., 2] = np.vectorize(ceil_cm, otypes=[np.float64])(p[..., 2])
    return out
