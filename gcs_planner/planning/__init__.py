"""Path planning: the paper's problem, its cost and the GSA, CGSA and MFO optimizers.

The public face, importable from here: ``plan_route`` (the one planning entry, for a DEM or
a paper map, returning its geometry; ``mission.legs.judge`` gives the verdict) with
``RouteRequest``, ``Endpoint``, ``MapPoint`` and ``RoutePlan``; the limits
(``Limits``) and the option enums; the optimizer interface (``minimize``,
``minimize_batch``, ``ALGORITHMS``, ``Budget``, ``RunResult``) and the paper's experiment
(``run_table1``). Names resolve on first use, so importing a submodule stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

_PUBLIC = {
    "planner": ("plan_route", "RoutePlan"),
    "route": ("RouteRequest", "Endpoint", "MapPoint", "route_problem"),
    "limits": ("Limits", "PAPER_LIMITS"),
    "options": ("Optimizer", "Seeding", "Check", "Units", "AltRef"),
    "algorithms": ("ALGORITHMS",),
    "engine": ("minimize", "minimize_batch", "spawn_generators"),
    "result": ("Budget", "RunResult"),
    "problem": ("PathProblem", "BoxProblem"),
    "experiment": ("Table1Settings", "run_table1", "paper_problem"),
}
_HOME = {name: module for module, names in _PUBLIC.items() for name in names}
__all__ = sorted(_HOME)


def __getattr__(name: str) -> Any:
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_HOME[name]}"), name)
