"""GSA with the reference code's semantics, and CGSA: the same engine with the sine-map Kbest.

Rashedi et al. 2009 as their MATLAB code runs it (ALGORITHMS.md 1.2): masses from fitness
(eqs. 3-4), ``G(t) = G0 exp(-alpha t/T)`` (eq. 6), forces from the K heaviest agents with a
fresh random number per (i, j, d) (eqs. 5, 7), the passive mass cancelled against the
inertial one (eq. 8), ``v = rand * v + a`` and ``x = x + v`` (eqs. 9-10), and every
coordinate that left the box re-drawn uniformly at the start of an iteration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from gcs_planner.planning.chaos import kbest_schedule, sine_map
from gcs_planner.planning.engine import Draws
from gcs_planner.planning.gsa_kernels import gsa_move, new_streams, redraw_outside

__all__ = ["GsaConfig", "GsaState", "Gsa", "masses"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class GsaConfig:
    """GSA/CGSA settings; defaults are the paper's (G0 = 100, alpha = 20, r = 1, x0 = 0.7).

    ``chaos="sine"`` makes it CGSA. ``force_rand="per_pair"`` and ``velocity_rand="per_agent"``
    are the paper's literal ``rand_j``/``rand_i``; the reference code draws per dimension.
    ``bounds="clip"`` snaps to the box instead of re-drawing.
    """

    g0: float = 100.0
    alpha: float = 20.0
    final_percent: float = 2.0
    chaos: Literal["none", "sine"] = "none"
    sine_r: float = 1.0
    sine_x0: float = 0.7
    force_rand: Literal["per_dim", "per_pair"] = "per_dim"
    velocity_rand: Literal["per_dim", "per_agent"] = "per_dim"
    bounds: Literal["reinit", "clip"] = "reinit"

    def __post_init__(self) -> None:
        if self.g0 <= 0 or self.alpha < 0:
            raise ValueError(f"need g0 > 0 and alpha >= 0, got {self.g0}, {self.alpha}")
        if not 0 <= self.final_percent <= 100:
            raise ValueError(f"final_percent must be in [0, 100], got {self.final_percent}")
        choices = {"chaos": ("none", "sine"), "force_rand": ("per_dim", "per_pair"),
                   "velocity_rand": ("per_dim", "per_agent"), "bounds": ("reinit", "clip")}
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")


@dataclass(frozen=True, slots=True)
class GsaState:
    """Positions and velocities (B, P, D), the Kbest schedule (T,) and every run's stream.

    ``streams`` (B, 4) holds the SFC64 state the compiled moves draw their uniforms from; the
    moves advance it in place, like a ``Generator``.
    """

    X: FloatArray
    V: FloatArray
    kbest: NDArray[np.intp]
    streams: NDArray[np.uint64]


def masses(F: FloatArray) -> FloatArray:
    """Normalized masses (eqs. 3-4) of costs F (B, P): best 1 before normalizing, worst 0."""
    # m_i = (f_i - worst)/(best - worst); the denominator cancels in M_i = m_i / sum m_j
    m = F.max(axis=-1, keepdims=True) - F
    total = m.sum(axis=-1, keepdims=True)
    if total.all():  # the usual case: skip the equal-costs branch and its extra calls
        m /= total
        return m
    flat = total == 0  # all agents equal: every mass 1/N, as the reference code does
    return np.where(flat, 1.0 / F.shape[-1], m / np.where(flat, 1.0, total))


class Gsa:
    """The ask/tell moves of GSA (``chaos="none"``) and CGSA (``chaos="sine"``)."""

    def __init__(self, config: GsaConfig) -> None:
        self.config = config
        self.name = "CGSA" if config.chaos == "sine" else "GSA"

    def init(self, X: FloatArray, iterations: int, draws: Draws) -> GsaState:
        c = self.config
        chaos = sine_map(c.sine_x0, c.sine_r, iterations) if c.chaos == "sine" else None
        kbest = kbest_schedule(X.shape[1], iterations, chaos, c.final_percent)
        return GsaState(X, np.zeros_like(X), kbest, new_streams(draws.rngs))

    def ask(self, state: GsaState, lower: FloatArray, upper: FloatArray,
            draws: Draws) -> FloatArray:
        if self.config.bounds == "clip":
            return np.minimum(np.maximum(state.X, lower), upper)
        return redraw_outside(state.X, lower, upper, state.streams)

    def tell(self, state: GsaState, X: FloatArray, F: FloatArray, t: int,
             draws: Draws) -> GsaState:
        c = self.config
        M = masses(F)
        k = int(state.kbest[t - 1])
        # heaviest first, as MATLAB; contiguous, so that the kernel has a single signature
        heaviest = np.ascontiguousarray(np.argsort(-M, axis=-1, kind="stable")[:, :k])
        G = c.g0 * math.exp(-c.alpha * t / state.kbest.size)
        X_next, V_next = gsa_move(X, state.V, M, heaviest, G, state.streams,
                                  c.force_rand == "per_dim", c.velocity_rand == "per_dim")
        return GsaState(X_next, V_next, state.kbest, state.streams)
