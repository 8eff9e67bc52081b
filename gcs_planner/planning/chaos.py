"""The sine map (eq. 25) and the Kbest schedules of GSA and CGSA (eq. 26)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["sine_map", "kbest_schedule"]


def sine_map(x0: float, r: float, steps: int) -> NDArray[np.float64]:
    """``x(t) = r sin(pi x(t-1))`` for t = 1..steps (eq. 25); x(0) itself is not included."""
    out = np.empty(steps)
    x = x0
    for t in range(steps):  # a scalar recurrence: inherently sequential, computed once per run
        x = r * math.sin(math.pi * x)
        out[t] = x
    return out


def kbest_schedule(agents: int, iterations: int, chaos: NDArray[np.float64] | None = None,
                   final_percent: float = 2.0) -> NDArray[np.intp]:
    """How many best agents attract the others at t = 1..T.

    ``K(t) = f + c(t) (T - t)/T (N - f)`` with ``f = N * final_percent / 100`` (the reference
    code's percentage written as a count), rounded half up and clamped to [1, N]. ``c(t) = 1``
    is GSA's linear schedule (N = 50 runs from 50 down to 1); ``c(t) = |x(t)|`` of the sine map
    is CGSA (eq. 26), so CGSA with ``|x| = 1`` is exactly GSA.
    """
    t = np.arange(1, iterations + 1)
    factor = np.ones(iterations) if chaos is None else np.abs(np.asarray(chaos, dtype=float))
    if factor.shape != (iterations,):
        raise ValueError(f"chaos must have shape ({iterations},), got {factor.shape}")
    final = agents * final_percent / 100.0
    k = np.floor(final + factor * (iterations - t) / iterations * (agents - final) + 0.5)
    return np.clip(k, 1, agents).astype(np.intp)
