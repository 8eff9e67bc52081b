"""The paper's cost F = F1 + F2 + F3 + F4 (eqs. 12-24), vectorized over any leading axes.

Paths come in as node coordinates: ``x`` of shape ``(n,)`` (fixed planes) and ``y``, ``z`` of
shape ``(..., n)``; ground heights at the nodes (and optionally at interior samples of every
segment) are supplied by the caller, who knows the terrain. Angles are computed in radians and
compared with the thresholds in degrees; the penalty ``k * angle`` uses ``units``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

__all__ = ["CostConfig", "CostBreakdown", "path_cost"]

FloatArray = NDArray[np.float64]
Units = Literal["deg", "rad"]
Check = Literal["waypoints", "segments"]
_DEGREES_PER_RADIAN = 180.0 / np.pi


@dataclass(frozen=True, slots=True)
class CostConfig:
    """Weights and limits of eqs. (16), (20), (22); the paper's values are the defaults.

    ``clearance_m`` is h_min above ground (h_min = ground + 5); ``ceiling_m`` is h_max (AMSL).
    ``ceiling_agl_m`` (None in the paper) also caps the height above ground, at the nodes and,
    in segments mode, at the segment samples; it is penalized like h_max.
    ``check="segments"`` also applies the h_min test of eq. (22) at ``segment_samples``
    equally spaced interior points of every segment (ALGORITHMS.md section 5); the paper
    checks the waypoints only.
    """

    k_turn: float = 20.0
    k_climb: float = 20.0
    k_height: float = 30.0
    max_turn_deg: float = 60.0
    max_climb_deg: float = 45.0
    clearance_m: float = 5.0
    ceiling_m: float = 200.0
    units: Units = "deg"
    check: Check = "waypoints"
    segment_samples: int = 9
    ceiling_agl_m: float | None = None

    def __post_init__(self) -> None:
        if self.units not in ("deg", "rad"):
            raise ValueError(f"units must be 'deg' or 'rad', got {self.units!r}")
        if self.check not in ("waypoints", "segments"):
            raise ValueError(f"check must be 'waypoints' or 'segments', got {self.check!r}")
        if self.segment_samples < 1:
            raise ValueError(f"segment_samples must be >= 1, got {self.segment_samples}")
        for name in ("k_turn", "k_climb", "k_height", "clearance_m"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.ceiling_agl_m is not None and not self.ceiling_agl_m > self.clearance_m:
            raise ValueError(f"ceiling_agl_m must be > clearance_m ({self.clearance_m}), "
                             f"got {self.ceiling_agl_m}")
        if not 0 < self.max_turn_deg <= 180 or not 0 < self.max_climb_deg <= 90:
            raise ValueError("max_turn_deg must be in (0, 180] and max_climb_deg in (0, 90]")

    @property
    def penalty_scale(self) -> float:
        """Factor from radians to the penalty unit."""
        return _DEGREES_PER_RADIAN if self.units == "deg" else 1.0

    @property
    def max_turn_rad(self) -> float:
        return self.max_turn_deg / _DEGREES_PER_RADIAN

    @property
    def max_climb_rad(self) -> float:
        return self.max_climb_deg / _DEGREES_PER_RADIAN


@dataclass(frozen=True, slots=True)
class CostBreakdown:
    """The four terms and their sum, each of the caller's leading shape ``(...)``.

    F1 length (m), F2 turning, F3 climbing, F4 height penalty (in segments mode F4 also holds
    the h_min violations of the segment samples). ``feasible`` is F2 = F3 = F4 = 0.
    """

    total: FloatArray
    length: FloatArray
    turn: FloatArray
    climb: FloatArray
    height: FloatArray

    @property
    def feasible(self) -> NDArray[np.bool_]:
        return (self.turn == 0) & (self.climb == 0) & (self.height == 0)

    def as_dict(self, index: int | tuple[int, ...] = ()) -> dict[str, float]:
        """F1..F4 and F of one path, as plain floats (for reports and JSON)."""
        return {
            "F1": float(self.length[index]),
            "F2": float(self.turn[index]),
            "F3": float(self.climb[index]),
            "F4": float(self.height[index]),
            "F": float(self.total[index]),
        }


def path_cost(x: FloatArray, y: FloatArray, z: FloatArray, ground: FloatArray,
              config: CostConfig, sample_ground: FloatArray | None = None,
              sample_z: FloatArray | None = None) -> CostBreakdown:
    """Cost of paths through nodes ``(x[i], y[..., i], z[..., i])``.

    Parameters
    ----------
    x : (n,) node x in metres, strictly increasing (the paper's planes).
    y, z : (..., n) node y and z (AMSL) in metres.
    ground : (..., n) ground height under each node, metres.
    config : weights, limits and units.
    sample_ground, sample_z : (..., n-1, S) ground and path height at interior samples of every
        segment; used only when ``config.check == "segments"``.

    Returns
    -------
    CostBreakdown with arrays of shape ``(...)``.
    """
    dx = x[1:] - x[:-1]
    dy = y[..., 1:] - y[..., :-1]
    dz = z[..., 1:] - z[..., :-1]
    # In-place arithmetic below: these arrays are tiny, so numpy's per-call overhead dominates.
    horizontal = dy * dy
    horizontal += dx * dx
    length = dz * dz
    length += horizontal
    length = np.sqrt(length, out=length).sum(axis=-1)  # eqs. (12)-(13)
    np.sqrt(horizontal, out=horizontal)

    # eq. (15) as the angle between consecutive horizontal projections, via atan2 for robustness
    cross = dy[..., 1:] * dx[:-1]
    cross -= dy[..., :-1] * dx[1:]
    dot = dy[..., :-1] * dy[..., 1:]
    dot += dx[:-1] * dx[1:]
    scale = config.penalty_scale
    turn = _threshold_penalty(np.arctan2(np.abs(cross, out=cross), dot), config.max_turn_rad,
                              config.k_turn * scale)  # eqs. (16)-(17)
    climb = _threshold_penalty(np.arctan2(np.abs(dz, out=dz), horizontal),
                               config.max_climb_rad, config.k_climb * scale)  # eqs. (19)-(21)

    below = ground + config.clearance_m
    below -= z
    height = np.maximum(below, z - config.ceiling_m, out=below)  # eq. (22)
    if config.ceiling_agl_m is not None:
        height = np.maximum(height, z - ground - config.ceiling_agl_m, out=height)
    height = np.maximum(height, 0.0, out=height).sum(axis=-1)  # eq. (23)
    if config.check == "segments" and sample_ground is not None and sample_z is not None:
        below = sample_ground + config.clearance_m
        below -= sample_z
        if config.ceiling_agl_m is not None:
            below = np.maximum(below, sample_z - sample_ground - config.ceiling_agl_m, out=below)
        height += np.maximum(below, 0.0, out=below).sum(axis=(-2, -1))
    height *= config.k_height
    return CostBreakdown(length + turn + climb + height, length, turn, climb, height)


def _threshold_penalty(angle_rad: FloatArray, limit_rad: float, weight: float) -> FloatArray:
    """Sum over the last axis of ``weight * angle`` where the angle exceeds its limit."""
    angle_rad *= angle_rad > limit_rad
    return weight * angle_rad.sum(axis=-1)
