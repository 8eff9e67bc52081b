"""The one application layer: what the CLI and library users call to plan, fly, look at
files, talk to vehicles, serve terrain, simulate, and render results as JSON.

Modules by job: ``plan`` (request -> result, export, batches), ``fleet``, ``fly``,
``files``, ``vehicle``, ``params``, ``terrain``, ``simulate``, ``experiments``,
``serialize`` (every ``--json`` schema), ``choices`` (option names, importing nothing).
The names below load their module on first use, so ``import gcs_planner.app`` (and the
CLI's start-up) stays free of numpy, the planner and pymavlink.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from gcs_planner.app.fleet import FleetPlan, FleetService
    from gcs_planner.app.live_map import fly_page
    from gcs_planner.app.map import page_html
    from gcs_planner.app.plan import PlannerService, plan_requests
    from gcs_planner.app.result import PlanResult
    from gcs_planner.app.simulate import simulated_vehicle
    from gcs_planner.app.track_map import track_page
    from gcs_planner.app.vehicle import Connection
    from gcs_planner.fleet.request import FleetRequest, load_any
    from gcs_planner.link import Timeouts, UploadReport, Vehicle, VehicleLink
    from gcs_planner.link.backup import BackupFile, backup_folder, list_backups
    from gcs_planner.link.gate import GateOptions
    from gcs_planner.link.param_ops import LoadReport
    from gcs_planner.link.params import ParamValue
    from gcs_planner.link.sim import SimConfig
    from gcs_planner.link.terrain_server import TerrainStats
    from gcs_planner.mission.model import Firmware, Mission
    from gcs_planner.preflight import Action, Preflight, PreflightLimits, VehicleState, Verdict
    from gcs_planner.request import MissionRequest, load_request

# name -> the module that defines it
_HOMES = {
    "PlannerService": "gcs_planner.app.plan", "plan_requests": "gcs_planner.app.plan",
    "PlanResult": "gcs_planner.app.result",
    "FleetService": "gcs_planner.app.fleet", "FleetPlan": "gcs_planner.app.fleet",
    "simulated_vehicle": "gcs_planner.app.simulate",
    "Connection": "gcs_planner.app.vehicle",
    "MissionRequest": "gcs_planner.request", "load_request": "gcs_planner.request",
    "FleetRequest": "gcs_planner.fleet.request", "load_any": "gcs_planner.fleet.request",
    "Firmware": "gcs_planner.mission.model", "Mission": "gcs_planner.mission.model",
    "Action": "gcs_planner.preflight", "Preflight": "gcs_planner.preflight",
    "PreflightLimits": "gcs_planner.preflight", "VehicleState": "gcs_planner.preflight",
    "Verdict": "gcs_planner.preflight",
    "GateOptions": "gcs_planner.link.gate", "SimConfig": "gcs_planner.link.sim",
    "Timeouts": "gcs_planner.link", "UploadReport": "gcs_planner.link",
    "Vehicle": "gcs_planner.link", "VehicleLink": "gcs_planner.link",
    "LoadReport": "gcs_planner.link.param_ops", "ParamValue": "gcs_planner.link.params",
    "TerrainStats": "gcs_planner.link.terrain_server",
    "BackupFile": "gcs_planner.link.backup", "backup_folder": "gcs_planner.link.backup",
    "list_backups": "gcs_planner.link.backup",
    # the map pages as strings, for notebooks (IPython.display.HTML)
    "page_html": "gcs_planner.app.map", "track_page": "gcs_planner.app.track_map",
    "fly_page": "gcs_planner.app.live_map",
}

__all__ = ["Action", "BackupFile", "Connection", "Firmware", "FleetPlan", "FleetRequest",
           "FleetService", "GateOptions", "LoadReport", "Mission", "MissionRequest",
           "ParamValue", "PlanResult", "PlannerService", "Preflight", "PreflightLimits",
           "SimConfig", "TerrainStats", "Timeouts", "UploadReport", "Vehicle", "VehicleLink",
           "VehicleState", "Verdict", "backup_folder", "fly_page", "list_backups", "load_any",
           "load_request", "page_html", "plan_requests", "simulated_vehicle", "track_page"]


def __getattr__(name: str) -> Any:
    """Load the module of ``name`` when it is first asked for."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'gcs_planner.app' has no attribute {name!r}")
    return getattr(importlib.import_module(home), name)
