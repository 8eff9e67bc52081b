"""MFO ablation on the paper's two maps (docs/benchmarks.md, "MFO variants"): each detail
of ``planning.mfo.MfoConfig`` switched on from the reference, and off from the paper variant.

Usage: python bench/mfo_ablation.py [--runs 20] [--iterations 3000] [--seed 3]
       [--cells "name,name"]

Runs use bench table1's seeds for its MFO pairs, so the first 10 of ``--seed 3`` are the runs
of ``gcs-planner bench table1 --runs 10 --seed 3``. Prints one markdown row per cell: mean +-
std and feasible share per map (costs judged in degrees), the first 10 runs' means, s/run.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time

import numpy as np

from gcs_planner.planning.engine import minimize_batch, spawn_generators
from gcs_planner.planning.experiment import Table1Settings, paper_problem
from gcs_planner.planning.mfo import MFO_VARIANTS, Mfo, MfoConfig
from gcs_planner.planning.options import MfoVariant, Seeding
from gcs_planner.planning.planner import route_sampler
from gcs_planner.planning.result import Budget
from gcs_planner.terrain.synthetic import PAPER_ENVIRONMENTS

REF = MFO_VARIANTS[MfoVariant.REFERENCE]
PAP = MFO_VARIANTS[MfoVariant.PAPER]
R = dataclasses.replace


MEALPY = R(PAP, t_per="moth", bounds="clip", tail="best")  # mealpy 3.0.3 OriginalMFO as it is
CELLS = {
    "reference": (REF, {}),
    "ref + t per moth": (R(REF, t_per="moth"), {}),
    "ref + tail best": (R(REF, tail="best"), {}),
    "ref + own distance": (R(REF, tail_distance="own"), {}),
    "ref + greedy": (R(REF, greedy=True), {}),
    "ref + greedy + population flames": (R(REF, greedy=True, flames="population"), {}),
    "ref + reinit": (R(REF, bounds="reinit"), {}),
    "ref + corridor init": (REF, {"init": "corridor"}),
    "ref + rad penalties": (REF, {"units": "rad"}),
    "mealpy OriginalMFO (port)": (MEALPY, {}),
    "mealpy + reinit": (R(MEALPY, bounds="reinit"), {}),
    "paper": (PAP, {}),
    "paper - reinit (clip)": (R(PAP, bounds="clip"), {}),
    "paper - t per dimension (per moth)": (R(PAP, t_per="moth"), {}),
    "paper - greedy": (R(PAP, greedy=False), {}),
    "paper - population flames (archive)": (R(PAP, flames="archive"), {}),
    "paper - own distance (target)": (R(PAP, tail_distance="target"), {}),
    "paper + tail best (mealpy)": (R(PAP, tail="best"), {}),
    "paper + corridor init": (PAP, {"init": "corridor"}),
    "paper + rad penalties": (PAP, {"units": "rad"}),
}


def run_cell(config: MfoConfig, extra: dict, env: str, runs: int, iterations: int, seed: int):
    settings = Table1Settings(runs=runs, iterations=iterations, units=extra.get("units", "deg"))
    problem = paper_problem(PAPER_ENVIRONMENTS[env](), settings)
    kwargs = {}
    if extra.get("init") == "corridor":
        kwargs["sampler"], _ = route_sampler(problem, Seeding.TERRAIN)
    cls = Mfo
    # the seeds of bench table1's MFO pairs (pair 0 simple, pair 3 complex): its first runs
    rngs = spawn_generators(np.random.SeedSequence(seed).spawn(6)[3 * (env == "complex")], runs)
    started = time.perf_counter()
    results = minimize_batch(problem, cls(config), Budget(iterations, 50), rngs=rngs, **kwargs)
    elapsed = (time.perf_counter() - started) / runs
    # judged on the paper's cost (degrees) even when the search used radians
    deg = paper_problem(PAPER_ENVIRONMENTS[env](), Table1Settings())
    parts = [deg.evaluate(r.x).as_dict() for r in results]
    costs = np.array([q["F"] for q in parts])
    feas = float(np.mean([all(q[k] == 0.0 for k in ("F2", "F3", "F4")) for q in parts]))
    return costs, feas, elapsed


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--iterations", type=int, default=3000)
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--cells", default=",".join(CELLS))
    args = p.parse_args()
    out = {}
    for name in args.cells.split(","):
        config, extra = CELLS[name]
        row = {}
        for env in ("simple", "complex"):
            costs, feas, spr = run_cell(config, extra, env, args.runs, args.iterations,
                                        args.seed)
            row[env] = {"mean": costs.mean(), "std": costs.std(ddof=1), "feasible": feas,
                        "first10": [costs[:10].mean(), costs[:10].std(ddof=1)],
                        "median": float(np.median(costs)), "s": spr}
        out[name] = row
        s, c = row["simple"], row["complex"]
        print(f"| {name} | {s['mean']:.1f} ± {s['std']:.1f} | {s['feasible']:.0%} | "
              f"{c['mean']:.1f} ± {c['std']:.1f} | {c['feasible']:.0%} | "
              f"{s['first10'][0]:.1f} / {c['first10'][0]:.1f} | {s['s']:.2f} |", flush=True)
    json.dump(out, sys.stderr, default=float)


if __name__ == "__main__":
    main()
