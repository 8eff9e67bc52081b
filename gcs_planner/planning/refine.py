"""A deterministic, vectorized compass search that polishes an optimizer's best path.

GSA's step size decays as exp(-alpha t/T), so its second half barely moves (ALGORITHMS.md
1.2); the last metres of a terrain-following path (riding the clearance boundary) are found
faster by probing every coordinate +-step in one cost call and halving the step when no
probe improves. The result is never worse than the starting point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs_planner.planning.problem import Problem

__all__ = ["CompassResult", "compass_search"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class CompassResult:
    """Polished point ``x`` (D,), its ``cost``, cost evaluations and iterations used."""

    x: FloatArray
    cost: float
    n_evals: int
    n_iter: int


def compass_search(problem: Problem, x0: FloatArray, step: FloatArray, *,
                   min_step: float, max_iter: int = 400) -> CompassResult:
    """Minimize ``problem.cost`` from ``x0`` by coordinate probes, inside the bounds.

    Parameters
    ----------
    problem : bounds and a vectorized cost.
    x0 : (D,) start point.  step : (D,) initial probe sizes (same units as x).
    min_step : stop once every probe size is below this.
    max_iter : at most this many cost calls of 2D + 1 points each.

    Each iteration evaluates ``x +- step_d e_d`` for every d and the combined move of all
    improving directions, takes the best if it improves, else halves the step.
    """
    lo, hi = problem.lower, problem.upper
    x = np.clip(np.asarray(x0, dtype=np.float64), lo, hi)
    f = float(problem.cost(x[None])[0])
    h = np.asarray(step, dtype=np.float64).copy()
    dim = x.size
    eye = np.eye(dim)
    evals, it = 1, 0
    while it < max_iter and h.max() >= min_step:
        it += 1
        probes = np.concatenate([x + eye * h, x - eye * h])
        F = problem.cost(np.clip(probes, lo, hi))
        gain = f - F
        best_dir = np.where(gain[:dim] >= gain[dim:], 1.0, -1.0)
        useful = np.maximum(gain[:dim], gain[dim:]) > 0
        combined = np.clip(x + best_dir * h * useful, lo, hi)
        fc = float(problem.cost(combined[None])[0])
        evals += 2 * dim + 1
        k = int(np.argmin(F))
        if fc < f and fc <= F[k]:
            x, f = combined, fc
        elif F[k] < f:
            x, f = np.clip(probes[k], lo, hi), float(F[k])
        else:
            h *= 0.5
    return CompassResult(x, f, evals, it)
