"""What ``plan``, ``fly`` and ``demo`` check before the planner runs: every output it will
write (so a bad one fails in a second, with nothing written, not after minutes of planning),
the request's warnings, and where a single plan runs (``--scheduler``)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from gcs_planner.fileio import check_outputs
from gcs_planner.mission.files import READ_SUFFIXES
from gcs_planner.request import MissionRequest

if TYPE_CHECKING:
    from gcs_planner.service import PlannerService, PlanResult

__all__ = ["FORMAT_SUFFIXES", "CLI_OPTIONS", "check_plan_outputs", "clearance_warnings",
           "plan_single", "demo_options", "zero_clearance_warning"]

# The suffixes each output kind is written with (``save_mission`` picks the format by them).
FORMAT_SUFFIXES: dict[str, tuple[str, ...]] = {
    "waypoints": tuple(s for s in READ_SUFFIXES if s != ".plan"),
    "plan": (".plan",), "geojson": (".geojson",)}
CLI_OPTIONS = {"waypoints": "--out", "plan": "--plan-json", "geojson": "--geojson"}


def demo_options() -> dict[str, str]:
    """How errors name ``demo --out-dir``'s three files."""
    return {kind: f"--out-dir ({kind})" for kind in FORMAT_SUFFIXES}


def check_plan_outputs(request: MissionRequest, outputs: Mapping[str, Path | None] | None,
                       *, options: Mapping[str, str] | None = None) -> None:
    """Refuse (InputError naming the option) the files ``PlannerService.export`` would write
    for ``request``: the CLI's ``outputs`` (by kind; ``options`` names their flags), else the
    request's ``[output]``, else the defaults in ``out/`` beside the request."""
    from gcs_planner.service import chosen_outputs, default_out_folder

    names = CLI_OPTIONS if options is None else options
    source, chosen = chosen_outputs(request, outputs)
    option = {"given": lambda kind: names.get(kind, kind),
              "request": lambda kind: f"output.{kind}",
              "default": lambda kind: f"default {kind} output"}[source]
    named = {option(kind): (kind, path) for kind, path in chosen.items()}
    check_outputs({option: path for option, (_, path) in named.items()},
                  suffixes={option: FORMAT_SUFFIXES[kind] for option, (kind, _) in named.items()
                            if kind in FORMAT_SUFFIXES},
                  creates=default_out_folder(request))


def clearance_warnings(request: MissionRequest) -> list[str]:
    """A clearance of 0 m is allowed, but the plan may then touch the ground."""
    where = "" if request.source is None else f" in {request.source}"
    return zero_clearance_warning(request.clearance_m,
                                  f"[constraints] clearance_m{where} or --clearance")


def zero_clearance_warning(clearance_m: float, option: str) -> list[str]:
    """The warning for a required clearance of 0 m set by ``option`` (none above 0)."""
    if clearance_m > 0:
        return []
    return [f"clearance 0 m ({option}): the path may touch the ground; nothing is kept "
            "between it and the DEM, whose own error, the vehicle's altitude error and gusts "
            "all come on top"]


def plan_single(service: PlannerService, request: MissionRequest,
                scheduler: str | None = None) -> PlanResult:
    """``service.plan(request)``, or with ``scheduler`` the same plan on that Dask cluster
    (seeded, so the same result); InputError when no scheduler answers there."""
    if scheduler is None:
        return service.plan(request)
    from gcs_planner.batch import plan_requests
    from gcs_planner.executors import open_executor

    with open_executor(None, scheduler) as executor:
        return plan_requests([request], executor, progress=service.progress)[0]
