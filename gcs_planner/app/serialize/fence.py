"""The ``--json`` schemas of fence and rally lists: ``fence``/``rally`` ``upload``,
``download``, ``clear``, and ``fly --fence``'s fence."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from gcs_planner.app.serialize.text import JsonObject

if TYPE_CHECKING:
    from gcs_planner.airspace.model import Zone
    from gcs_planner.app.fence import FenceArmed, ListFile
    from gcs_planner.link.fence_ops import ListReport
    from gcs_planner.mission.fence import RallyPoint

__all__ = ["fence_zones_json", "rally_points_json", "list_upload_json",
           "list_download_json", "list_clear_json", "fence_armed_json"]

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
