"""Geofence and rally point files, read by their content and written by their suffix.

Read (``load_fence``, ``load_rally``):

- a QGroundControl ``.plan``: its ``geoFence`` / ``rallyPoints`` (``mission.plan``; the
  mission items are not read);
- ``QGC WPL 110`` lists of fence items (5000-5004) or rally items (5100), one row per item
  from index 0 and no home row, as MAVProxy's ``fence save`` / ``rally save`` and Mission
  Planner write them;
- MAVProxy's and Mission Planner's old fence file: ``lat lon`` per line, the first line the
  return point, then the polygon's vertices, closed by repeating the first one (an inclusion
  zone; pymavlink ``MissionItemProtocol_Fence.load``);
- MAVProxy's old rally file: ``RALLY lat lon alt break_alt land_dir flags`` lines, alt metres
  above home (pymavlink ``MAVRallyLoader``); break_alt, land_dir and flags are checked and
  dropped, as MAV_CMD_NAV_RALLY_POINT carries none of them;
- GeoJSON zone files (fences only), read by ``airspace.parse``; in a mission export only the
  features of ``kind`` ``zone`` are read.

Like pymavlink they skip ``#`` comments and blank lines and take CRLF, a BOM, tabs or
spaces; unlike it, anything else wrong is one InputError naming the file and line (or JSON
key), and a polygon must be simple, as parse_airspace wants it. A fence return point (5000,
or the old format's first line) is checked and dropped: the zones have no place for it.

Written: ``.plan`` (a plan with no mission items), ``.geojson`` (fences), and QGC WPL 110
fence or rally items for ``.txt``, ``.waypoints``, ``.fence`` / ``.rally``.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from gcs_planner.airspace.model import Keep, Polygon, Zone
from gcs_planner.airspace.parse import geojson_zones, simple_polygon
from gcs_planner.errors import InputError
from gcs_planner.fileio import write_text_atomic
from gcs_planner.mission.commands import GLOBAL_FRAMES, canonical_frame, frame_name
from gcs_planner.mission.fence import (
    CIRCLE_EXCLUSION,
    CIRCLE_INCLUSION,
    FENCE,
    RALLY,
    FenceItemError,
    RallyPoint,
    fence_items,
    fence_zones,
    rally_items,
    rally_points,
)
from gcs_planner.mission.geojson import zones_to_geojson
from gcs_planner.mission.items import (
    ItemValueError,
    MissionItem,
    lat_to_e7,
    lon_to_e7,
    wire_float,
)
from gcs_planner.mission.model import Mission
from gcs_planner.mission.plan import save_plan
from gcs_planner.mission.plan_fence import dict_to_fence_rally
from gcs_planner.mission.waypoints import HEADER, format_row, read_rows

__all__ = ["load_fence", "save_fence", "load_rally", "save_rally", "FENCE_WRITE_SUFFIXES",
           "RALLY_WRITE_SUFFIXES"]

logger = logging.getLogger(__name__)

_JSON = (".plan", ".geojson", ".json")
_FENCE_WPL = (".txt", ".waypoints", ".fence")
_RALLY_WPL = (".txt", ".waypoints", ".rally")
FENCE_WRITE_SUFFIXES = (".plan", ".geojson", *_FENCE_WPL)
RALLY_WRITE_SUFFIXES = (".plan", *_RALLY_WPL)
_RETURN_POINT = 5000
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?", re.ASCII)
_OLD_FENCE = re.compile(r"[-0-9.]+\s+[-0-9.]+")  # pymavlink's test for the old format
_COLUMN = {"x": "latitude", "y": "longitude", "z": "altitude", "latitude": "latitude",
           "longitude": "longitude"}


def load_fence(path: str | os.PathLike[str]) -> tuple[Zone, ...]:
    """The zones of a fence file (any format above, told apart by content).

    Raises InputError naming the file and line or JSON key.
    """
    where, text = _read(path)
    if _is_json(path, text):
        data = _json(text, where)
        if isinstance(data, dict) and data.get("type") == "FeatureCollection":
            return geojson_zones(data, where)
        return dict_to_fence_rally(data, path=where)[0]
    line, first = _first_line(text, where, "fence")
    if first.startswith("QGC WPL"):
        return _wpl_fence(text, where)
    if _OLD_FENCE.match(first):
        return _old_fence(_content_lines(text), where)
    raise InputError(f"not a fence file: expected 'QGC WPL 110', 'lat lon' lines, a .plan or "
                     f"GeoJSON, got {first[:40]!r}", path=where, line=line)


def load_rally(path: str | os.PathLike[str]) -> tuple[RallyPoint, ...]:
    """The rally points of a rally file (.plan, QGC WPL 110 or ``RALLY`` lines).

    Raises InputError naming the file and line or JSON key.
    """
    where, text = _read(path)
    if _is_json(path, text):
        data = _json(text, where)
        if isinstance(data, dict) and data.get("type") in ("FeatureCollection", "Feature"):
            raise InputError("GeoJSON holds zones, not rally points: give a .plan, a QGC WPL "
                             "110 or a RALLY file", path=where)
        return dict_to_fence_rally(data, path=where)[1]
    line, first = _first_line(text, where, "rally")
    if first.startswith("QGC WPL"):
        items, lines = _wpl_items(text, where, RALLY)
        try:
            return rally_points(items)
        except FenceItemError as err:
            raise InputError(str(err), path=where, line=lines[err.index]) from None
    if first.split()[0].lower() == "rally":
        return _old_rally(_content_lines(text), where)
    raise InputError(f"not a rally file: expected 'QGC WPL 110', 'RALLY ...' lines or a .plan, "
                     f"got {first[:40]!r}", path=where, line=line)


def save_fence(zones: Sequence[Zone], path: str | os.PathLike[str]) -> None:
    """Write ``zones`` atomically in the format of the suffix (``FENCE_WRITE_SUFFIXES``).

    Raises InputError for another suffix or zones no fence can hold.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".plan":
        save_plan(Mission((), fence=tuple(zones)), p)
    elif suffix == ".geojson":
        write_text_atomic(p, json.dumps(zones_to_geojson(zones), indent=1, allow_nan=False)
                          + "\n")
    elif suffix in _FENCE_WPL:
        write_text_atomic(p, _format_items(lambda: fence_items(zones), p))
    else:
        raise _suffix_error(p, FENCE_WRITE_SUFFIXES, "fence")


def save_rally(points: Sequence[RallyPoint], path: str | os.PathLike[str]) -> None:
    """Write ``points`` atomically in the format of the suffix (``RALLY_WRITE_SUFFIXES``);
    a .plan takes only points above home.

    Raises InputError for another suffix or points the format cannot hold.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".plan":
        save_plan(Mission((), rally=tuple(points)), p)
    elif suffix in _RALLY_WPL:
        write_text_atomic(p, _format_items(lambda: rally_items(points), p))
    else:
        raise _suffix_error(p, RALLY_WRITE_SUFFIXES, "rally")


def _suffix_error(path: Path, allowed: tuple[str, ...], what: str) -> InputError:
    return InputError(f"unknown {what} file format {path.suffix or '(none)'!r}; expected one "
                      f"of {', '.join(allowed)}", path=str(path))


def _format_items(build: Callable[[], list[MissionItem]], path: Path) -> str:
    """QGC WPL 110 text of the items ``build()`` makes, rows from index 0 (no home row),
    lat/lon with 8 decimals as ``waypoints`` writes them."""
    try:
        items = build()
    except ItemValueError as err:
        raise InputError(f"cannot be written as fence or rally items: {err}", path=str(path),
                         field=err.field) from None
    return "\n".join([HEADER, *(format_row(item.seq, item) for item in items)]) + "\n"


def _read(path: str | os.PathLike[str]) -> tuple[str, str]:
    where = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise InputError(f"cannot read: {err.strerror}", path=where) from None
    try:
        return where, data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError(f"not UTF-8 text (byte {err.start})", path=where) from None


def _is_json(path: str | os.PathLike[str], text: str) -> bool:
    return Path(path).suffix.lower() in _JSON or text.lstrip().startswith("{")


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not JSON (use null)")


def _json(text: str, where: str) -> Any:
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as err:
        raise InputError(f"not valid JSON: {err.msg}", path=where, line=err.lineno) from None
    except RecursionError:
        raise InputError("not valid JSON: nested too deeply", path=where) from None
    except ValueError as err:
        raise InputError(f"not valid JSON: {err}", path=where) from None


def _content_lines(text: str) -> list[tuple[int, str]]:
    """(line number, stripped text) of every line that is neither blank nor a comment."""
    lines = ((n, s.strip()) for n, s in enumerate(text.splitlines(), start=1))
    return [(n, s) for n, s in lines if s and not s.startswith("#")]


def _first_line(text: str, where: str, what: str) -> tuple[int, str]:
    lines = _content_lines(text)
    if not lines:
        raise InputError(f"empty {what} file (only blank lines and comments)", path=where,
                         line=1)
    return lines[0]


def _wpl_items(text: str, where: str, mission_type: int) -> tuple[list[MissionItem], list[int]]:
    """The items of a QGC WPL list (every row an item) and the line of each."""
    _, rows = read_rows(text, where)
    items = []
    for seq, row in enumerate(rows):
        _, current, frame, command, auto = row.ints
        p1, p2, p3, p4, lat, lon, alt = row.floats
        if canonical_frame(frame) not in GLOBAL_FRAMES:
            raise InputError(f"frame {frame} ({frame_name(frame)}): fence and rally items are "
                             "positions (frame 0 or 3)", path=where, line=row.line,
                             field="frame")
        try:
            items.append(MissionItem(seq, canonical_frame(frame), command, current, auto,
                                     p1, p2, p3, p4, lat_to_e7(lat), lon_to_e7(lon), alt,
                                     mission_type))
        except ItemValueError as err:
            raise InputError(str(err), path=where, line=row.line,
                             field=_COLUMN.get(err.field, err.field)) from None
    return items, [row.line for row in rows]


def _wpl_fence(text: str, where: str) -> tuple[Zone, ...]:
    items, lines = _wpl_items(text, where, FENCE)
    try:
        zones = fence_zones(items)
    except FenceItemError as err:
        raise InputError(str(err), path=where, line=lines[err.index]) from None
    if any(item.command == _RETURN_POINT for item in items):
        logger.warning("%s: the fence return point (5000) is not kept", where)
    checked = []
    for zone, start in zip(zones, _zone_starts(items), strict=True):
        if isinstance(zone.shape, Polygon):
            n = len(zone.shape.vertices)
            shape = _simple(zone.shape.vertices, lines[start:start + n], where)
            zone = dataclasses.replace(zone, shape=shape)
        checked.append(zone)
    return tuple(checked)


def _zone_starts(items: Sequence[MissionItem]) -> list[int]:
    """The index of each zone's first item, walking the list as ``fence_zones`` does."""
    starts, i = [], 0
    while i < len(items):
        command = items[i].command
        if command != _RETURN_POINT:
            starts.append(i)
        one = command in (_RETURN_POINT, CIRCLE_INCLUSION, CIRCLE_EXCLUSION)
        i += 1 if one else int(items[i].param1)
    return starts


def _simple(vertices: Sequence[tuple[float, float]], lines: Sequence[int],
            where: str) -> Polygon:
    """parse_airspace's polygon check, its errors naming the vertex's line."""
    try:
        return simple_polygon(list(vertices), "polygon", lambda j: f"vertex {j}", where)
    except InputError as err:
        field = err.field or ""
        if field.startswith("vertex "):
            line, message = lines[int(field.split()[1])], err.message
        else:  # the whole polygon: its edges are named by vertex numbers, from 0
            line, message = lines[0], f"{err.message} (vertex 0 is line {lines[0]})"
        raise InputError(message, path=where, line=line, field=field) from None


def _numbers(fields: Sequence[str], names: Sequence[str], line: int,
             where: str) -> list[float]:
    out = []
    for token, name in zip(fields, names, strict=True):
        if not _NUMBER.fullmatch(token):
            hint = " (decimal comma? use '.')" if "," in token else ""
            raise InputError(f"not a number: {token!r:.40}{hint}", path=where, line=line,
                             field=name)
        out.append(float(token))
    return out


def _check_position(lat: float, lon: float, line: int, where: str) -> None:
    for value, limit, name in ((lat, 90.0, "latitude"), (lon, 180.0, "longitude")):
        if not abs(value) <= limit:
            raise InputError(f"{name} {value} outside [-{limit:g}, {limit:g}]", path=where,
                             line=line, field=name)


def _old_fence(lines: list[tuple[int, str]], where: str) -> tuple[Zone, ...]:
    """The old format: return point, vertices, the first vertex again; one keep-in zone."""
    points = []
    for line, text in lines:
        fields = text.split()
        if len(fields) != 2:
            raise InputError(f"expected 'latitude longitude', got {len(fields)} fields",
                             path=where, line=line)
        lat, lon = _numbers(fields, ("latitude", "longitude"), line, where)
        _check_position(lat, lon, line, where)
        points.append((line, lat, lon))
    if len(points) < 5:
        raise InputError(f"{len(points)} points; an old-format fence is the return point, at "
                         "least 3 vertices and the first vertex again (5 lines or more)",
                         path=where, line=points[-1][0])
    first, last = points[1], points[-1]
    if first[1:] != last[1:]:
        raise InputError(f"the polygon is not closed: the last point must repeat its first "
                         f"vertex (line {first[0]})", path=where, line=last[0])
    logger.warning("%s: the fence return point (line %d) is not kept", where, points[0][0])
    body = points[1:-1]
    shape = _simple([(lat, lon) for _, lat, lon in body], [n for n, _, _ in body], where)
    return (Zone("fence 1", Keep.IN, shape),)


_RALLY_FIELDS = ("latitude", "longitude", "altitude", "break_alt", "land_dir", "flags")


def _old_rally(lines: list[tuple[int, str]], where: str) -> tuple[RallyPoint, ...]:
    """``RALLY lat lon alt break_alt land_dir flags`` lines; alt metres above home."""
    points = []
    for line, text in lines:
        fields = text.split()
        if fields[0].lower() != "rally":
            raise InputError(f"unknown record {fields[0][:20]!r}; expected 'RALLY lat lon alt "
                             "break_alt land_dir flags'", path=where, line=line)
        if len(fields) != 7:
            raise InputError(f"expected 7 fields (RALLY lat lon alt break_alt land_dir "
                             f"flags), got {len(fields)}", path=where, line=line)
        lat, lon, alt, _, _, flags = _numbers(fields[1:], _RALLY_FIELDS, line, where)
        _check_position(lat, lon, line, where)
        if not flags.is_integer():
            raise InputError(f"flags must be an integer, got {fields[6]!r:.20}", path=where,
                             line=line, field="flags")
        try:
            points.append(RallyPoint(lat, lon, wire_float("altitude", alt)))
        except ItemValueError as err:
            raise InputError(str(err), path=where, line=line, field="altitude") from None
    return tuple(points)
