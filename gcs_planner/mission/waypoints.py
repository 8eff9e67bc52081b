"""QGC WPL ``.waypoints`` files: one strict writer, one tolerant reader (NOTES 3.1)."""

from __future__ import annotations

import logging
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

from gcs_planner.errors import InputError
from gcs_planner.fileio import write_text_atomic
from gcs_planner.mission.commands import DO_JUMP, canonical_frame, has_location
from gcs_planner.mission.items import (
    ItemValueError,
    MissionItem,
    lat_to_e7,
    lon_to_e7,
    sanitize_params,
    wire_float,
    wire_int32,
)
from gcs_planner.mission.model import Firmware, Home, Mission

__all__ = ["format_waypoints", "parse_waypoints", "save_waypoints", "load_waypoints",
           "format_row", "read_rows"]

logger = logging.getLogger(__name__)

HEADER = "QGC WPL 110"
COLUMNS = ("index", "current", "frame", "command", "param1", "param2", "param3", "param4",
           "latitude", "longitude", "altitude", "autocontinue")
_INT_COLUMNS = frozenset({0, 1, 2, 3, 11})
_INT_RE = re.compile(r"[+-]?\d+", re.ASCII)
_FLOAT_RE = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|[+-]?nan", re.ASCII | re.I)
# "QGC WPL 100" and "QGC WPL PB 110" are what pymavlink also accepts as 110 (home row 0).
_HEADERS = {"QGC WPL 110": True, "QGC WPL 100": True, "QGC WPL PB 110": True,
            "QGC WPL 120": False}


def _num(value: float, decimals: int) -> str:
    # %-formatting ignores the locale, so the decimal point is always "." (QGC #6784).
    # NaN becomes 0: QGC and Mission Planner cannot read "nan"; + 0.0 drops a negative zero.
    return f"{(0.0 if math.isnan(value) else value) + 0.0:.{decimals}f}"


def format_row(index: int, item: MissionItem) -> str:
    """One tab-separated row of ``item`` as row ``index`` (fence and rally lists too)."""
    params = list(item.params)
    if item.command == DO_JUMP:
        params[0] += 1  # file INDEX counts the home row
    if item.positional:
        x, y = _num(item.lat_deg, 8), _num(item.lon_deg, 8)
    else:
        x, y = _num(float(item.x), 8), _num(float(item.y), 8)
    fields = [str(index), str(item.current), str(item.frame), str(item.command),
              *(_num(p, 8) for p in params), x, y, _num(item.z, 6), str(item.autocontinue)]
    return "\t".join(fields)


def format_waypoints(mission: Mission) -> str:
    """QGC WPL 110 text: header, home row 0, one TAB-separated 12-field row per item, LF.

    Lat/lon get 8 decimals, z 6, other params 8; NaN params are written as 0.
    """
    home = mission.home
    lat, lon, alt = (home.lat_deg, home.lon_deg, home.alt_amsl_m) if home else (0.0, 0.0, 0.0)
    lines = [HEADER, "\t".join(["0", "1", "0", "16", *(["0.00000000"] * 4), _num(lat, 8),
                                _num(lon, 8), _num(alt, 6), "1"])]
    lines += [format_row(item.seq + 1, item) for item in mission.items]
    return "\n".join(lines) + "\n"


def save_waypoints(mission: Mission, path: str | os.PathLike[str]) -> None:
    """Write ``mission`` as a .waypoints file atomically (old file or new, never half).

    PX4 reads a NaN param as "unchanged" (a waypoint's yaw: keep the heading) and 0 as a
    value (yaw 0: face north); the format cannot hold NaN, so writing one is warned about,
    naming the items (a .plan keeps them)."""
    if mission.firmware is Firmware.PX4:
        lossy = [item.seq + 1 for item in mission.items
                 if any(math.isnan(value) for value in item.params)]
        if lossy:
            shown = ", ".join(map(str, lossy[:8])) + (", ..." if len(lossy) > 8 else "")
            logger.warning("%s: PX4 reads NaN params as 'unchanged' but .waypoints holds 0 "
                           "(a yaw of 0 faces north) for row(s) %s; save a .plan to keep "
                           "them", path, shown)
    write_text_atomic(path, format_waypoints(mission))


@dataclass(frozen=True, slots=True)
class _Row:
    line: int
    ints: tuple[int, int, int, int, int]  # index, current, frame, command, autocontinue
    floats: tuple[float, ...]  # param1..param4, p5, p6, p7


def _split_row(text: str, line: int, where: str, extra: list[int] | None = None) -> _Row:
    """``extra``: where to note a line with fields past the 12th (Mission Planner ignores
    them); None refuses them (pymavlink's rule)."""
    fields = text.split()  # tabs or spaces, as pymavlink and Mission Planner read
    if len(fields) < 12 or (len(fields) > 12 and extra is None):
        raise InputError(f"expected 12 fields, got {len(fields)}", path=where, line=line,
                         field="row")
    if len(fields) > 12 and extra is not None:
        extra.append(line)
        fields = fields[:12]
    ints, floats = [], []
    for col, token in enumerate(fields):
        name = COLUMNS[col]
        if col in _INT_COLUMNS:
            if not _INT_RE.fullmatch(token):
                raise InputError(f"not an integer: {token!r}", path=where, line=line, field=name)
            ints.append(int(token))
        elif _FLOAT_RE.fullmatch(token):
            floats.append(float(token))
        else:
            hint = " (decimal comma? use '.')" if "," in token else ""
            raise InputError(f"not a number: {token!r}{hint}", path=where, line=line,
                             field=name)
    return _Row(line, tuple(ints), tuple(floats))  # type: ignore[arg-type]


# QGC WPL 100 "action" -> MAV_CMD, as pymavlink's MAVWPLoader._read_waypoints_v100 maps them.
_V100_COMMANDS = {2: 22, 3: 20, 4: 21, 24: 22, 26: 21, 25: 16, 27: 17}
# The 110 column each 110 field comes from in a 13-field 100 row (seq, frame, action, param3,
# param4, param1, param2, current, longitude, latitude, altitude, -, autocontinue).
_V100_ORDER = (0, 7, 1, 2, 5, 6, 3, 4, 9, 8, 10, 12)


def _v100_row(text: str, line: int, where: str) -> str:
    """A QGC WPL 100 row (13 fields, its own column order and action numbers) as a 110 row."""
    fields = text.split()
    if len(fields) != 13:
        raise InputError(f"expected 13 fields in a 'QGC WPL 100' row, got {len(fields)}",
                         path=where, line=line, field="row")
    action = int(fields[2]) if _INT_RE.fullmatch(fields[2]) else None
    if action not in _V100_COMMANDS:
        raise InputError(f"unknown 'QGC WPL 100' action {fields[2]!r:.20}", path=where,
                         line=line, field="command")
    out = [fields[k] for k in _V100_ORDER]
    out[3] = str(_V100_COMMANDS[action])
    return "\t".join(out)


def _lines_text(lines: list[int]) -> str:
    return ("line " if len(lines) == 1 else "lines ") + ", ".join(map(str, lines[:8])) + (
        f" and {len(lines) - 8} more" if len(lines) > 8 else "")


def read_rows(text: str, where: str, notes: list[str] | None = None
              ) -> tuple[bool, list[_Row]]:
    """(whether the header says a home row leads, the rows) of a QGC WPL text.

    Without ``notes`` the index column must count 0, 1, 2, ... (fence and rally files).
    With it, rows are taken in file order whatever their index, as pymavlink's
    ``MAVWPLoader`` and Mission Planner load them (a gap or duplicate is renumbered, and
    extra fields past the 12th are ignored), and ``notes`` gets one line naming the rows.
    """
    lines = [(n, s.strip()) for n, s in enumerate(text.splitlines(), start=1)]
    lines = [(n, s) for n, s in lines if s and not s.startswith("#")]
    if not lines:
        raise InputError("empty file, expected a 'QGC WPL 110' header", path=where, line=1,
                         field="header")
    number, header = lines[0]
    has_home = _HEADERS.get(" ".join(header.split()))
    if has_home is None:
        raise InputError(f"expected 'QGC WPL 110' or 'QGC WPL 120', got {header[:40]!r}",
                         path=where, line=number, field="header")
    extra: list[int] | None = [] if notes is not None else None
    name = " ".join(header.split())
    if name == "QGC WPL PB 110":
        raise InputError("'QGC WPL PB 110' is pymavlink's protobuf text layout, not rows; "
                         "save the mission as 'QGC WPL 110'", path=where, line=number,
                         field="header")
    body = [(n, _v100_row(s, n, where) if name == "QGC WPL 100" else s) for n, s in lines[1:]]
    rows = [_split_row(s, n, where, extra) for n, s in body]
    moved = [row.line for expected, row in enumerate(rows) if row.ints[0] != expected]
    if moved and notes is None:
        row = next(r for r in rows if r.line == moved[0])
        raise InputError(f"index {row.ints[0]} out of order, expected {rows.index(row)}",
                         path=where, line=row.line, field="index")
    if notes is not None and moved:
        notes.append(f"{where}: {_lines_text(moved)}: index out of sequence (a gap or a "
                     "duplicate), renumbered in file order as MAVProxy and Mission Planner "
                     "load it; DO_JUMP targets are kept as written, so they name rows by "
                     "their place in the file")
    if extra and notes is not None:
        notes.append(f"{where}: {_lines_text(extra)}: fields past the 12th ignored (as "
                     "Mission Planner reads them)")
    return has_home, rows


def _home(row: _Row, where: str) -> Home:
    if row.ints[3] not in (0, 16):  # old Mission Planner files have command 0 on the home row
        raise InputError(f"row 0 must be the home (command 16), got {row.ints[3]}",
                         path=where, line=row.line, field="command")
    lat, lon, alt = row.floats[4:7]
    try:
        return Home(lat_to_e7(lat), lon_to_e7(lon), wire_float("altitude", alt))
    except ItemValueError as err:
        raise InputError(str(err), path=where, line=row.line, field=err.field) from None


def _raw_int(value: float, field: str) -> int:
    rounded = wire_int32(field, value)
    if rounded != value:
        logger.debug("%s %r rounded: MISSION_ITEM_INT carries it as int32", field, value)
    return rounded


def _item(row: _Row, seq: int, jump_offset: int) -> MissionItem:
    _, current, frame, command, autocontinue = row.ints
    frame = canonical_frame(frame)
    p1, p2, p3, p4, p5, p6, p7 = row.floats
    if has_location(command, frame):
        x, y = lat_to_e7(p5), lon_to_e7(p6)
    else:
        x, y = _raw_int(p5, "latitude"), _raw_int(p6, "longitude")
    if command == DO_JUMP:
        p1 -= jump_offset
    params = sanitize_params(command, (p1, p2, p3, p4))
    return MissionItem(seq, frame, command, current, autocontinue, *params, x, y, p7)


_FIELD_COLUMN = {"x": "latitude", "y": "longitude", "z": "altitude", "seq": "index"}


def parse_waypoints(text: str, *, path: str = "<text>",
                    firmware: Firmware = Firmware.ARDUPILOT,
                    notes: list[str] | None = None) -> Mission:
    """Read QGC WPL 110/120 text (LF or CRLF, tabs or spaces, ``#`` lines skipped).

    Row 0 of a 110 file is the home; 120 files have none. Frames 5/6/11 read as 0/3/10,
    NaN params become 0 where the autopilot rejects NaN. ``firmware`` is the profile to
    attach (the format does not record it). Gaps and duplicates in the index column are
    renumbered in file order (``read_rows``), each noted in ``notes`` (default: logged as
    a warning). Raises InputError naming path, line and field.
    """
    found: list[str] = []
    has_home, rows = read_rows(text, path, found)
    if notes is None:
        for note in found:
            logger.warning("%s", note)
    else:
        notes.extend(found)
    home = _home(rows.pop(0), path) if has_home and rows else None
    offset = 1 if has_home else 0
    items = []
    for seq, row in enumerate(rows):
        try:
            items.append(_item(row, seq, offset))
        except ItemValueError as err:
            column = _FIELD_COLUMN.get(err.field, err.field)
            message = str(err)
            if message.startswith(f"{err.field} "):  # "z 1e+39 ..." -> "altitude 1e+39 ..."
                message = column + message[len(err.field):]
            raise InputError(message, path=path, line=row.line, field=column) from None
    try:
        return Mission(tuple(items), home, firmware)
    except ItemValueError as err:
        line = rows[err.index].line if err.index is not None else None
        raise InputError(str(err), path=path, line=line, field=err.field) from None


def load_waypoints(path: str | os.PathLike[str], *,
                   firmware: Firmware = Firmware.ARDUPILOT,
                   notes: list[str] | None = None) -> Mission:
    """Read a .waypoints file; see ``parse_waypoints``. Unreadable files raise InputError."""
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise InputError(f"cannot read: {err.strerror}", path=str(path)) from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError(f"not UTF-8 text (byte {err.start})", path=str(path)) from None
    return parse_waypoints(text, path=str(path), firmware=firmware, notes=notes)
