"""The records the exact clearance check returns: samples for drawing, per-leg clearance."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["LegSamples", "LegClearance", "PathClearance", "frozen"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]


def frozen(a: ArrayLike, dtype: type) -> NDArray:
    """A read-only copy of ``a`` as ``dtype`` (results never share the caller's arrays)."""
    out: NDArray = np.array(a, dtype=dtype)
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
    """Clearance of one leg; the ``min_*`` position is NaN when no part had ground data."""

    index: int
    min_clearance_m: float
    min_lat: float
    min_lon: float
    min_fraction: float
    ground_m: float
    max_agl_m: float
    horizontal_m: float
    length_m: float
    unknown: bool
    terminal: bool


@dataclass(frozen=True, slots=True)
class PathClearance:
    """Per-leg clearance of a path; every array is read-only with shape ``(L,)`` for L legs.

    Attributes
    ----------
    min_clearance_m : exact lowest ``alt - ground`` over the leg's known ground, metres
        (negative = below ground; NaN if no part of the leg had ground data).
    min_lat, min_lon, min_fraction : where that minimum lies (degrees; 0..1 along the leg).
    ground_m : DEM height there, metres.
    max_agl_m : exact highest ``alt - ground`` over the leg's known ground (-inf: no data).
    horizontal_m : ground distance of the leg (WGS84, local ENU at its start), metres.
    length_m : 3-D length, ``hypot(horizontal_m, climb)``, metres.
    n_pieces : pieces the leg was cut into (one per DEM cell it passes through).
    unknown : True if any part of the leg lies on a void or off the DEM (not proven).
    terminal : True for the takeoff and landing legs (``VERTICAL_LEG_M``), which must only
        stay above ground.
    """

    min_clearance_m: FloatArray
    min_lat: FloatArray
    min_lon: FloatArray
    min_fraction: FloatArray
    ground_m: FloatArray
    max_agl_m: FloatArray
    horizontal_m: FloatArray
    length_m: FloatArray
    n_pieces: IntArray
    unknown: BoolArray
    terminal: BoolArray

    @property
    def n_legs(self) -> int:
        return int(self.min_clearance_m.shape[0])

    @property
    def min_clearance(self) -> float:
        """Lowest clearance over the en-route (non-terminal) legs, metres; NaN if none known."""
        values = self.min_clearance_m[~self.terminal]
        known = values[~np.isnan(values)]
        return float(known.min()) if known.size else math.nan

    @property
    def lowest_leg(self) -> int | None:
        """Index of the en-route leg with the lowest known clearance (None if there is none)."""
        values = np.where(self.terminal | np.isnan(self.min_clearance_m), np.inf,
                          self.min_clearance_m)
        return int(np.argmin(values)) if np.isfinite(values).any() else None

    def violations(self, required_m: float) -> BoolArray:
        """Legs that do not prove their clearance: en-route legs below ``required_m``,
        terminal legs below ground, and any leg on a void or off the DEM."""
        need = np.where(self.terminal, 0.0, required_m)
        low = ~(self.min_clearance_m >= need)  # NaN counts as a violation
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
            max_agl_m=float(self.max_agl_m[i]),
            horizontal_m=float(self.horizontal_m[i]),
            length_m=float(self.length_m[i]),
            unknown=bool(self.unknown[i]),
            terminal=bool(self.terminal[i]),
        )

    def legs(self) -> tuple[LegClearance, ...]:
        return tuple(self.leg(i) for i in range(self.n_legs))
