"""The paper's experiment (Table 1): every algorithm, 30 seeded runs, on both environments."""

from __future__ import annotations

import copy
from collections.abc import Mapping
from concurrent.futures import Executor
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gcs_planner.executors import InlineExecutor, run_ordered
from gcs_planner.planning.algorithms import ALGORITHMS, algorithm
from gcs_planner.planning.cost import CostConfig
from gcs_planner.planning.engine import minimize_batch, spawn_generators
from gcs_planner.planning.options import (
    DEFAULT_MFO_VARIANT,
    PAPER_ORDER,
    Check,
    MfoVariant,
    Optimizer,
    Units,
    parse_option,
)
from gcs_planner.planning.problem import PathProblem
from gcs_planner.planning.result import Budget, RunResult
from gcs_planner.progress import ProgressEvent, ProgressFn, report
from gcs_planner.terrain.synthetic import PAPER_ENVIRONMENTS, PaperEnvironment

__all__ = ["ALGORITHMS", "PAPER_ORDER", "PAPER_TABLE1", "Table1Settings", "AlgorithmStats",
           "run_table1", "paper_problem"]

MFO, GSA, CGSA = PAPER_ORDER

# Table 1 of the paper: (mean, std) of the final cost over 30 runs.
PAPER_TABLE1: dict[str, dict[Optimizer, tuple[float, float]]] = {
    "simple": {MFO: (316.9510, 13.1586), GSA: (313.6128, 1.8159), CGSA: (287.8801, 1.3560)},
    "complex": {MFO: (325.2160, 10.4573), GSA: (314.7781, 1.8197), CGSA: (304.2916, 1.1928)},
}
CURVE_POINTS = 100
CHUNKS_PER_PAIR = 3  # tasks per pair on an executor: 18 balance well over a few workers
# Seconds per run relative to CGSA at the paper's settings (bench table1, 2 cores): only the
# order the tasks are submitted in, slowest first, so the last ones to finish are short.
_RELATIVE_COST = {Optimizer.GSA: 1.65, Optimizer.MFO: 1.15, Optimizer.CGSA: 1.0}


@dataclass(frozen=True, slots=True)
class Table1Settings:
    """The paper's settings are the defaults (section 4.1); ``mfo_variant`` is the MFO
    that reproduces its row (``planning.mfo``)."""

    runs: int = 30
    iterations: int = 3000
    agents: int = 50
    planes: int = 11
    check: Check = Check.WAYPOINTS
    units: Units = Units.DEG
    seed: int = 0
    algorithms: tuple[Optimizer, ...] = PAPER_ORDER
    environments: tuple[str, ...] = ("simple", "complex")
    mfo_variant: MfoVariant = DEFAULT_MFO_VARIANT

    def __post_init__(self) -> None:
        if self.runs < 1:
            raise ValueError(f"runs must be >= 1, got {self.runs}")
        if self.planes < 3:
            raise ValueError(f"planes must be >= 3, got {self.planes}")
        object.__setattr__(self, "algorithms", tuple(
            parse_option(Optimizer, a, "algorithms") for a in self.algorithms))
        object.__setattr__(self, "check", parse_option(Check, self.check, "check"))
        object.__setattr__(self, "units", parse_option(Units, self.units, "units"))
        object.__setattr__(self, "mfo_variant",
                           parse_option(MfoVariant, self.mfo_variant, "mfo_variant"))
        unknown = [e for e in self.environments if e not in PAPER_ENVIRONMENTS]
        if unknown:
            raise ValueError(f"unknown environment {unknown[0]!r}")
        Budget(self.iterations, self.agents)
        CostConfig(units=self.units, check=self.check)


@dataclass(frozen=True, slots=True)
class AlgorithmStats:
    """Summary of the runs of one algorithm on one environment."""

    environment: str
    algorithm: Optimizer
    costs: NDArray[np.float64]
    feasible_rate: float
    seconds_per_run: float
    best_path: NDArray[np.float64]
    breakdown: dict[str, float]
    mean_curve: NDArray[np.float64]
    curve_iterations: NDArray[np.intp] = field(repr=False)

    @property
    def mean(self) -> float:
        return float(self.costs.mean())

    @property
    def std(self) -> float:
        return float(self.costs.std(ddof=1)) if self.costs.size > 1 else 0.0

    def to_json(self) -> dict[str, Any]:
        return {
            "mean": self.mean, "std": self.std,
            "best": float(self.costs.min()), "worst": float(self.costs.max()),
            "feasible_rate": self.feasible_rate, "seconds_per_run": self.seconds_per_run,
            "best_path": self.best_path.tolist(), "breakdown": self.breakdown,
            "mean_curve": self.mean_curve.tolist(),
            "curve_iterations": self.curve_iterations.tolist(),
        }


def paper_problem(env: PaperEnvironment, settings: Table1Settings) -> PathProblem:
    """The path problem of one paper environment under the experiment's settings."""
    config = CostConfig(units=settings.units, check=settings.check)
    return PathProblem(env.terrain, env.start, env.goal, settings.planes, env.y_bounds,
                       env.z_bounds, config)


def run_table1(settings: Table1Settings, *, progress: ProgressFn | None = None,
               executor: Executor | None = None) -> list[AlgorithmStats]:
    """Run every (environment, algorithm) pair as ``settings.runs`` seeded runs.

    Seeds: ``SeedSequence(seed)`` spawns one child per pair (in the order of
    ``environments`` x ``algorithms``), each of which spawns one child per run.

    ``executor`` (``gcs_planner.executors``): each pair's runs go to it as up to
    ``CHUNKS_PER_PAIR`` tasks, the slowest algorithm's first, and ``progress`` hears of each
    finished task. None or an ``InlineExecutor``: the pairs run here, each one batch, with
    progress per iteration. The results are the same bit for bit either way (run b of a
    batch equals that run alone with generator b); only ``seconds_per_run`` differs.
    """
    pairs = [(e, a) for e in settings.environments for a in settings.algorithms]
    seeds = np.random.SeedSequence(settings.seed).spawn(len(pairs))
    problems = {name: paper_problem(PAPER_ENVIRONMENTS[name](), settings)
                for name in settings.environments}
    if executor is None or isinstance(executor, InlineExecutor):
        batches = _run_here(settings, pairs, seeds, problems, progress)
    else:
        batches = _run_chunks(settings, pairs, seeds, executor, progress)
    return [_summarize(problems[env], env, alg, results)
            for (env, alg), results in zip(pairs, batches, strict=True)]


def _run_here(settings: Table1Settings, pairs: list[tuple[str, Optimizer]],
              seeds: list[np.random.SeedSequence], problems: Mapping[str, PathProblem],
              progress: ProgressFn | None) -> list[tuple[RunResult, ...]]:
    budget = _budget(settings)
    batches = []
    for index, ((env, alg), seed) in enumerate(zip(pairs, seeds, strict=True)):
        rngs = spawn_generators(seed, settings.runs)
        offset = index * budget.iterations
        batches.append(minimize_batch(
            problems[env], algorithm(alg, settings.mfo_variant), budget, rngs=rngs,
            progress=_shifted(progress, offset, len(pairs) * budget.iterations,
                              f"{env} {alg.name}")))
    return batches


@dataclass(frozen=True, slots=True)
class _Chunk:
    """Runs ``start``..``stop - 1`` of one pair, whose seed is ``seed``: one task."""

    settings: Table1Settings
    environment: str
    algorithm: Optimizer
    seed: np.random.SeedSequence
    start: int
    stop: int


def _run_chunks(settings: Table1Settings, pairs: list[tuple[str, Optimizer]],
                seeds: list[np.random.SeedSequence], executor: Executor,
                progress: ProgressFn | None) -> list[tuple[RunResult, ...]]:
    bounds = np.linspace(0, settings.runs, min(settings.runs, CHUNKS_PER_PAIR) + 1).round()
    chunks = [_Chunk(settings, env, alg, seed, int(lo), int(hi))
              for (env, alg), seed in zip(pairs, seeds, strict=True)
              for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)]
    chunks.sort(key=lambda c: -_RELATIVE_COST.get(c.algorithm, 1.0) * (c.stop - c.start))
    done = run_ordered(executor, _run_chunk, chunks, progress=progress, stage="table1")
    runs: dict[tuple[str, Optimizer], list[tuple[int, tuple[Any, ...]]]] = {p: [] for p in pairs}
    for chunk, plain in zip(chunks, done, strict=True):
        runs[chunk.environment, chunk.algorithm] += enumerate(plain, start=chunk.start)
    return [tuple(RunResult(*values) for _, values in sorted(runs[pair], key=lambda iv: iv[0]))
            for pair in pairs]


def _run_chunk(chunk: _Chunk) -> tuple[tuple[Any, ...], ...]:
    """One task on a worker: the chunk's runs, each as ``RunResult``'s field values with its
    breakdown as a dict (a ``MappingProxyType`` does not pickle)."""
    settings = chunk.settings
    problem = paper_problem(PAPER_ENVIRONMENTS[chunk.environment](), settings)
    # a copy: spawning advances a SeedSequence, which threads (Dask's) would share
    rngs = spawn_generators(copy.deepcopy(chunk.seed), settings.runs)[chunk.start:chunk.stop]
    results = minimize_batch(problem, algorithm(chunk.algorithm, settings.mfo_variant),
                             _budget(settings), rngs=rngs)
    return tuple(tuple(dict(v) if isinstance(v, Mapping) else v
                       for v in (getattr(r, f.name) for f in fields(r))) for r in results)


def _budget(settings: Table1Settings) -> Budget:
    return Budget(settings.iterations, settings.agents)


def _shifted(progress: ProgressFn | None, offset: int, total: int,
             stage: str) -> ProgressFn | None:
    """Map one batch's progress onto the whole experiment's."""
    if progress is None:
        return None

    def forward(event: ProgressEvent) -> bool:
        return report(progress, ProgressEvent(stage, offset + event.done, total, event.best_cost))

    return forward


def _summarize(problem: PathProblem, env: str, alg: Optimizer,
               results: tuple[RunResult, ...]) -> AlgorithmStats:
    costs = np.array([r.cost for r in results])
    best = results[int(np.argmin(costs))]
    curves = np.stack([r.history for r in results]).mean(axis=0)
    at = np.unique(np.linspace(0, curves.size - 1, CURVE_POINTS).round().astype(np.intp))
    return AlgorithmStats(
        environment=env, algorithm=alg, costs=costs,
        feasible_rate=float(np.mean([r.feasible for r in results])),
        seconds_per_run=float(np.mean([r.elapsed_s for r in results])),
        best_path=problem.waypoints(best.x), breakdown=dict(best.breakdown),
        mean_curve=curves[at], curve_iterations=at + 1)
