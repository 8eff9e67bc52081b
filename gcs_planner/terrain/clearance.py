"""Height above ground along the straight legs of a geodetic path, densely sampled on a DEM."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymap3d
from numpy.typing import ArrayLike, NDArray

from gcs_planner.terrain.dem import Terrain

__all__ = ["LegClearance", "LegSamples", "PathClearance", "leg_clearance", "sample_legs"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]


def _frozen(a: ArrayLike, dtype: type) -> NDArray:
    out = np.array(a, dtype=dtype)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True)
class LegSamples:
    """Points every <= ``step_m`` along each leg, both ends included; all arrays ``(S,)``.

    ``leg`` is the leg index (0 = points[0] -> points[1]), ``fraction`` runs 0..1 along it;
    ``lat``/``lon`` degrees and ``alt_amsl_m`` metres vary linearly along the leg.
    """

    leg: IntArray
    fraction: FloatArray
    lat: FloatArray
    lon: FloatArray
    alt_amsl_m: FloatArray
    starts: IntArray  # (L,) index of each leg's first sample
    horizontal_m: FloatArray  # (L,) ground distance of each leg


@dataclass(frozen=True, slots=True)
class LegClearance:
    """Clearance of one leg; the ``min_*`` position is NaN when no sample had ground data."""

    index: int
    min_clearance_m: float
    min_lat: float
    min_lon: float
    min_fraction: float
    ground_m: float
    horizontal_m: float
    length_m: float
    n_samples: int
    unknown: bool


@dataclass(frozen=True, slots=True)
class PathClearance:
    """Per-leg clearance of a path; every array is read-only with shape ``(L,)`` for L legs.

    Attributes
    ----------
    min_clearance_m : lowest ``alt_amsl_m - ground`` over the leg's known samples, metres
        (negative = below ground; NaN if no sample of the leg had ground data).
    min_lat, min_lon, min_fraction : where that minimum lies (degrees; 0..1 along the leg).
    ground_m : DEM height there, metres.
    horizontal_m : ground distance of the leg (WGS84, local ENU at its start), metres.
    length_m : 3-D length, ``hypot(horizontal_m, climb)``, metres.
    n_samples : samples taken on the leg (ends included).
    unknown : True if any sample fell on a void or outside the DEM (clearance not proven).
    step_m : the largest spacing allowed between samples, metres.
    max_agl_m : highest ``alt_amsl_m - ground`` over the leg's known samples, metres.
    """

    min_clearance_m: FloatArray
    min_lat: FloatArray
    min_lon: FloatArray
    min_fraction: FloatArray
    ground_m: FloatArray
    horizontal_m: FloatArray
    length_m: FloatArray
    n_samples: IntArray
    unknown: BoolArray
    step_m: float
    max_agl_m: FloatArray  # (L,) highest height above the DEM on the leg (-inf: no data)

    @property
    def n_legs(self) -> int:
        return int(self.min_clearance_m.shape[0])

    @property
    def min_clearance(self) -> float:
        """Lowest clearance over all legs, metres (NaN if no leg had ground data)."""
        known = self.min_clearance_m[~np.isnan(self.min_clearance_m)]
        return float(known.min()) if known.size else math.nan

    def violations(self, required_m: float) -> BoolArray:
        """Legs that do not prove ``required_m`` of clearance: too low, or void/outside data."""
        low = ~(self.min_clearance_m >= required_m)  # NaN counts as a violation
        return low | self.unknown

    def leg(self, i: int) -> LegClearance:
        """The scalar record of leg ``i`` (for tables and messages)."""
        return LegClearance(
            index=i,
            min_clearance_m=float(self.min_clearance_m[i]),
            min_lat=float(self.min_lat[i]),
            min_lon=float(self.min_lon[i]),
            min_fraction=float(self.min_fraction[i]),
            ground_m=float(self.ground_m[i]),
            horizontal_m=float(self.horizontal_m[i]),
            length_m=float(self.length_m[i]),
            n_samples=int(self.n_samples[i]),
            unknown=bool(self.unknown[i]),
        )

    def legs(self) -> tuple[LegClearance, ...]:
        return tuple(self.leg(i) for i in range(self.n_legs))


def _check_points(points: ArrayLike) -> FloatArray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2:
        raise ValueError(f"points must have shape (N >= 2, 3) as (lat, lon, alt), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points must be finite")
    if np.any(np.abs(p[:, 0]) > 90):
        raise ValueError("latitudes must lie in -90..90 degrees")
    if np.any(np.abs(np.diff(p[:, 1])) > 180):
        raise ValueError("legs must not cross the antimeridian (longitude jump > 180 degrees)")
    return p


def sample_legs(points: ArrayLike, *, step_m: float) -> LegSamples:
    """Sample every leg of ``points`` ``(N, 3)`` (lat deg, lon deg, alt AMSL m) every <= step_m.

    Positions interpolate linearly in lat/lon, as autopilots track a leg in a local flat
    north-east frame; for legs under 10 km this is within ~2 m of the geodesic.

    Raises ``ValueError`` for a malformed path or ``step_m <= 0``.
    """
    if not step_m > 0:
        raise ValueError(f"step_m must be > 0, got {step_m}")
    p = _check_points(points)
    a, b = p[:-1], p[1:]
    e, n, _ = pymap3d.geodetic2enu(b[:, 0], b[:, 1], 0.0, a[:, 0], a[:, 1], 0.0)
    horizontal = np.hypot(e, n)
    counts = np.maximum(np.ceil(horizontal / step_m).astype(np.intp) + 1, 2)
    starts = np.concatenate(([0], np.cumsum(counts)[:-1])).astype(np.intp)
    leg = np.repeat(np.arange(len(counts), dtype=np.intp), counts)
    fraction = (np.arange(leg.size) - starts[leg]) / (counts[leg] - 1.0)
    pos = a[leg] + fraction[:, None] * (b - a)[leg]
    return LegSamples(
        leg=_frozen(leg, np.intp), fraction=_frozen(fraction, np.float64),
        lat=_frozen(pos[:, 0], np.float64), lon=_frozen(pos[:, 1], np.float64),
        alt_amsl_m=_frozen(pos[:, 2], np.float64), starts=_frozen(starts, np.intp),
        horizontal_m=_frozen(horizontal, np.float64),
    )


def _default_step(terrain: Terrain, step_m: float | None) -> float:
    limit = 0.5 * terrain.min_spacing_m
    if step_m is None:
        return limit
    if not 0 < step_m <= limit:
        raise ValueError(f"step_m must be in (0, {limit:.3f}] (half the DEM spacing), got {step_m}")
    return float(step_m)


def leg_clearance(
    points: ArrayLike, terrain: Terrain, *, step_m: float | None = None
) -> PathClearance:
    """Minimum height above the DEM along each straight leg of a path.

    Parameters
    ----------
    points : (N, 3) array of (lat deg, lon deg, alt AMSL m), N >= 2; leg i joins points i, i+1.
    terrain : a ``Dem`` or ``TileSet`` (anything with ``height``, ``min_spacing_m``).
    step_m : largest gap between samples, metres; default and maximum is half the DEM's finest
        post spacing (at least two samples per post interval, NOTES 1.2). Ground between two
        samples can still rise above both by a fraction of a cell's relief, so keep a margin
        in the required clearance.

    Returns
    -------
    PathClearance
        Per-leg minimum, where it occurs, lengths and a void/outside flag.

    Raises
    ------
    ValueError
        If ``points`` is malformed or ``step_m`` is outside its allowed range.
    """
    step = _default_step(terrain, step_m)
    s = sample_legs(points, step_m=step)
    ground = terrain.height(s.lat, s.lon)
    clear = s.alt_amsl_m - ground
    bad = np.isnan(clear)
    known = np.where(bad, np.inf, clear)
    leg_min = np.minimum.reduceat(known, s.starts)
    at_min = (known == leg_min[s.leg]) & ~bad
    first = np.minimum.reduceat(np.where(at_min, np.arange(clear.size), clear.size), s.starts)
    found = first < clear.size
    idx = np.where(found, first, s.starts)

    def pick(values: FloatArray) -> FloatArray:
        return _frozen(np.where(found, values[idx], np.nan), np.float64)

    climb = np.diff(np.asarray(points, dtype=np.float64)[:, 2])
    return PathClearance(
        min_clearance_m=pick(clear), min_lat=pick(s.lat), min_lon=pick(s.lon),
        min_fraction=pick(s.fraction), ground_m=pick(ground),
        horizontal_m=s.horizontal_m, length_m=_frozen(np.hypot(s.horizontal_m, climb), float),
        n_samples=_frozen(np.diff(np.append(s.starts, clear.size)), np.intp),
        unknown=_frozen(np.logical_or.reduceat(bad, s.starts), bool), step_m=step,
        max_agl_m=_frozen(np.fmax.reduceat(np.where(bad, -np.inf, clear), s.starts), float),
    )
