"""Plan many mission requests through any executor, with the results of planning them here.

Each request carries its own seed (``planner.seed``), so a result does not depend on the
worker that planned it. Workers return results without their terrain (a DEM is megabytes);
this process attaches it again, each DEM loaded once (``attached_terrain``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from concurrent.futures import Executor
from functools import lru_cache
from pathlib import Path

from gcs_planner.executors import InlineExecutor, run_ordered
from gcs_planner.progress import ProgressFn
from gcs_planner.request import MissionRequest
from gcs_planner.service import PlannerService, PlanResult, load_terrain
from gcs_planner.terrain.dem import Terrain

__all__ = ["plan_requests", "plan_detached", "attached_terrain"]


def plan_requests(requests: Sequence[MissionRequest], executor: Executor | None = None, *,
                  progress: ProgressFn | None = None) -> list[PlanResult]:
    """``PlannerService().plan(request)`` for each request, through ``executor``.

    Parameters
    ----------
    requests : the requests, each seeded by its ``planner.seed``.
    executor : where they are planned (``executors.open_executor``); None: here, one after
        the other (an ``InlineExecutor``).
    progress : ``ProgressEvent("routes", done, total)`` as plans finish.

    Returns
    -------
    The results in the order of ``requests``, equal to planning each here (paths, costs,
    legs, missions), with their terrain attached; results on one DEM share its ``Terrain``.

    Raises
    ------
    The first error a request raises (``InputError`` for a refused one), after cancelling
    the plans not started.
    """
    results = run_ordered(InlineExecutor() if executor is None else executor, plan_detached,
                          requests, progress=progress, stage="routes")
    return [dataclasses.replace(result, terrain=attached_terrain(request))
            for request, result in zip(requests, results, strict=True)]


def plan_detached(request: MissionRequest) -> PlanResult:
    """``PlannerService().plan(request)`` without its terrain: what a worker sends back."""
    return dataclasses.replace(PlannerService().plan(request), terrain=None)


def attached_terrain(request: MissionRequest) -> Terrain:
    """The request's terrain (``service.load_terrain``), loaded once per process for each
    DEM file or folder (as long as its modification time stays), paper map or the default."""
    dem = None if request.dem is None else request.dem.resolve()
    return _terrain(request.paper, dem, _modified_ns(dem))


@lru_cache(maxsize=4)
def _terrain(paper: str | None, dem: Path | None, modified_ns: int | None) -> Terrain:
    return load_terrain(MissionRequest(name="terrain", dem=dem, paper=paper))[0]


def _modified_ns(dem: Path | None) -> int | None:
    if dem is None:
        return None
    try:
        return dem.stat().st_mtime_ns
    except OSError:  # gone since it was planned on: load_terrain says so
        return None
