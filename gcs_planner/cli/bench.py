"""``gcs-planner bench table1``: reproduce the paper's Table 1 and print it beside the paper's."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from gcs_planner.app.choices import (
    CHECKS,
    MAX_AGENTS,
    MAX_PLANES,
    MFO_VARIANTS,
    OPTIMIZERS,
    PAPER_ORDER,
    UNITS,
)
from gcs_planner.cli.args import add_executor_options, int_at_least
from gcs_planner.cli.ui import Ui

if TYPE_CHECKING:  # the experiment (and its optimizers) is imported when the command runs
    from rich.table import Table

    from gcs_planner.app.experiments import AlgorithmStats, Table1Settings

__all__ = ["register", "table1_tables"]



def register(subparsers: argparse._SubParsersAction) -> None:
    bench = subparsers.add_parser("bench", help="reproduce the paper's experiments")
    commands = bench.add_subparsers(dest="bench_command", metavar="BENCH", required=True)
    table1 = commands.add_parser(
        "table1", help="GSA, CGSA and MFO on the paper's two maps (its Table 1)",
        description="Run every algorithm --runs times on both paper environments and print "
                    "mean and std beside the paper's figures.")
    table1.add_argument("--runs", type=int_at_least(1), default=30)
    table1.add_argument("--iterations", type=int_at_least(1), default=3000)
    table1.add_argument("--agents", type=int_at_least(2, MAX_AGENTS), default=50)
    table1.add_argument("--planes", type=int_at_least(3, MAX_PLANES), default=11,
                        help="n, waypoint planes including start and goal (default 11)")
    table1.add_argument("--check", choices=CHECKS, default="waypoints",
                        help="h_min at waypoints only (the paper) or along every segment")
    table1.add_argument("--units", choices=UNITS, default="deg",
                        help="unit of the turn and climb penalties (default deg)")
    table1.add_argument("--seed", type=int_at_least(0), default=0)
    table1.add_argument("--algorithms", type=_algorithm_list, default=PAPER_ORDER,
                        help="comma-separated subset of " + ",".join(PAPER_ORDER))
    table1.add_argument("--mfo-variant", choices=MFO_VARIANTS, default=MFO_VARIANTS[0],
                        help="MFO as the paper ran it (mealpy's OriginalMFO, default) or "
                             "Mirjalili's reference code (docs/benchmarks.md, MFO variants)")
    table1.add_argument("--json", type=Path, metavar="FILE", help="also write the results here")
    add_executor_options(table1)
    table1.set_defaults(func=run_table1_command)


def _algorithm_list(text: str) -> tuple[str, ...]:
    """``MFO,CGSA`` (any case) to the optimizers' names."""
    names = tuple(name.strip().lower() for name in text.split(",") if name.strip())
    unknown = [n.upper() for n in names if n not in OPTIMIZERS]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"unknown algorithm {unknown[0] if unknown else text!r}; "
            f"choose from {','.join(PAPER_ORDER)}")
    return names


def run_table1_command(args: argparse.Namespace, ui: Ui) -> int:
    from gcs_planner.app import experiments
    from gcs_planner.app.outputs import check_outputs
    from gcs_planner.app.serialize import table1_json, write_json

    settings = experiments.table1_settings(
        runs=args.runs, iterations=args.iterations, agents=args.agents, planes=args.planes,
        check=args.check, units=args.units, seed=args.seed, algorithms=args.algorithms,
        mfo_variant=args.mfo_variant)
    check_outputs({"--json": args.json})  # before the runs, not after them
    warning = experiments.table1_warning(settings)
    if warning:
        ui.warn(warning)
    with experiments.open_executor(args.workers, args.scheduler) as executor, \
            ui.progress("Table 1", experiments.table1_steps(settings)) as progress:
        stats = experiments.run_table1(settings, progress=progress, executor=executor)
    for table in table1_tables(stats, settings):
        ui.out.print(table)
    if args.json is not None:
        write_json(args.json, table1_json(stats, settings))
        ui.err.print(f"wrote {args.json}")
    return 0


def table1_tables(stats: list[AlgorithmStats], settings: Table1Settings) -> tuple[Table, Table]:
    """The paper's layout (mean, std per algorithm, ours beside the paper's) and the details
    (best, worst, the share of runs that end feasible, time)."""
    from rich.table import Table

    from gcs_planner.app.experiments import PAPER_TABLE1

    caption = (f"{settings.runs} runs, N = {settings.agents}, T = {settings.iterations}, "
               f"n = {settings.planes}, checks: {settings.check}, penalties in {settings.units}"
               + (f", MFO: {settings.mfo_variant}" if "mfo" in settings.algorithms
                  else ""))
    main = Table(title="Table 1: final cost over runs", caption=caption)
    main.add_column("Environment")
    main.add_column("")
    for alg in settings.algorithms:
        main.add_column(f"{alg.name} mean", justify="right")
        main.add_column(f"{alg.name} std", justify="right")
    by_key = {(s.environment, s.algorithm): s for s in stats}
    for env in settings.environments:
        ours = [f"{v:.2f}" for a in settings.algorithms
                for v in (by_key[env, a].mean, by_key[env, a].std)]
        paper = [f"{v:.2f}" for a in settings.algorithms for v in PAPER_TABLE1[env][a]]
        main.add_row(env, "ours", *ours)
        main.add_row("", "[dim]paper[/]", *(f"[dim]{p}[/]" for p in paper), end_section=True)
    details = Table(title="Details")
    for column in ("Environment", "Algorithm", "best", "worst", "feasible", "s / run"):
        details.add_column(column, justify="left" if column[0].isupper() else "right")
    for s in stats:
        details.add_row(s.environment, s.algorithm.name, f"{s.costs.min():.2f}",
                        f"{s.costs.max():.2f}", f"{s.feasible_rate:.0%}",
                        f"{s.seconds_per_run:.3f}")
    return main, details
