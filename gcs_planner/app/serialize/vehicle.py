"""The ``--json`` schemas of a vehicle over the link: ``upload``, ``download``, ``clear``,
``status``, ``mode``/``arm``/``disarm``, ``param`` and ``backups``."""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING

from gcs_planner.app.serialize.text import JsonObject

if TYPE_CHECKING:
    from gcs_planner.app.vehicle import Downloaded, Uploaded
    from gcs_planner.link.backup import BackupFile
    from gcs_planner.link.operator import Switched
    from gcs_planner.link.param_ops import LoadReport, SetReport
    from gcs_planner.link.params import ParamValue
    from gcs_planner.mission.model import Firmware
    from gcs_planner.preflight import Preflight

__all__ = ["upload_json", "download_json", "clear_json", "status_json", "command_json",
           "param_json", "param_entry", "param_set_json", "param_show_json",
           "param_save_json", "param_load_json", "backups_json"]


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
