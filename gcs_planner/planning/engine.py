"""The one optimization loop every algorithm shares: ask, evaluate, track the best, tell.

Algorithms only supply ``init``/``ask``/``tell`` on a population of shape ``(B, P, D)``,
where ``B`` independent runs advance together (B = 1 for a single run). Each run draws from
its own ``numpy.random.Generator`` (or from a stream seeded from it), so run b of a batch
equals a single run with generator b.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from gcs_planner.planning.problem import Problem
from gcs_planner.planning.result import Budget, RunResult, StopReason
from gcs_planner.progress import ProgressEvent, ProgressFn, report

__all__ = ["Draws", "Algorithm", "Sampler", "uniform_sampler", "minimize", "minimize_batch",
           "spawn_generators"]

FloatArray = NDArray[np.float64]
PROGRESS_STEPS = 100


def spawn_generators(seed: int | np.random.SeedSequence,
                     count: int) -> list[np.random.Generator]:
    """``count`` independent generators from one seed (``SeedSequence.spawn``).

    They use the SFC64 bit generator: statistically sound, about 30 % faster than PCG64 here,
    and the generator GSA's compiled move continues in registers (``planning.gsa_kernels``).
    """
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return [np.random.Generator(np.random.SFC64(child)) for child in root.spawn(count)]


class Draws:
    """Uniform draws in [0, 1) for every run of a batch, each from its own generator."""

    def __init__(self, rngs: Sequence[np.random.Generator]) -> None:
        self.rngs = tuple(rngs)

    def random(self, shape: tuple[int, ...]) -> FloatArray:
        """(B, *shape) uniform numbers; row b comes from generator b."""
        out = np.empty((len(self.rngs), *shape))
        for row, rng in zip(out, self.rngs, strict=True):  # one call per run, not per agent
            rng.random(out=row)
        return out


Sampler = Callable[[Draws, int, FloatArray, FloatArray], FloatArray]
"""``sampler(draws, agents, lower, upper) -> (B, agents, D)``: the initial population."""


def uniform_sampler(draws: Draws, agents: int, lower: FloatArray,
                    upper: FloatArray) -> FloatArray:
    """Uniform in the box: the paper's initialisation (Step 1)."""
    return lower + (upper - lower) * draws.random((agents, lower.size))


class Algorithm(Protocol):
    """A population method split into its three moves (pymoo's ask/tell).

    States are immutable except for random-number streams, which advance in place like a
    ``Generator`` does: a state is meant to be used once.
    """

    name: str

    def init(self, X: FloatArray, iterations: int, draws: Draws) -> Any:
        """State for a run of ``iterations`` generations from the initial population X."""

    def ask(self, state: Any, lower: FloatArray, upper: FloatArray, draws: Draws) -> FloatArray:
        """(B, P, D) positions to evaluate now (bounds already handled)."""

    def tell(self, state: Any, X: FloatArray, F: FloatArray, t: int, draws: Draws) -> Any:
        """The next state after positions X cost F at iteration t (1-based)."""


def minimize(problem: Problem, algorithm: Algorithm, budget: Budget, *,
             rng: np.random.Generator, progress: ProgressFn | None = None,
             sampler: Sampler = uniform_sampler) -> RunResult:
    """Run ``algorithm`` once on ``problem``; seeded entirely by ``rng``."""
    return minimize_batch(problem, algorithm, budget, rngs=[rng], progress=progress,
                          sampler=sampler)[0]


def minimize_batch(problem: Problem, algorithm: Algorithm, budget: Budget, *,
                   rngs: Sequence[np.random.Generator], progress: ProgressFn | None = None,
                   sampler: Sampler = uniform_sampler) -> tuple[RunResult, ...]:
    """Run ``len(rngs)`` independent runs in lock step: one cost call per generation.

    ``sampler`` draws the initial population (uniform in the box by default, as the paper).
    """
    if len(rngs) < 1:
        raise ValueError("need at least one generator")
    started = time.perf_counter()
    draws = Draws(rngs)
    lower, upper = problem.lower, problem.upper
    iterations = budget.planned_iterations
    X0 = sampler(draws, budget.agents, lower, upper)
    if X0.shape != (len(draws.rngs), budget.agents, lower.size):
        raise ValueError(f"sampler returned shape {X0.shape}, expected "
                         f"{(len(draws.rngs), budget.agents, lower.size)}")
    state = algorithm.init(X0, iterations, draws)
    runs = len(draws.rngs)
    best_x = np.empty((runs, lower.size))
    best_f = np.full(runs, np.inf)
    history = np.empty((runs, iterations))
    every = max(1, iterations // PROGRESS_STEPS)
    stop: StopReason = "max_iter" if iterations == budget.iterations else "max_evals"
    done = 0
    for t in range(1, iterations + 1):
        X = algorithm.ask(state, lower, upper, draws)
        F = problem.cost(X)
        _track_best(X, F, best_x, best_f)
        history[:, t - 1] = best_f
        done = t
        if (t % every == 0 or t == iterations) and report(
                progress, ProgressEvent("optimize", t, iterations, float(best_f.min()))):
            stop = "callback"
            break
        if t < iterations:
            state = algorithm.tell(state, X, F, t, draws)
    elapsed = (time.perf_counter() - started) / runs
    return tuple(
        _result(problem, algorithm.name, best_x[b], best_f[b], history[b, :done],
                done * budget.agents, done, elapsed, stop)
        for b in range(runs))


def _track_best(X: FloatArray, F: FloatArray, best_x: FloatArray, best_f: FloatArray) -> None:
    """Update the best-so-far of every run in place (the population itself is not elitist)."""
    i = np.argmin(F, axis=1)
    rows = np.arange(F.shape[0])
    f = F[rows, i]
    better = f < best_f
    if better.any():  # rare late in a run: skip the fancy indexing then
        best_f[better] = f[better]
        best_x[better] = X[rows[better], i[better]]


def _result(problem: Problem, name: str, x: FloatArray, cost: float, history: FloatArray,
            n_evals: int, n_iter: int, elapsed: float, stop: StopReason) -> RunResult:
    evaluate = getattr(problem, "evaluate", None)
    breakdown = evaluate(x).as_dict() if evaluate is not None else {"F": float(cost)}
    return RunResult(name, x, float(cost), breakdown, history, n_evals, n_iter, elapsed, stop)
