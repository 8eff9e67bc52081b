"""Every ``--json`` document and JSON report, built in this one module (one function per
schema, each docstring listing its keys), and the text they are written as.

Imports of the library are made inside the functions that need them, so the CLI can load
this module at start-up. Values stay as the domain objects hold them; ``to_text`` turns NaN
and infinities (no ground data, an unbounded value) into null.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.planning.limits import LIMIT_UNITS, RequestKey

if TYPE_CHECKING:
    from gcs_planner.airspace.distance import ZoneDistance
    from gcs_planner.airspace.model import Zone
    from gcs_planner.app.fence import FenceArmed, ListFile
    from gcs_planner.app.files import CheckResult, Converted, MissionView
    from gcs_planner.app.fleet import FleetPlan
    from gcs_planner.app.result import PlanResult
    from gcs_planner.app.vehicle import Downloaded, Uploaded
    from gcs_planner.fleet.schedule import PairReport
    from gcs_planner.link.backup import BackupFile
    from gcs_planner.link.fence_ops import ListReport
    from gcs_planner.link.operator import Switched
    from gcs_planner.link.param_ops import LoadReport, SetReport
    from gcs_planner.link.params import ParamValue
    from gcs_planner.link.terrain_server import TerrainStats
    from gcs_planner.mission.fence import RallyPoint
    from gcs_planner.mission.model import Firmware
    from gcs_planner.planning.experiment import AlgorithmStats, Table1Settings
    from gcs_planner.planning.limits import LimitSource
    from gcs_planner.preflight import Preflight
    from gcs_planner.request import MissionRequest
    from gcs_planner.terrain.dem import Dem, Terrain

__all__ = ["to_text", "write_json", "finite", "plan_json", "limits_json", "fleet_json",
           "schedule_json", "pair_json", "show_json", "check_json",
           "convert_json", "dem_json", "height_json",
           "served_json", "upload_json", "download_json", "clear_json", "status_json",
           "command_json", "param_json", "param_entry", "param_set_json", "param_show_json",
           "param_save_json", "param_load_json", "backups_json", "table1_json",
           "fence_zones_json", "rally_points_json", "list_upload_json", "list_download_json",
           "list_clear_json", "fence_armed_json"]

JsonObject = dict[str, Any]


def to_text(data: Any, *, indent: int | None = None) -> str:
    """``data`` as JSON text, NaN and infinities as null (JSON has no such numbers)."""
    return json.dumps(finite(data), indent=indent, allow_nan=False)


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as indented JSON via a temporary file and rename, so a crash never
    leaves half a file (a non-finite number is refused: ValueError)."""
    from gcs_planner.fileio import write_text_atomic

    write_text_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def finite(data: Any) -> Any:
    """``data`` with every non-finite float replaced by None, lists for tuples."""
    if isinstance(data, float):
        return data if math.isfinite(data) else None
    if isinstance(data, dict):
        return {key: finite(value) for key, value in data.items()}
    if isinstance(data, list | tuple):
        return [finite(value) for value in data]
    return data


def _num(value: float) -> float | None:
    return None if math.isnan(value) else value


# --- plan, fly, demo -------------------------------------------------------------------

def plan_json(result: PlanResult, preflight: Preflight | None = None) -> JsonObject:
    """A plan for scripts: ``request``, ``terrain``, ``feasible``, ``reason``, ``length_m``,
    ``min_clearance_m``, ``required_clearance_m``, ``clearance_m``, ``vertical_error_m``,
    ``cost`` (F1..F4, F), ``planning_s``, ``mission_items``, ``path`` ([lat, lon, alt AMSL]
    per node), ``legs`` (``LegReport.to_json``: the legs as written, judged), ``files``,
    ``warnings``; ``upload`` (``count``, ``home_row``, ``verified``, ``firmware``,
    ``retries``, ``backup_s``, ``upload_s``, ``verify_s``, ``backup``) and ``flight``
    (``reached``, ``positions``, ``landed``, ``min_agl_m``) or null; with ``preflight``, the
    checks judged before the flight. ``airframe`` (``"copter"``, ``"plane"``: the request's
    ``mission.vehicle``), ``takeoff_heading_deg`` (a plane's climb-out, degrees from
    north; null for a copter), ``plane`` (``plane_json``; null for a copter), ``zones``
    (``zones_json``) and ``limits`` (``limits_json``: each limit planned and judged with,
    its value, unit and source)."""
    out: JsonObject = {
        "request": result.request.name, "terrain": result.terrain_name,
        "feasible": result.feasible, "reason": result.reason,
        "length_m": result.length_m, "min_clearance_m": result.min_clearance_m,
        "required_clearance_m": result.required_clearance_m,
        "clearance_m": result.request.clearance_m,
        "vertical_error_m": result.request.vertical_error_m, "cost": dict(result.cost),
        "planning_s": result.timing_s["plan"], "mission_items": len(result.mission.items),
        "path": result.path.tolist(), "legs": result.judged.legs_json(),
        "files": [str(p) for p in result.files], "warnings": list(result.warnings),
        "upload": None, "flight": None,
        "airframe": result.request.airframe.value, "limits": limits_json(result.request),
        "takeoff_heading_deg": result.mission.takeoff_heading_deg,
        "plane": plane_json(result),
        "zones": zones_json(result.zones),
    }
    if result.upload is not None:
        up = result.upload
        out["upload"] = {"count": up.mission_items, "home_row": up.home_row,
                         "verified": up.verified, "firmware": up.firmware.name,
                         "retries": up.retries, "backup_s": up.backup_s,
                         "upload_s": up.upload_s, "verify_s": up.verify_s,
                         "backup": None if result.backup is None else str(result.backup)}
    if result.flight is not None:
        out["flight"] = {"reached": list(result.flight.reached),
                         "positions": len(result.flight.positions),
                         "landed": result.flight.landed,
                         "min_agl_m": result.flight.min_agl_m}
    if preflight is not None:
        out["preflight"] = preflight.to_json()
    return out


def zones_json(zones: Sequence[ZoneDistance]) -> list[JsonObject]:
    """Every flown leg's distance to every zone (a plan's request's, a checked file's), in
    leg order: ``leg`` (a leg report's ``leg``), ``zone``, ``keep`` (``out``/``in``),
    ``horizontal_m`` (to the edge; negative inside a keep-out zone or outside the keep-in
    one), ``at_lat``/``at_lon`` (where on the leg), ``vertical_clear`` (over its ceiling or
    under its floor), ``margin_m``, ``ok``; [] without zones."""
    return [{"leg": d.leg, "zone": d.zone, "keep": d.keep.value,
             "horizontal_m": d.horizontal_m, "at_lat": d.lat, "at_lon": d.lon,
             "vertical_clear": d.vertical_clear, "margin_m": d.margin_m, "ok": d.ok}
            for d in zones]


def plane_json(result: PlanResult) -> JsonObject | None:
    """How a plane's flown path was proven (null for a copter): ``airspeed_m_s``,
    ``ground_speed_m_s`` (true airspeed at 3000 m), ``climb_deg``, ``min_turn_radius_m``,
    ``loiter_radius_m``, ``lag_s`` (climb lag), ``sway_m`` ([turn deg, metres] rows)."""
    from gcs_planner.vehicles.airframes import Airframe
    from gcs_planner.vehicles.flight_limits import SWAY_TABLE, plane_limits
    from gcs_planner.vehicles.lookup import profile_for

    if result.request.airframe is not Airframe.PLANE:
        return None
    options = result.request.mission
    flight = plane_limits(profile_for(options.firmware, options.vehicle_type)).flight
    return {"airspeed_m_s": flight.airspeed_m_s, "ground_speed_m_s": flight.ground_speed_m_s,
            "climb_deg": flight.climb_deg, "min_turn_radius_m": flight.min_turn_radius_m,
            "loiter_radius_m": flight.loiter_radius_m, "lag_s": flight.lag_s,
            "sway_m": [list(row) for row in SWAY_TABLE]}


def limits_json(request: MissionRequest) -> list[JsonObject]:
    """Each limit a request is planned and judged with (``speed_m_s``, then the ``Limits``
    that are set): ``limit``, ``value``, ``unit`` and ``source``, which is ``{"kind":
    "request", "key": ...}`` (the request key, given or its default) or ``{"kind":
    "parameters", "airframe": ..., "params": [{"name", "value", "unit"}], "text": ...}``
    (derived from the airframe's parameter defaults)."""
    limits = request.limits
    rows = [_limit_row("speed_m_s", request.mission.cruise_speed_m_s, "m/s",
                       request.speed_source)]
    for name, unit in LIMIT_UNITS.items():
        value = getattr(limits, name)
        if value is not None:
            rows.append(_limit_row(name, value, unit, limits.source(name)))
    return rows


def _limit_row(name: str, value: float, unit: str, source: LimitSource) -> JsonObject:
    if isinstance(source, RequestKey):
        where: JsonObject = {"kind": "request", "key": source.key}
    else:
        where = {"kind": "parameters", "airframe": source.airframe,
                 "params": [{"name": p.name, "value": p.value, "unit": p.unit}
                            for p in source.params], "text": source.text}
    return {"limit": name, "value": value, "unit": unit, "source": where}


def pair_json(pair: PairReport) -> JsonObject:
    """A scheduled pair's exact minima: ``a``, ``b``, ``horizontal_m`` at ``horizontal_s``
    and ``horizontal_at`` [lat, lon, alt], ``vertical_m`` then, and the least height
    difference while horizontally too close (``vertical_within_m`` at
    ``vertical_within_s``, null if never)."""
    return {"a": pair.a, "b": pair.b, "horizontal_m": pair.horizontal_m,
            "horizontal_s": pair.horizontal_s, "horizontal_at": list(pair.horizontal_at),
            "vertical_m": pair.vertical_m, "vertical_within_m": pair.vertical_within_m,
            "vertical_within_s": pair.vertical_within_s}


def schedule_json(plan: FleetPlan) -> JsonObject:
    """The separation report (``out/<fleet>-separation.json``): ``fleet``, ``feasible``,
    ``reason``, the minima (``separation_m``, ``vertical_separation_m``, ``time_margin_s``,
    ``max_delay_s``), ``strategy``, ``vehicles`` (``name``, ``delay_s``, ``duration_s``),
    ``pairs`` (``pair_json`` plus ``separated``), ``observed`` (each ``ObservedPair``'s
    fields) and ``timing_s``."""
    sep = plan.request.separation
    schedule = plan.schedule
    return {
        "fleet": plan.request.name, "feasible": plan.feasible, "reason": plan.reason,
        "separation_m": sep.horizontal_m, "vertical_separation_m": sep.vertical_m,
        "time_margin_s": sep.time_margin_s, "max_delay_s": sep.max_delay_s,
        "strategy": "departure holds",
        "vehicles": [{"name": n, "delay_s": plan.delay_s(n),
                      "duration_s": None if schedule is None else schedule.durations_s[i]}
                     for i, n in enumerate(plan.names)],
        "pairs": [] if schedule is None else [
            {**pair_json(p), "separated": p.separated(sep)} for p in schedule.pairs],
        "observed": [dataclasses.asdict(o) for o in plan.observed],
        "timing_s": dict(plan.timing_s),
    }


def fleet_json(plan: FleetPlan) -> JsonObject:
    """A fleet for scripts: ``schedule_json`` with each vehicle's ``error`` (null: none) and
    ``result`` (``plan_json``), and the ``files`` written."""
    out = schedule_json(plan)
    for entry, result in zip(out["vehicles"], plan.results, strict=True):
        entry["error"] = plan.errors.get(entry["name"])
        entry["result"] = plan_json(result)
    out["files"] = [str(p) for p in plan.files]
    return out


# --- mission files ---------------------------------------------------------------------

def show_json(path: Path, view: MissionView) -> JsonObject:
    """``show``: ``file``, ``firmware``, ``home`` (``lat_deg``, ``lon_deg``, ``alt_amsl_m``
    or null), ``items`` numbered by wire ``seq`` (``command``, ``command_name``, ``frame``,
    ``params``, ``lat_deg``/``lon_deg`` (null unless positional), ``z``, ``alt_amsl_m``,
    ``agl_m``, ``leg_min_clearance_m``: null if unknown), the firmware's ``warnings`` and
    ``zones`` (``zones_json``; [] without zones or a DEM)."""
    from gcs_planner.mission.commands import command_name
    from gcs_planner.mission.wire import mission_warnings

    home = view.mission.home
    items = [{
        "seq": v.wire_seq, "command": v.item.command,
        "command_name": command_name(v.item.command), "frame": v.item.frame,
        "params": [_num(p) for p in v.item.params],
        "lat_deg": v.item.lat_deg if v.item.positional else None,
        "lon_deg": v.item.lon_deg if v.item.positional else None,
        "z": v.item.z, "alt_amsl_m": _num(v.alt_amsl_m), "agl_m": _num(v.agl_m),
        "leg_min_clearance_m": None if v.leg_min_clearance_m is None
        else _num(v.leg_min_clearance_m)} for v in view.items]
    return {"file": str(path), "firmware": view.mission.firmware.name,
            "home": None if home is None else {"lat_deg": home.lat_deg, "lon_deg": home.lon_deg,
                                               "alt_amsl_m": home.alt_amsl_m},
            "items": items, "warnings": list(mission_warnings(view.mission)),
            "zones": zones_json(view.zones)}


def check_json(path: Path, result: CheckResult) -> JsonObject:
    """``check``: ``file`` and the verdict (``Verdict.to_json``): ``verdict``
    (``safe``/``unsafe``/``no legs``), ``feasible``, ``reason``, ``required_clearance_m``
    (``clearance_m`` plus ``vertical_error_m``), ``min_clearance_m``, ``lowest_leg``,
    ``legs`` (``LegReport.to_json``: ``leg``, ``from_seq``/``to_seq`` wire, ``kind``,
    ``min_clearance_m`` at ``at_lat``/``at_lon``/``at_fraction``, ``max_agl_m``,
    ``length_m``, ``terminal`` (takeoff/landing), ``jump`` (a DO_JUMP's leg back),
    ``status``, ...; null where unknown) and the ``offending_legs``; with zones (``check
    --zones``, or a .plan's geoFence) ``zones`` (``zones_json``), a leg closer than the
    margin making the verdict unsafe with that ``reason``."""
    doc = {"file": str(path), **result.judged.to_json()}
    if result.zones:
        doc["zones"] = zones_json(result.zones)
        fault = result.zone_fault
        if fault is not None:
            doc.update(verdict="unsafe", feasible=False, reason=fault)
    return doc


def convert_json(source: Path, done: Converted) -> JsonObject:
    """``convert``: ``input``, ``output``, ``items`` (count) and ``firmware``."""
    return {"input": str(source), "output": str(done.output),
            "items": len(done.mission.items), "firmware": done.mission.firmware.name}


# --- terrain ---------------------------------------------------------------------------

def dem_json(dem: Dem) -> JsonObject:
    """One tile (``terrain info``): ``file``, ``cell``, ``rows``, ``cols``, ``bounds``
    (post centres, degrees), ``spacing_deg``, ``spacing_m``, ``resolution``,
    ``height_min_m``/``height_max_m`` (null: all void), ``voids``, ``void_fraction``,
    ``vertical_datum``."""
    import numpy as np

    from gcs_planner.terrain.dem import tile_key, tile_name

    b = dem.bounds
    h = dem.heights
    valid = h[~np.isnan(h)]
    ns_m, ew_m = dem.spacing_m
    key = tile_key((b.south + b.north) / 2, (b.west + b.east) / 2)
    return {
        "file": dem.source,
        "cell": tile_name(int(key[0]), int(key[1])),
        "rows": dem.shape[0],
        "cols": dem.shape[1],
        "bounds": {"south": b.south, "west": b.west, "north": b.north, "east": b.east},
        "spacing_deg": {"lat": dem.dlat, "lon": dem.dlon},
        "spacing_m": {"north_south": ns_m, "east_west": ew_m},
        "resolution": dem.resolution,
        "height_min_m": _finite_or_none(float(valid.min())) if valid.size else None,
        "height_max_m": _finite_or_none(float(valid.max())) if valid.size else None,
        "voids": dem.void_count,
        "void_fraction": dem.void_count / h.size,
        "vertical_datum": dem.vertical_datum,
    }


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


def height_json(terrain: Terrain, lat: float, lon: float) -> JsonObject:
    """``terrain height``: ``lat``, ``lon``, ``height_m`` (null unless ok) and ``status``:
    ``ok``, ``void`` (a hole in the DEM) or ``outside`` (not covered)."""
    height = terrain.height_at(lat, lon)
    if not bool(terrain.contains(lat, lon)):
        status = "outside"
    elif math.isnan(height):
        status = "void"
    else:
        status = "ok"
    return {"lat": lat, "lon": lon, "height_m": height if status == "ok" else None,
            "status": status}


def served_json(stats: TerrainStats) -> JsonObject:
    """``terrain serve``: TERRAIN_REQUESTs heard, TERRAIN_DATA ``sent``, ``blocks``,
    ``unavailable`` in the DEM, and the vehicle's last ``pending``/``loaded`` (null: no
    TERRAIN_REPORT)."""
    return {"command": "terrain serve", "requests": stats.requests, "sent": stats.sent,
            "blocks": stats.blocks, "unavailable": stats.unavailable,
            "pending": stats.pending, "loaded": stats.loaded}


# --- vehicles --------------------------------------------------------------------------

def upload_json(command: str, path: Path, done: Uploaded, preflight: Preflight | None
                ) -> JsonObject:
    """``upload``: ``command``, ``file``, ``count`` (mission items, no home row),
    ``home_row``, ``firmware``, ``acked``, ``verified``, ``retries``, ``backup`` (where the
    vehicle's mission was saved, null: nowhere) and its ``backup_count``, the times
    (``elapsed_s``, ``backup_s``, ``upload_s``, ``verify_s``) and the ``preflight``."""
    report = done.report
    return {"command": command, "file": str(path), "count": report.mission_items,
            "home_row": report.home_row, "firmware": report.firmware.name,
            "acked": report.acked, "verified": report.verified, "retries": report.retries,
            "backup": None if done.backup is None else str(done.backup),
            "backup_count": None if report.backup is None else len(report.backup.items),
            "elapsed_s": report.elapsed_s, "backup_s": report.backup_s,
            "upload_s": report.upload_s, "verify_s": report.verify_s,
            "preflight": None if preflight is None else preflight.to_json()}


def download_json(command: str, done: Downloaded) -> JsonObject:
    """``download``: ``command``, ``file``, ``count``, ``home_row``, ``firmware``."""
    return {"command": command, "file": str(done.path), "count": len(done.mission.items),
            "home_row": done.home_row, "firmware": done.mission.firmware.name}


def clear_json(command: str, firmware: Firmware, preflight: Preflight | None) -> JsonObject:
    """``clear``: ``command``, ``cleared`` (true), ``firmware`` and the ``preflight``."""
    return {"command": command, "cleared": True, "firmware": firmware.name,
            "preflight": None if preflight is None else preflight.to_json()}


def status_json(pre: Preflight, time_utc: datetime | None = None) -> JsonObject:
    """``status``: ``command``, the vehicle's state (``VehicleState.to_json``), the
    ``preflight`` checks, and with ``--watch`` when it was read (``time_utc``)."""
    out = {"command": "status", **pre.state.to_json(), "preflight": pre.to_json()}
    if time_utc is not None:
        out["time_utc"] = time_utc.isoformat(timespec="seconds")
    return out


def command_json(command: str, switched: Switched, pre: Preflight) -> JsonObject:
    """``mode``, ``arm``, ``disarm``: ``command``, ``before`` and ``after`` (mode or arming
    state), ``verified`` (true: by HEARTBEAT) and the ``preflight``."""
    return {"command": command, "before": switched.before, "after": switched.after,
            "verified": True, "preflight": pre.to_json()}


def param_json(action: str, data: JsonObject) -> JsonObject:
    """Every ``param`` document: ``command`` (``param``), ``action``, then the action's
    keys (``param_entry``, ``param_set_json``, ``param_show_json``, ...)."""
    return {"command": "param", "action": action, **data}


def param_entry(p: ParamValue) -> JsonObject:
    """One parameter (``param get``): ``name``, ``value``, ``type``, ``index``."""
    return {"name": p.name, "value": p.value, "type": p.type_name, "index": p.index}


def param_set_json(done: SetReport, requested: int | float) -> JsonObject:
    """``param set``: ``param_entry`` of the new value, ``old``, ``requested``,
    ``verified`` (true)."""
    return {**param_entry(done.new), "old": done.old.value, "requested": requested,
            "verified": True}


def param_show_json(pattern: str, count: int, shown: Sequence[ParamValue]) -> JsonObject:
    """``param show``: the ``pattern``, the vehicle's ``count`` and the matching
    ``params`` (``param_entry``)."""
    return {"pattern": pattern, "count": count, "params": [param_entry(p) for p in shown]}


def param_save_json(path: Path, fmt: str, count: int) -> JsonObject:
    """``param save``: ``file``, ``format`` (``parm`` or ``param``) and ``count``."""
    return {"file": str(path), "format": fmt, "count": count}


def param_load_json(path: Path, done: LoadReport) -> JsonObject:
    """``param load``: ``file``, ``changed`` (``name``, ``old``, ``new``), how many were
    ``unchanged``, and those ``skipped`` (never loaded from a file)."""
    return {"file": str(path),
            "changed": [{"name": r.name, "old": r.old.value, "new": r.new.value}
                        for r in done.changed],
            "unchanged": len(done.unchanged), "skipped": list(done.skipped)}


def backups_json(folder: Path, backups: Sequence[BackupFile]) -> JsonObject:
    """``backups``: the ``folder`` and per backup its ``file``, ``system``, ``vehicle``,
    ``time`` (ISO 8601 UTC) and ``items`` (null: unreadable)."""
    return {"folder": str(folder),
            "backups": [{"file": str(b.path), "system": b.system, "vehicle": b.vehicle,
                         "time": b.time.isoformat().replace("+00:00", "Z"), "items": b.items}
                        for b in backups]}


# --- experiments -----------------------------------------------------------------------

def table1_json(stats: Sequence[AlgorithmStats], settings: Table1Settings) -> JsonObject:
    """``bench table1 --json``: the ``settings``, the ``paper``'s mean and std per
    environment and algorithm, and ours (``environments``: ``AlgorithmStats.to_json``)."""
    from gcs_planner.planning.experiment import PAPER_TABLE1

    environments: dict[str, JsonObject] = {}
    for s in stats:
        environments.setdefault(s.environment, {})[s.algorithm.name] = s.to_json()
    return {
        "settings": {
            "runs": settings.runs, "iterations": settings.iterations, "agents": settings.agents,
            "planes": settings.planes, "check": settings.check, "units": settings.units,
            "seed": settings.seed,
        },
        "paper": {env: {a.name: {"mean": m, "std": sd} for a, (m, sd) in algs.items()}
                  for env, algs in PAPER_TABLE1.items()},
        "environments": environments,
    }


# --- fence and rally lists (fence/rally upload, download, clear; fly --fence) -------------
_LISTS = {"fence": "fence", "rally": "rally list"}


def fence_zones_json(zones: Sequence[Zone]) -> list[JsonObject]:
    """A fence's zones: each ``name``, ``keep`` (``in``/``out``) and its ``circle``
    (``lat``, ``lon``, ``radius_m``) or ``polygon`` ([lat, lon] per vertex), degrees and
    metres."""
    from gcs_planner.airspace.model import Circle

    out: list[JsonObject] = []
    for z in zones:
        shape: JsonObject
        if isinstance(z.shape, Circle):
            shape = {"circle": {"lat": z.shape.lat, "lon": z.shape.lon,
                                "radius_m": z.shape.radius_m}}
        else:
            shape = {"polygon": [list(v) for v in z.shape.vertices]}
        out.append({"name": z.name, "keep": z.keep.value, **shape})
    return out


def rally_points_json(points: Sequence[RallyPoint]) -> list[JsonObject]:
    """Rally points: each ``lat``, ``lon``, ``alt_m`` and ``relative`` (above home, else
    AMSL)."""
    return [{"lat": p.lat, "lon": p.lon, "alt_m": p.alt_m, "relative": p.relative}
            for p in points]


def _list_report(report: ListReport) -> JsonObject:
    return {"list": report.name, "items": report.count, "acked": report.acked,
            "verified": report.verified, "firmware": report.firmware.name.lower(),
            "elapsed_s": report.elapsed_s, "retries": report.retries,
            "backup_items": None if report.backup is None else len(report.backup)}


def list_upload_json(kind: str, path: Path, report: ListReport) -> JsonObject:
    """``fence upload``/``rally upload``: ``command``, ``file``, ``list`` (``fence``,
    ``rally list``), ``items`` (wire items sent), ``acked``, ``verified``, ``firmware``,
    ``elapsed_s``, ``retries`` and ``backup_items`` (the list replaced; null: not read)."""
    return {"command": f"{kind} upload", "file": str(path), **_list_report(report)}


def list_download_json(kind: str, got: ListFile) -> JsonObject:
    """``fence download``/``rally download``: ``command``, ``items`` (wire items: a
    polygon's vertices each, a circle one), ``out`` (the file written, null: none) and the
    ``zones`` (``fence_zones_json``) or ``points`` (``rally_points_json``)."""
    if kind == "fence":
        zones = fence_zones_json(got.zones)
        items = sum(1 if "circle" in z else len(z["polygon"]) for z in zones)
        listed: JsonObject = {"zones": zones}
    else:
        listed, items = {"points": rally_points_json(got.points)}, len(got.points)
    return {"command": f"{kind} download", "items": items,
            "out": None if got.path is None else str(got.path), **listed}


def list_clear_json(kind: str) -> JsonObject:
    """``fence clear``/``rally clear``: ``command`` and ``cleared`` (``fence``, ``rally
    list``)."""
    return {"command": f"{kind} clear", "cleared": _LISTS[kind]}


def fence_armed_json(armed: FenceArmed) -> JsonObject:
    """``fly --fence``'s fence: ``zones`` (``fence_zones_json``), the upload (``list``,
    ``items``, ``acked``, ``verified``, ``firmware``, ``elapsed_s``, ``retries``,
    ``backup_items``), ``enable_param`` with its value ``enabled_before`` and as read back
    (``enabled``), ``types_param`` and its value ``types`` (never changed), ``also`` (the
    other fences it enforces, as text), ``farthest_m`` and ``highest_m`` (the flight's
    reach from home, which those leave room for)."""
    check = armed.check
    return {"zones": fence_zones_json(armed.zones), **_list_report(armed.report),
            "enable_param": check.enable_param, "enabled_before": armed.enabled_before,
            "enabled": armed.enabled, "types_param": check.types_param, "types": check.types,
            "also": list(check.also), "farthest_m": check.farthest_m,
            "highest_m": check.highest_m}
