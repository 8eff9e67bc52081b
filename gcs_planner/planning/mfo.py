"""Moth-flame optimization (Mirjalili 2015), vectorized, in two named variants.

``reference`` follows the MFO paper (eqs. 3.12-3.14) and Mirjalili's MATLAB demo v1.0
(``MFO.m``): flames are the best N positions found so far (each generation merges the current
moths into them, best N of 2N; the demo merges last generation's moths, one iteration late);
t is drawn per moth and dimension; moth i spirals about flame i while i <= flame_no and about
the last kept flame otherwise, at eq. 3.13's distance to that flame; moths always move;
positions are clipped to the box.

``paper`` reproduces the MFO row of the path-planning paper's Table 1 (docs/benchmarks.md,
"MFO variants", has the ablation): mealpy's selection (mealpy 3.0.3 ``OriginalMFO``,
``mealpy/swarm_based/MFO.py``: a moth keeps a new position only if it is better, and the
flames are those moths sorted) on ``MFO.m``'s own spiral (t per moth and dimension; a moth
past flame_no spirals about that flame at the distance to its own-index flame), with the
bound handling of the paper's GSA (Rashedi's ``space_bound.m``: a coordinate that leaves the
box is re-drawn uniformly in it). mealpy itself draws one t per moth, which leaves the best
path a few micrometres under h_min in a third of the runs, and clips, which strands runs
at penalised costs (over 20 seeds: 286 / 417 mean, 90 % / 60 % feasible).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from gcs_planner.planning.engine import Draws
from gcs_planner.planning.options import MfoVariant

__all__ = ["MfoConfig", "MfoState", "Mfo", "MFO_VARIANTS", "flame_count", "mfo_spiral"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class MfoConfig:
    """The details MFO implementations differ in (ablation: docs/benchmarks.md).

    ``b`` shapes the logarithmic spiral (b = 1 in both codes). ``t_per``: draw t per moth
    and dimension (MATLAB) or once per moth (mealpy). ``tail``: the flame moths past the flame
    count spiral about, the last kept (MATLAB) or the best (mealpy). ``tail_distance``: their
    D_i is measured to that flame (eq. 3.13) or to their own-index flame (both codes).
    ``greedy``: a moth keeps a new position only if it costs less. ``flames``: the best N
    positions ever (``archive``) or the moths sorted (``population``, with ``greedy`` the best
    of each moth's own track). ``bounds``: clip a coordinate that leaves the box to it (both
    codes) or re-draw it uniformly in the box (``reinit``, Rashedi's ``space_bound.m``, as our
    GSA does).
    """

    b: float = 1.0
    t_per: Literal["dimension", "moth"] = "dimension"
    tail: Literal["last", "best"] = "last"
    tail_distance: Literal["target", "own"] = "target"
    greedy: bool = False
    flames: Literal["archive", "population"] = "archive"
    bounds: Literal["clip", "reinit"] = "clip"

    def __post_init__(self) -> None:
        if not np.isfinite(self.b):
            raise ValueError(f"b must be finite, got {self.b}")
        for name, allowed in (("t_per", ("dimension", "moth")), ("tail", ("last", "best")),
                              ("tail_distance", ("target", "own")),
                              ("flames", ("archive", "population")),
                              ("bounds", ("clip", "reinit"))):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {', '.join(allowed)}, "
                                 f"got {getattr(self, name)!r}")


MFO_VARIANTS: Mapping[MfoVariant, MfoConfig] = MappingProxyType({
    MfoVariant.REFERENCE: MfoConfig(),
    MfoVariant.PAPER: MfoConfig(tail_distance="own", greedy=True, flames="population",
                                bounds="reinit"),
})
"""Each named variant's details (``[planner] mfo_variant``)."""


@dataclass(frozen=True, slots=True)
class MfoState:
    """Positions to evaluate next (B, P, D); the moths (B, P, D) they moved from and their
    costs (B, P) (kept apart for ``greedy``); flames (B, P, D) sorted best first, their costs
    (B, P)."""

    positions: FloatArray
    moths: FloatArray
    moth_cost: FloatArray
    flames: FloatArray
    flame_cost: FloatArray
    iterations: int
    fresh: FloatArray | None = None  # ``reinit``: uniform draws (B, P, D) for stray coordinates


def flame_count(t: int, iterations: int, agents: int) -> int:
    """Flames kept at iteration t (eq. 3.14): ``round(N - t (N - 1)/T)``, N down to 1."""
    return int(np.floor(agents - t * (agents - 1) / iterations + 0.5))


def mfo_spiral(moths: FloatArray, flames: FloatArray, n_flames: int, t: int, iterations: int,
               b: float, r: FloatArray, *, tail: str = "last",
               tail_distance: str = "target") -> FloatArray:
    """New moth positions (eqs. 3.12-3.13) from uniform draws r ((B, P, D) or (B, P, 1))."""
    agents = moths.shape[1]
    target = flames
    if n_flames < agents:
        index = np.arange(agents)
        target = flames[:, np.where(index < n_flames, index,
                                    n_flames - 1 if tail == "last" else 0)]
    a = -1.0 - t / iterations  # falls linearly from -1 to -2
    s = r * (a - 1.0)
    s += 1.0  # s in [a, 1]: tighter spirals late in the run
    growth = np.exp(s) if b == 1.0 else np.exp(b * s)
    s *= 2.0 * np.pi
    np.cos(s, out=s)
    # |D| e^(bs) cos(2 pi s) + F, in place, in that order (the same floats as the formula)
    step = np.subtract(target if tail_distance == "target" else flames, moths)
    np.abs(step, out=step)
    step *= growth
    step *= s
    step += target
    return step


class Mfo:
    """The ask/tell moves of MFO."""

    name = "MFO"

    def __init__(self, config: MfoConfig) -> None:
        self.config = config

    def init(self, X: FloatArray, iterations: int, draws: Draws) -> MfoState:
        inf = np.full(X.shape[:2], np.inf)
        fresh = draws.random(X.shape[1:]) if self.config.bounds == "reinit" else None
        return MfoState(X, X, inf, np.empty_like(X), inf, iterations, fresh)

    def ask(self, state: MfoState, lower: FloatArray, upper: FloatArray,
            draws: Draws) -> FloatArray:
        X = state.positions
        if self.config.bounds == "clip":
            return np.minimum(np.maximum(X, lower), upper)
        assert state.fresh is not None
        stray = X < lower
        stray |= X > upper
        if not stray.any():
            return X
        out = state.fresh * (upper - lower)
        out += lower
        np.copyto(out, X, where=~stray)
        return out

    def tell(self, state: MfoState, X: FloatArray, F: FloatArray, t: int,
             draws: Draws) -> MfoState:
        c = self.config
        agents = X.shape[1]
        moths, moth_cost = X, F
        if c.greedy:
            better = F < state.moth_cost
            moths = np.where(better[..., None], X, state.moths)
            moth_cost = np.where(better, F, state.moth_cost)
        if c.flames == "archive":
            pool_x = np.concatenate([state.flames, X], axis=1)
            pool_f = np.concatenate([state.flame_cost, F], axis=1)
        else:
            pool_x, pool_f = moths, moth_cost
        keep = np.argsort(pool_f, axis=1, kind="stable")[:, :agents]
        flames = np.take_along_axis(pool_x, keep[..., None], axis=1)
        flame_cost = np.take_along_axis(pool_f, keep, axis=1)
        n_flames = flame_count(t, state.iterations, agents)
        shape = X.shape[1:] if c.t_per == "dimension" else (agents, 1)
        fresh = None
        if c.bounds == "reinit":  # one call per run for the spiral's draws and the next ask's
            both = draws.random((2, *shape[:-1], X.shape[2]))
            r, fresh = both[:, 0, ..., : shape[-1]], both[:, 1]
        else:
            r = draws.random(shape)
        new = mfo_spiral(moths, flames, n_flames, t, state.iterations, c.b, r,
                         tail=c.tail, tail_distance=c.tail_distance)
        return MfoState(new, moths, moth_cost, flames, flame_cost, state.iterations, fresh)
