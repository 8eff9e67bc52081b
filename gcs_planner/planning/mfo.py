"""Moth-flame optimization (Mirjalili 2015) as the paper describes it, vectorized.

Flames are the best N positions found so far: each generation merges the current moths into
them (best N of 2N, eqs. 3.12-3.14 of the MFO paper; the MATLAB demo merges last
generation's moths, one iteration late). Moth i spirals about flame i while i <= flame_no and
about the last kept flame otherwise; positions are clipped to the box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs_planner.planning.engine import Draws

__all__ = ["MfoConfig", "MfoState", "Mfo", "flame_count", "mfo_spiral"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class MfoConfig:
    """``b`` shapes the logarithmic spiral; the paper uses b = 1."""

    b: float = 1.0

    def __post_init__(self) -> None:
        if not np.isfinite(self.b):
            raise ValueError(f"b must be finite, got {self.b}")


@dataclass(frozen=True, slots=True)
class MfoState:
    """Moths (B, P, D), flames (B, P, D) sorted best first, flame costs (B, P)."""

    moths: FloatArray
    flames: FloatArray
    flame_cost: FloatArray
    iterations: int


def flame_count(t: int, iterations: int, agents: int) -> int:
    """Flames kept at iteration t (eq. 3.14): ``round(N - t (N - 1)/T)``, N down to 1."""
    return int(np.floor(agents - t * (agents - 1) / iterations + 0.5))


def mfo_spiral(moths: FloatArray, flames: FloatArray, n_flames: int, t: int, iterations: int,
               b: float, r: FloatArray) -> FloatArray:
    """New moth positions (eqs. 3.12-3.13) from uniform draws r (B, P, D)."""
    agents = moths.shape[1]
    target = flames[:, np.minimum(np.arange(agents), n_flames - 1), :]
    a = -1.0 - t / iterations  # falls linearly from -1 to -2
    s = (a - 1.0) * r + 1.0  # s in [a, 1]: tighter spirals late in the run
    return np.abs(target - moths) * np.exp(b * s) * np.cos(2.0 * np.pi * s) + target


class Mfo:
    """The ask/tell moves of MFO."""

    name = "MFO"

    def __init__(self, config: MfoConfig) -> None:
        self.config = config

    def init(self, X: FloatArray, iterations: int, draws: Draws) -> MfoState:
        return MfoState(X, np.empty_like(X), np.full(X.shape[:2], np.inf), iterations)

    def ask(self, state: MfoState, lower: FloatArray, upper: FloatArray,
            draws: Draws) -> FloatArray:
        return np.minimum(np.maximum(state.moths, lower), upper)

    def tell(self, state: MfoState, X: FloatArray, F: FloatArray, t: int,
             draws: Draws) -> MfoState:
        agents = X.shape[1]
        pool_x = np.concatenate([state.flames, X], axis=1)
        pool_f = np.concatenate([state.flame_cost, F], axis=1)
        keep = np.argsort(pool_f, axis=1, kind="stable")[:, :agents]
        flames = np.take_along_axis(pool_x, keep[..., None], axis=1)
        flame_cost = np.take_along_axis(pool_f, keep, axis=1)
        n_flames = flame_count(t, state.iterations, agents)
        moths = mfo_spiral(X, flames, n_flames, t, state.iterations, self.config.b,
                           draws.random(X.shape[1:]))
        return MfoState(moths, flames, flame_cost, state.iterations)
