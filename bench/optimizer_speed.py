"""Seconds per optimizer run, single and batched, and the share of time spent in the cost.

Usage: python bench/optimizer_speed.py [--iterations 3000] [--repeats 3] [--batch 10]
       [--planes 11 21 41] [--agents 50 100] [--algorithms MFO GSA CGSA]

Each figure is the median over ``--repeats`` measurements on the complex paper map, after a
warm-up run: the compiled kernels load once per process (or compile on the very first use
after installing), and the script prints that one-time cost first.
"""

from __future__ import annotations

import argparse
import statistics
import time

from rich.console import Console
from rich.table import Table

from gcs_planner.planning.algorithms import ALGORITHMS
from gcs_planner.planning.engine import minimize, minimize_batch, spawn_generators
from gcs_planner.planning.experiment import Table1Settings, paper_problem
from gcs_planner.planning.options import PAPER_ORDER, Optimizer
from gcs_planner.planning.result import Budget
from gcs_planner.terrain.synthetic import complex_environment


class TimedProblem:
    """Wraps a problem and adds up the seconds spent in its cost."""

    def __init__(self, problem) -> None:
        self.problem = problem
        self.lower, self.upper = problem.lower, problem.upper
        self.seconds = 0.0

    def cost(self, X):
        started = time.perf_counter()
        out = self.problem.cost(X)
        self.seconds += time.perf_counter() - started
        return out


def measure(problem, algorithm: Optimizer, budget: Budget, batch: int,
            seed: int) -> tuple[float, float]:
    """(seconds per run, share of time in the cost) of one single or batched call."""
    timed = TimedProblem(problem)
    rngs = spawn_generators(seed, batch)
    started = time.perf_counter()
    if batch == 1:
        minimize(timed, ALGORITHMS[algorithm](), budget, rng=rngs[0])
    else:
        minimize_batch(timed, ALGORITHMS[algorithm](), budget, rngs=rngs)
    elapsed = time.perf_counter() - started
    return elapsed / batch, timed.seconds / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--batch", type=int, default=10)
    parser.add_argument("--planes", type=int, nargs="+", default=[11, 21, 41])
    parser.add_argument("--agents", type=int, nargs="+", default=[50, 100])
    parser.add_argument("--algorithms", nargs="+", type=lambda name: Optimizer[name.upper()],
                        default=list(PAPER_ORDER), metavar="{MFO,GSA,CGSA}")
    args = parser.parse_args()
    env = complex_environment()
    console = Console()
    started = time.perf_counter()
    warm_up = paper_problem(env, Table1Settings(planes=args.planes[0]))
    for algorithm in args.algorithms:
        measure(warm_up, algorithm, Budget(5, 4), 1, 0)
        measure(warm_up, algorithm, Budget(5, 4), 2, 0)
    console.print(f"one-time kernel load (compile on first use): "
                  f"{time.perf_counter() - started:.2f} s")
    table = Table(title=f"Seconds per run, T = {args.iterations}, median of {args.repeats}")
    for column in ("algorithm", "n", "N", "single s", "cost share", f"batched ({args.batch}) s/run",
                   "cost share"):
        table.add_column(column, justify="right")
    for n in args.planes:
        problem = paper_problem(env, Table1Settings(planes=n))
        for agents in args.agents:
            budget = Budget(args.iterations, agents)
            for algorithm in args.algorithms:
                single = [measure(problem, algorithm, budget, 1, r) for r in range(args.repeats)]
                batched = [measure(problem, algorithm, budget, args.batch, r)
                           for r in range(args.repeats)]
                table.add_row(algorithm.name, str(n), str(agents),
                              *_cells(single), *_cells(batched))
    console.print(table)


def _cells(samples: list[tuple[float, float]]) -> tuple[str, str]:
    seconds = statistics.median(s for s, _ in samples)
    share = statistics.median(c for _, c in samples)
    return f"{seconds:.3f}", f"{share:.0%}"


if __name__ == "__main__":
    main()
