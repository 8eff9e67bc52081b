"""The paper's cost F = F1 + F2 + F3 + F4 (eqs. 12-24), vectorized over any leading axes.

Paths come in as node coordinates: ``x`` of shape ``(n,)`` (fixed planes) and ``y``, ``z`` of
shape ``(..., n)``; ground heights at the nodes (and optionally at interior samples of every
segment) are supplied by the caller, who knows the terrain. Angles are computed in radians and
compared with the thresholds (given in degrees); the penalty ``k * angle`` uses ``units``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from gcs_planner.jit import compiled

__all__ = ["CostConfig", "CostBreakdown", "path_cost", "segment_cost", "height_excess",
           "sample_excess"]

FloatArray = NDArray[np.float64]
Units = Literal["deg", "rad"]
Check = Literal["waypoints", "segments"]
_DEGREES_PER_RADIAN = 180.0 / np.pi
_SLACK = 1e-9  # of the kernel's quick angle tests: they may only err towards the exact test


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

    def reshaped(self, shape: tuple[int, ...]) -> CostBreakdown:
        """The same figures with every array reshaped to ``shape``."""
        return CostBreakdown(*(np.reshape(a, shape) for a in
                               (self.total, self.length, self.turn, self.climb, self.height)))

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
    lead = y.shape[:-1]
    rows = [np.reshape(a, (-1, a.shape[-1])).T for a in (y, z, ground)]
    yT, zT, groundT = rows
    excess = height_excess(zT, groundT, config)
    if config.check == "segments" and sample_ground is not None and sample_z is not None:
        def flat(a: FloatArray) -> FloatArray:
            return np.reshape(a, (-1, a.shape[-2] * a.shape[-1])).T
        excess = np.concatenate([excess, sample_excess(flat(sample_z), flat(sample_ground),
                                                       config)])
    parts = segment_cost(x[1:] - x[:-1], yT[1:] - yT[:-1], zT[1:] - zT[:-1], excess, config)
    return parts.reshaped(lead)


def height_excess(z: FloatArray, ground: FloatArray, config: CostConfig) -> FloatArray:
    """Metres by which nodes break h_min, h_max (and the AGL ceiling): eq. (22) before max(0)."""
    below = ground + config.clearance_m
    below -= z
    excess = np.maximum(below, z - config.ceiling_m, out=below)
    if config.ceiling_agl_m is not None:
        excess = np.maximum(excess, z - ground - config.ceiling_agl_m, out=excess)
    return excess


def sample_excess(z: FloatArray, ground: FloatArray, config: CostConfig) -> FloatArray:
    """Like ``height_excess`` for segment samples, which are tested against h_min (and AGL)."""
    below = ground + config.clearance_m
    below -= z
    if config.ceiling_agl_m is not None:
        below = np.maximum(below, z - ground - config.ceiling_agl_m, out=below)
    return below


def segment_cost(dx: FloatArray, dy: FloatArray, dz: FloatArray, excess: FloatArray,
                 config: CostConfig, excess_offset: float = 0.0) -> CostBreakdown:
    """F1..F4 of M paths from their segments' extents and their checked points' height excess.

    The layout is quantity first, paths last: row ``s`` of ``dy`` holds segment s of every path.

    Parameters
    ----------
    dx : (n-1,) segment extents along x, metres, all > 0.
    dy, dz : (n-1, M) segment extents along y and z, metres.
    excess : (E, M) height excess (``height_excess``/``sample_excess``) of every checked point.
    excess_offset : positive excess of points left out of ``excess`` (fixed start and goal).

    Returns
    -------
    CostBreakdown with arrays of shape ``(M,)``.
    """
    sums = _segment_sums(dx, dy, dz, excess, config.max_turn_rad, config.max_climb_rad,
                         _weights(config), excess_offset)
    return CostBreakdown(*sums)  # five views of one (5, M) buffer


@compiled
def _segment_sums(dx: FloatArray, dy: FloatArray, dz: FloatArray, excess: FloatArray,
                  max_turn: float, max_climb: float, weights: FloatArray,
                  excess_offset: float) -> FloatArray:  # pragma: no cover - compiled
    """(5, M) rows F, F1, F2, F3, F4 of ``segment_cost``, in one compiled pass over the paths.

    Compiled, not numpy: at the paper's sizes (10 segments, 50 paths) numpy's per-call
    overhead was most of the optimizer's time. A cheap test on cosines and tangents, with a
    little slack, skips the angles that are clearly within their limit; ``atan2`` decides the
    rest exactly as eqs. (16) and (20) read. NaN is never skipped, so it stays visible.
    """
    segments, paths = dy.shape
    turn_filter = math.cos(max_turn) + _SLACK  # an angle is within its limit if cos >= this
    climb_filter = math.tan(max_climb) * (1.0 - _SLACK)  # ... or if tan <= this
    out = np.empty((5, paths))
    for m in range(paths):
        length = turn = climb = 0.0
        previous = 0.0  # horizontal length of the previous segment
        for s in range(segments):
            squared = dx[s] * dx[s] + dy[s, m] * dy[s, m]
            horizontal = math.sqrt(squared)
            length += math.sqrt(squared + dz[s, m] * dz[s, m])  # eqs. (12)-(13)
            if not abs(dz[s, m]) <= horizontal * climb_filter:  # eqs. (19)-(20)
                angle = math.atan2(abs(dz[s, m]), horizontal)
                if not angle <= max_climb:
                    climb += angle
            if s > 0:  # eqs. (15)-(16): the angle between consecutive horizontal directions
                dot = dx[s - 1] * dx[s] + dy[s - 1, m] * dy[s, m]
                if not dot >= previous * horizontal * turn_filter:
                    cross = dx[s - 1] * dy[s, m] - dy[s - 1, m] * dx[s]
                    angle = math.atan2(abs(cross), dot)
                    if not angle <= max_turn:
                        turn += angle
            previous = horizontal
        height = excess_offset
        for e in range(excess.shape[0]):  # eqs. (22)-(23)
            if not excess[e, m] <= 0.0:
                height += excess[e, m]
        turn *= weights[0]
        climb *= weights[1]
        height *= weights[2]
        out[0, m] = length + turn + climb + height
        out[1, m] = length
        out[2, m] = turn
        out[3, m] = climb
        out[4, m] = height
    return out


@lru_cache(maxsize=64)
def _weights(config: CostConfig) -> FloatArray:
    """Penalty weights of turn (eq. 17), climb (eq. 21) and height (eq. 24), per rad or m."""
    scale = config.penalty_scale
    weights = np.array([config.k_turn * scale, config.k_climb * scale, config.k_height])
    weights.setflags(write=False)
    return weights
