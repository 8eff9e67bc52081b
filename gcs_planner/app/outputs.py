"""Where a plan's files go, and the checks made on them before any planning: a bad output
fails in a second, with nothing written, not after minutes of planning."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Literal

from gcs_planner.errors import InputError
from gcs_planner.fileio import check_outputs
from gcs_planner.mission.fence_files import FENCE_WRITE_SUFFIXES
from gcs_planner.mission.files import READ_SUFFIXES
from gcs_planner.request import MissionRequest

__all__ = ["FORMAT_SUFFIXES", "OutputSource", "chosen_outputs", "output_files", "output_kinds",
           "default_out_folder", "check_plan_outputs", "clearance_warnings",
           "zero_clearance_warning", "check_outputs"]

# The suffixes each output kind is written with (``save_mission`` picks the format by them).
FORMAT_SUFFIXES: dict[str, tuple[str, ...]] = {
    "waypoints": tuple(s for s in READ_SUFFIXES if s != ".plan"),
    "plan": (".plan",), "geojson": (".geojson",), "fence": FENCE_WRITE_SUFFIXES}

OutputSource = Literal["given", "request", "default"]


def output_files(request: MissionRequest, overrides: Mapping[str, Path | None] | None = None
                 ) -> list[Path]:
    """Files to write: the CLI's, else the request's ``[output]``, else all three in out/."""
    return list(chosen_outputs(request, overrides)[1].values())


def output_kinds(request: MissionRequest, overrides: Mapping[str, Path | None] | None = None
                 ) -> dict[str, Path]:
    """``output_files`` by kind (``waypoints``, ``plan``, ``geojson``; ``fence``: the zones
    alone, as a fence file)."""
    return chosen_outputs(request, overrides)[1]


def chosen_outputs(request: MissionRequest, overrides: Mapping[str, Path | None] | None = None
                   ) -> tuple[OutputSource, dict[str, Path]]:
    """Where the outputs come from and each kind's file (``waypoints``, ``plan``,
    ``geojson``): ``overrides`` (the CLI's), else the request's ``[output]``, else all three
    in ``out/`` beside the request."""
    chosen = {k: Path(v) for k, v in (overrides or {}).items() if v is not None}
    if chosen:
        return "given", chosen
    chosen = {k: Path(v) for k, v in dataclasses.asdict(request.outputs).items()
              if v is not None}
    if chosen:
        return "request", chosen
    base = default_out_folder(request)
    return "default", {kind: base / f"{request.name}.{kind}"
                       for kind in ("waypoints", "plan", "geojson")}


def default_out_folder(request: MissionRequest) -> Path:
    """``out/`` beside the request file: the one output folder created when missing."""
    return (request.source.parent if request.source else Path(".")) / "out"


def check_plan_outputs(request: MissionRequest, outputs: Mapping[str, Path | None] | None,
                       *, options: Mapping[str, str]) -> None:
    """Refuse (InputError naming the option) the files ``PlannerService.export`` would write
    for ``request``: the caller's ``outputs`` (by kind; ``options`` names how they were
    given), else the request's ``[output]``, else the defaults in ``out/`` beside it."""
    source, chosen = chosen_outputs(request, outputs)
    option = {"given": lambda kind: options.get(kind, kind),
              "request": lambda kind: f"output.{kind}",
              "default": lambda kind: f"default {kind} output"}[source]
    named = {option(kind): (kind, path) for kind, path in chosen.items()}
    if "fence" in chosen and not request.airspace.zones:
        raise InputError("the request has no zones to write as a fence", field=option("fence"))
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
