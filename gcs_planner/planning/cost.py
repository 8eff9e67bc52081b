"""The paper's cost F = F1 + F2 + F3 + F4 (eqs. 12-24), vectorized over any leading axes.

Paths come in as their segments' extents and the height excess of their checked points
(``segment_cost``); ``problem.PathProblem`` supplies both from the terrain it knows. Angles
are computed in radians and compared with the thresholds (given in degrees); the penalty
``k * angle`` uses ``units``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from gcs_planner.errors import InputError
from gcs_planner.jit import compiled
from gcs_planner.planning.limits import LIMIT_RANGES, PAPER_LIMITS, Limits
from gcs_planner.planning.options import Check, Units, parse_option

__all__ = ["CostConfig", "CostBreakdown", "segment_cost", "height_excess", "sample_excess"]

FloatArray = NDArray[np.float64]
_DEGREES_PER_RADIAN = 180.0 / np.pi
_SLACK = 1e-9  # of the kernel's quick angle tests: they may only err towards the exact test


@dataclass(frozen=True, slots=True)
class CostConfig:
    """Weights of eqs. (17), (21), (24) and the thresholds, derived from ``limits``.

    h_min is ground + ``limits.required_m`` + ``margin_m`` (the margin keeps legs clear
    between the checked samples); h_max is ``h_max_m``, else ``limits.ceiling_amsl_m`` (none
    if both are None); ``limits.ceiling_agl_m`` (None in the paper) also caps the height
    above ground at the nodes and samples, penalized like h_max. The defaults are the
    paper's (h_min = ground + 5 m, h_max = 200 m). ``check="segments"`` also applies the h_min
    test of eq. (22) at ``segment_samples`` equally spaced interior points of every segment
    (ALGORITHMS.md section 5); the paper checks the waypoints only.
    """

    limits: Limits = PAPER_LIMITS
    margin_m: float = 0.0
    h_max_m: float | None = None
    k_turn: float = 20.0
    k_climb: float = 20.0
    k_height: float = 30.0
    units: Units = Units.DEG
    check: Check = Check.WAYPOINTS
    segment_samples: int = 9

    def __post_init__(self) -> None:
        object.__setattr__(self, "units", parse_option(Units, self.units, "units"))
        object.__setattr__(self, "check", parse_option(Check, self.check, "check"))
        if self.segment_samples < 1:
            raise ValueError(f"segment_samples must be >= 1, got {self.segment_samples}")
        for name in ("k_turn", "k_climb", "k_height", "margin_m"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        agl = self.limits.ceiling_agl_m
        if agl is not None and not agl > self.clearance_m:
            raise InputError(f"must exceed the clearance plus DEM error and margin "
                             f"({self.clearance_m:g} m), got {agl:g}",
                             field=LIMIT_RANGES["ceiling_agl_m"][0])

    @property
    def clearance_m(self) -> float:
        """h_min above ground, metres: the required clearance plus the margin."""
        return self.limits.required_m + self.margin_m

    @property
    def ceiling_m(self) -> float:
        """h_max, metres AMSL (infinite for none)."""
        if self.h_max_m is not None:
            return self.h_max_m
        ceiling = self.limits.ceiling_amsl_m
        return math.inf if ceiling is None else ceiling

    @property
    def ceiling_agl_m(self) -> float | None:
        return self.limits.ceiling_agl_m

    @property
    def max_climb_deg(self) -> float:
        return self.limits.max_climb_deg

    @property
    def penalty_scale(self) -> float:
        """Factor from radians to the penalty unit."""
        return _DEGREES_PER_RADIAN if self.units is Units.DEG else 1.0

    @property
    def max_turn_rad(self) -> float:
        return self.limits.max_turn_deg / _DEGREES_PER_RADIAN

    @property
    def max_climb_rad(self) -> float:
        return self.limits.max_climb_deg / _DEGREES_PER_RADIAN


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
