"""What a plan or a benchmark will cost, said before it starts.

The optimizers' work is one path evaluation per agent, iteration and waypoint plane (GSA's
pair forces add agents squared, small beside the cost at the sizes allowed), so time is
``units * seconds per unit``. The rates were measured on the project's 2-core machine
(``bench/optimizer_speed.py``, ``gcs-planner bench table1``) and rounded up: an estimate is
meant to warn before a typo plans for hours, not to be a promise.
"""

from __future__ import annotations

from dataclasses import dataclass

from gcs_planner.errors import InputError

__all__ = ["WorkEstimate", "plan_estimate", "bench_estimate", "check_budget", "SOFT_S",
           "HARD_S", "duration_text"]

PLAN_S_PER_UNIT = 2.0e-6  # DEM routes: cost + column lookups, measured 1.0-1.9 us
PLAN_FIXED_S = 1.0  # corridor, polishing, exact terrain check
BENCH_S_PER_UNIT = 0.25e-6  # paper maps, batched runs: measured 0.15 (n = 11) to 0.37 us (n = 2000)
SOFT_S = 120.0  # beyond this, say how long before starting
HARD_S = 2 * 3600.0  # beyond this, refuse: nobody waits that long at a ground station


@dataclass(frozen=True, slots=True)
class WorkEstimate:
    """Seconds a computation should take on a machine like ours, and what it is."""

    seconds: float
    what: str

    def text(self) -> str:
        return f"{self.what} should take about {duration_text(self.seconds)} on 2 cores"


def duration_text(seconds: float) -> str:
    """``"45 s"``, ``"12 min"``, ``"3 h 20 min"``."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    minutes = round(seconds / 60)
    if minutes < 90:
        return f"{minutes} min"
    return f"{minutes // 60} h {minutes % 60:02d} min"


def plan_estimate(agents: int, iterations: int, planes: int) -> WorkEstimate:
    """One route on a DEM: ``agents`` x ``iterations`` x ``planes`` path evaluations."""
    units = agents * iterations * planes
    return WorkEstimate(PLAN_FIXED_S + units * PLAN_S_PER_UNIT,
                        f"planning ({agents} agents x {iterations} iterations x {planes} "
                        "planes)")


def bench_estimate(runs: int, algorithms: int, iterations: int, agents: int, planes: int
                   ) -> WorkEstimate:
    """Table 1: every algorithm ``runs`` times on both paper maps."""
    units = 2 * runs * algorithms * iterations * agents * planes
    return WorkEstimate(units * BENCH_S_PER_UNIT,
                        f"the benchmark (2 maps x {algorithms} algorithms x {runs} runs x "
                        f"{iterations} iterations x {agents} agents x {planes} planes)")


def check_budget(estimate: WorkEstimate, *, fields: str, path: str | None = None
                 ) -> str | None:
    """Refuse (InputError naming ``fields``) beyond ``HARD_S``; a warning beyond ``SOFT_S``."""
    if estimate.seconds > HARD_S:
        raise InputError(f"{estimate.text()}, more than the {duration_text(HARD_S)} allowed: "
                         "use fewer agents, iterations or planes", path=path, field=fields)
    if estimate.seconds > SOFT_S:
        return f"{estimate.text()} (Ctrl-C stops it)"
    return None
