"""The paper's experiments for the CLI and library users: Table 1 (GSA, CGSA and MFO on the
paper's two maps), its settings from option names, its work estimate, and its run
(``run_table1`` through ``open_executor``)."""

from __future__ import annotations

from collections.abc import Sequence

from gcs_planner.executors import open_executor
from gcs_planner.planning.budget import bench_estimate, check_budget
from gcs_planner.planning.experiment import (
    PAPER_TABLE1,
    AlgorithmStats,
    Table1Settings,
    run_table1,
)
from gcs_planner.planning.options import (
    DEFAULT_MFO_VARIANT,
    Check,
    MfoVariant,
    Optimizer,
    Units,
    parse_option,
)

__all__ = ["table1_settings", "table1_warning", "table1_steps", "run_table1", "PAPER_TABLE1",
           "AlgorithmStats", "Table1Settings", "open_executor"]

BUDGET_FIELDS = "--runs x --iterations x --agents x --planes"


def table1_settings(*, runs: int, iterations: int, agents: int, planes: int, check: str,
                    units: str, seed: int, algorithms: Sequence[str],
                    mfo_variant: str = DEFAULT_MFO_VARIANT) -> Table1Settings:
    """The settings of a Table 1 run, options spelt as the CLI does (``segments``, ``deg``,
    algorithm names in any case, ``paper``/``reference`` for MFO)."""
    return Table1Settings(runs=runs, iterations=iterations, agents=agents, planes=planes,
                          check=parse_option(Check, check), units=parse_option(Units, units),
                          seed=seed,
                          algorithms=tuple(parse_option(Optimizer, a.lower())
                                           for a in algorithms),
                          mfo_variant=parse_option(MfoVariant, mfo_variant))


def table1_warning(settings: Table1Settings) -> str | None:
    """The warning for a run long enough to say so (InputError for one far too long)."""
    cost = bench_estimate(settings.runs, len(settings.algorithms), settings.iterations,
                          settings.agents, settings.planes)
    return check_budget(cost, fields=BUDGET_FIELDS)


def table1_steps(settings: Table1Settings) -> int:
    """The progress events' total: iterations of every environment and algorithm."""
    return len(settings.environments) * len(settings.algorithms) * settings.iterations
