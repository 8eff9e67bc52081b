"""The paper's experiment (Table 1): every algorithm, 30 seeded runs, on both environments."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gcs_planner.planning.algorithms import ALGORITHMS
from gcs_planner.planning.cost import CostConfig
from gcs_planner.planning.engine import minimize_batch, spawn_generators
from gcs_planner.planning.options import PAPER_ORDER, Check, Optimizer, Units, parse_option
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


@dataclass(frozen=True, slots=True)
class Table1Settings:
    """The paper's settings are the defaults (section 4.1)."""

    runs: int = 30
    iterations: int = 3000
    agents: int = 50
    planes: int = 11
    check: Check = Check.WAYPOINTS
    units: Units = Units.DEG
    seed: int = 0
    algorithms: tuple[Optimizer, ...] = PAPER_ORDER
    environments: tuple[str, ...] = ("simple", "complex")

    def __post_init__(self) -> None:
        if self.runs < 1:
            raise ValueError(f"runs must be >= 1, got {self.runs}")
        if self.planes < 3:
            raise ValueError(f"planes must be >= 3, got {self.planes}")
        object.__setattr__(self, "algorithms", tuple(
            parse_option(Optimizer, a, "algorithms") for a in self.algorithms))
        object.__setattr__(self, "check", parse_option(Check, self.check, "check"))
        object.__setattr__(self, "units", parse_option(Units, self.units, "units"))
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


def run_table1(settings: Table1Settings, *,
               progress: ProgressFn | None = None) -> list[AlgorithmStats]:
    """Run every (environment, algorithm) pair as one batch of ``settings.runs`` runs.

    Seeds: ``SeedSequence(seed)`` spawns one child per pair (in the order of
    ``environments`` x ``algorithms``), each of which spawns one child per run.
    """
    pairs = [(e, a) for e in settings.environments for a in settings.algorithms]
    seeds = np.random.SeedSequence(settings.seed).spawn(len(pairs))
    budget = Budget(settings.iterations, settings.agents)
    problems = {name: paper_problem(PAPER_ENVIRONMENTS[name](), settings)
                for name in settings.environments}
    stats = []
    for index, ((env, alg), seed) in enumerate(zip(pairs, seeds, strict=True)):
        rngs = spawn_generators(seed, settings.runs)
        offset = index * budget.iterations
        results = minimize_batch(problems[env], ALGORITHMS[alg](), budget, rngs=rngs,
                                 progress=_shifted(progress, offset, len(pairs) * budget.iterations,
                                                   f"{env} {alg.name}"))
        stats.append(_summarize(problems[env], env, alg, results))
    return stats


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
