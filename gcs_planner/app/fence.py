"""Fence and rally lists on a vehicle from files: what ``fence``/``rally`` upload, download
and clear call (issue 23 point 4), and their ``--json`` documents.

Zone files: a request ``.toml`` (its ``[airspace]``/``[[zones]]``) or a ``.geojson`` zones
file, read here; ``.plan``, ``QGC WPL`` and MAVProxy fence and rally files through
``gcs_planner.mission.fence_files`` when that module is installed.
"""

from __future__ import annotations

import importlib.util
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_planner.airspace.model import Circle, Zone
from gcs_planner.airspace.parse import parse_airspace
from gcs_planner.app.vehicle import Connection, PreflightFn, VehicleFn, gated, open_vehicle
from gcs_planner.errors import InputError
from gcs_planner.fileio import require_folder
from gcs_planner.mission.fence import RallyPoint
from gcs_planner.preflight import Action
from gcs_planner.progress import ProgressFn

if TYPE_CHECKING:
    from gcs_planner.link.fence_ops import ListReport
    from gcs_planner.link.gate import GateOptions

__all__ = ["ListFile", "load_zones", "load_rally_points", "upload_fence_file",
           "upload_rally_file", "download_fence", "download_rally", "clear_list_on",
           "zones_json", "rally_json", "report_json", "FENCE_FILES"]

FENCE_FILES = "gcs_planner.mission.fence_files"


def _fence_files() -> Any | None:
    """The .plan / QGC WPL / MAVProxy reader-writer module, if it is installed."""
    if importlib.util.find_spec(FENCE_FILES) is None:
        return None
    return importlib.import_module(FENCE_FILES)


def _other_formats(path: Path, field: str, what: str) -> Any:
    module = _fence_files()
    if module is None:
        raise InputError(f"expected a .toml request or .geojson zones file ({what} in .plan, "
                         "QGC WPL or MAVProxy files need gcs_planner.mission.fence_files)",
                         path=str(path), field=field)
    return module


def load_zones(path: Path) -> tuple[Zone, ...]:
    """The zones of ``path`` (request .toml, .geojson, or a fence_files format); InputError
    naming the file, zone and key, or saying it holds no zones."""
    suffix = path.suffix.lower()
    if suffix == ".toml":
        try:
            tables = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError) as err:
            raise InputError(f"cannot read: {err}", path=str(path)) from None
        except tomllib.TOMLDecodeError as err:
            raise InputError(f"not valid TOML: {err}", path=str(path)) from None
        zones = parse_airspace(tables, base=path.parent, where=str(path)).zones
    elif suffix == ".geojson":
        if not path.is_file():
            raise InputError("no such file", path=str(path))
        zones = parse_airspace({"airspace": {"geojson": path.name}}, base=path.parent,
                               where=str(path)).zones
    else:
        zones = tuple(_other_formats(path, "file", "fences").load_fence(path))
    if not zones:
        raise InputError("no zones to upload as a fence", path=str(path), field="zones")
    return zones


def load_rally_points(path: Path) -> tuple[RallyPoint, ...]:
    """The rally points of a .plan / QGC WPL / MAVProxy rally file (fence_files)."""
    points = tuple(_other_formats(path, "file", "rally points").load_rally(path))
    if not points:
        raise InputError("no rally points to upload", path=str(path), field="rallyPoints")
    return points


@dataclass(frozen=True, slots=True)
class ListFile:
    """What a download got: the zones or points, and the file written (None: none)."""

    zones: tuple[Zone, ...] = ()
    points: tuple[RallyPoint, ...] = ()
    path: Path | None = None


def _upload(connection: Connection, send: Callable[[Any], ListReport], *,
            on_vehicle: VehicleFn | None, gate: GateOptions | None,
            on_preflight: PreflightFn | None, progress: ProgressFn | None) -> ListReport:
    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        gated(link, Action.UPLOAD, gate, progress=progress, on_preflight=on_preflight)
        return send(link)


def upload_fence_file(path: Path, connection: Connection, *, verify: bool = True,
                      retries: int = 3, progress: ProgressFn | None = None,
                      on_vehicle: VehicleFn | None = None, gate: GateOptions | None = None,
                      on_preflight: PreflightFn | None = None
                      ) -> tuple[tuple[Zone, ...], ListReport]:
    """Read ``path``'s zones (InputError: nothing sent), then replace the vehicle's fence
    with them (``fence_ops.upload_fence``: verified, transactional)."""
    from gcs_planner.link.fence_ops import upload_fence

    zones = load_zones(path)
    report = _upload(connection, lambda link: upload_fence(
        link, zones, verify=verify, retries=retries, timeouts=connection.timeouts(),
        progress=progress), on_vehicle=on_vehicle, gate=gate, on_preflight=on_preflight,
        progress=progress)
    return zones, report


def upload_rally_file(path: Path, connection: Connection, *, verify: bool = True,
                      retries: int = 3, progress: ProgressFn | None = None,
                      on_vehicle: VehicleFn | None = None, gate: GateOptions | None = None,
                      on_preflight: PreflightFn | None = None
                      ) -> tuple[tuple[RallyPoint, ...], ListReport]:
    """Read ``path``'s rally points, then replace the vehicle's rally list with them."""
    from gcs_planner.link.fence_ops import upload_rally

    points = load_rally_points(path)
    report = _upload(connection, lambda link: upload_rally(
        link, points, verify=verify, retries=retries, timeouts=connection.timeouts(),
        progress=progress), on_vehicle=on_vehicle, gate=gate, on_preflight=on_preflight,
        progress=progress)
    return points, report


def _check_out(out: Path | None, suffixes: str) -> None:
    """Before anything is read: never download what cannot be written."""
    if out is None:
        return
    allowed = tuple(getattr(_other_formats(out, "out", "writing fences and rally points"),
                            suffixes))
    if out.suffix.lower() not in allowed:
        raise InputError(f"expected one of {', '.join(allowed)}", path=str(out), field="out")
    require_folder(out, field="out")


def download_fence(connection: Connection, out: Path | None = None, *,
                   progress: ProgressFn | None = None, on_vehicle: VehicleFn | None = None
                   ) -> ListFile:
    """The vehicle's fence as zones, written to ``out`` (fence_files.save_fence) if given."""
    from gcs_planner.link.fence_ops import download_fence as read

    _check_out(out, "FENCE_WRITE_SUFFIXES")
    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        zones = read(link, timeouts=connection.timeouts(), progress=progress)
    if out is not None:
        _other_formats(out, "out", "fences").save_fence(zones, out)
    return ListFile(zones=zones, path=out)


def download_rally(connection: Connection, out: Path | None = None, *,
                   progress: ProgressFn | None = None, on_vehicle: VehicleFn | None = None
                   ) -> ListFile:
    """The vehicle's rally points, written to ``out`` (fence_files.save_rally) if given."""
    from gcs_planner.link.fence_ops import download_rally as read

    _check_out(out, "RALLY_WRITE_SUFFIXES")
    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        points = read(link, timeouts=connection.timeouts(), progress=progress)
    if out is not None:
        _other_formats(out, "out", "rally points").save_rally(points, out)
    return ListFile(points=points, path=out)


def clear_list_on(connection: Connection, mission_type: int, *,
                  on_vehicle: VehicleFn | None = None, gate: GateOptions | None = None,
                  on_preflight: PreflightFn | None = None) -> None:
    """Delete the vehicle's fence (1) or rally list (2), after the pre-flight gate."""
    from gcs_planner.link.fence_ops import clear_list

    with open_vehicle(connection, on_vehicle=on_vehicle) as link:
        gated(link, Action.CLEAR, gate, on_preflight=on_preflight)
        clear_list(link, mission_type, timeouts=connection.timeouts())


# --- --json (belongs with the other schemas in app/serialize.py) ---------------------------
def zones_json(zones: tuple[Zone, ...]) -> list[dict[str, Any]]:
    """Each zone: name, keep, and its circle or polygon (degrees, metres)."""
    out: list[dict[str, Any]] = []
    for z in zones:
        shape: dict[str, Any]
        if isinstance(z.shape, Circle):
            shape = {"circle": {"lat": z.shape.lat, "lon": z.shape.lon,
                                "radius_m": z.shape.radius_m}}
        else:
            shape = {"polygon": [list(v) for v in z.shape.vertices]}
        out.append({"name": z.name, "keep": z.keep.value, **shape})
    return out


def rally_json(points: tuple[RallyPoint, ...]) -> list[dict[str, Any]]:
    """Each rally point: lat, lon, alt_m and whether it is above home."""
    return [{"lat": p.lat, "lon": p.lon, "alt_m": p.alt_m, "relative": p.relative}
            for p in points]


def report_json(report: ListReport) -> dict[str, Any]:
    """An upload's report."""
    return {"list": report.name, "items": report.count, "acked": report.acked,
            "verified": report.verified, "firmware": report.firmware.name.lower(),
            "elapsed_s": report.elapsed_s, "retries": report.retries,
            "backup_items": None if report.backup is None else len(report.backup)}
