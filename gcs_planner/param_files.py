"""Parameter files as MAVProxy (``.parm``) and Mission Planner (``.param``) write them: one
reader for both, one writer each, and a thin read/save."""

from __future__ import annotations

import os
import re
import struct
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from gcs_planner.errors import InputError
from gcs_planner.fileio import write_text_atomic

__all__ = ["ParamFormat", "FileParam", "SUFFIXES", "NOT_LOADED", "file_format", "valid_name",
           "parse_value", "parse_params", "read_params", "format_value", "format_params",
           "save_params"]

ParamFormat = Literal["parm", "param"]
SUFFIXES: dict[str, ParamFormat] = {".parm": "parm", ".param": "param"}
"""``.parm``: MAVProxy's ``param save`` (pymavlink mavparm); ``.param``: Mission Planner's."""

NOT_LOADED = frozenset({
    "ARSPD_OFFSET", "CMD_INDEX", "CMD_TOTAL", "FENCE_TOTAL", "FORMAT_VERSION", "GND_ABS_PRESS",
    "GND_TEMP", "LOG_LASTFILE", "MIS_TOTAL", "SYSID_SW_MREV", "SYS_NUM_RESETS", "WP_TOTAL"})
"""Names MAVProxy (``exclude_load``) and Mission Planner (``loadParamFile``) never load from a
file: counters and calibration the vehicle keeps itself. ArduPilot SITL accepts
FORMAT_VERSION 5 over PARAM_SET, and a wrong FORMAT_VERSION wipes its parameters at boot."""

_NAME = re.compile(r"[A-Za-z0-9_]{1,16}\Z")
_INTEGER = re.compile(r"[+-]?\d+\Z")
_DECIMAL = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?\Z")
_HEX = re.compile(r"0[xX][0-9a-fA-F]+\Z")  # MAVProxy reads 0x... (bitmasks)
_SEPARATORS = re.compile(r"[,\s]+")


@dataclass(frozen=True, slots=True)
class FileParam:
    """One line of a parameter file: ``value`` an int when written as one (``3000``,
    ``0x1F``), else a float; ``line`` counts from 1."""

    name: str
    value: int | float
    line: int


def file_format(path: str | os.PathLike[str], *, field: str | None = None) -> ParamFormat:
    """The format a file's suffix names; InputError for any other suffix."""
    suffix = Path(path).suffix.lower()
    if suffix not in SUFFIXES:
        raise InputError("expected a .parm (MAVProxy) or .param (Mission Planner) file",
                         path=str(path), field=field)
    return SUFFIXES[suffix]


def valid_name(name: str) -> bool:
    """True for a name a vehicle can hold: 1 to 16 letters, digits or ``_`` (PARAM_VALUE's
    16-character param_id)."""
    return bool(_NAME.match(name))


def parse_value(text: str) -> int | float:
    """A decimal or ``0x`` hexadecimal number; ValueError (saying what is allowed) for
    anything else, an infinity or a NaN (``1_000``, ``inf``, ``nan`` included)."""
    if _INTEGER.match(text):
        return int(text)
    if _HEX.match(text):
        return int(text, 16)
    if not _DECIMAL.match(text):
        raise ValueError(f"not a number: {text!r}")
    value = float(text)
    if value in (float("inf"), float("-inf")):
        raise ValueError(f"not a finite number: {text!r}")
    return value


def parse_params(text: str, *, path: str | None = None) -> tuple[FileParam, ...]:
    """Every parameter line of a file's text, in file order.

    Accepts what both ground stations write and read: ``NAME VALUE`` (spaces or tabs) or
    ``NAME,VALUE``, ``#`` comments (whole lines or trailing), blank lines, Windows line ends
    and a UTF-8 BOM. Raises InputError naming ``path`` and the line for a line that is not
    one name and one number, and for a name given twice.
    """
    params: list[FileParam] = []
    first: dict[str, int] = {}
    for number, raw in enumerate(text.removeprefix("\ufeff").splitlines(), start=1):
        body = raw.split("#", 1)[0].strip()
        if not body:
            continue
        tokens = _SEPARATORS.split(body)
        if len(tokens) != 2:
            raise InputError(f"expected NAME VALUE or NAME,VALUE, got {body!r}", path=path,
                             line=number)
        name, value_text = tokens
        if not valid_name(name):
            raise InputError(f"not a parameter name (letters, digits and _, at most 16): "
                             f"{name!r}", path=path, line=number)
        try:
            value = parse_value(value_text)
        except ValueError as err:
            raise InputError(str(err), path=path, line=number, field=name) from None
        if name in first:
            raise InputError(f"{name} is given twice (first on line {first[name]})",
                             path=path, line=number)
        first[name] = number
        params.append(FileParam(name, value, number))
    return tuple(params)


def read_params(path: str | os.PathLike[str]) -> tuple[FileParam, ...]:
    """``parse_params`` of a file (any suffix: both tools read both); InputError naming the
    file when it cannot be read, is not UTF-8 (with the line) or holds no parameter."""
    where = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise InputError(f"cannot read: {err.strerror or err}", path=where) from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise InputError("not UTF-8 text", path=where, line=line) from None
    params = parse_params(text, path=where)
    if not params:
        raise InputError("no parameter lines (NAME VALUE or NAME,VALUE)", path=where)
    return params


def _float32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def _shortest(value: float) -> str:
    """The shortest positional decimal that reads back as the same float32."""
    return str(np.format_float_positional(np.float32(value), unique=True, trim="-"))


def format_value(value: int | float, fmt: ParamFormat) -> str:
    """A value as the format's writer prints it.

    ``param`` (Mission Planner): integers as integers, floats as the shortest decimal of
    their float32 (``0.1``, ``1000``), which Mission Planner's ``float.ToString()`` gives.
    ``parm`` (MAVProxy): ``%f``, MAVProxy's own, unless 6 decimals would change the float32
    (``INS_GYROFFS_X`` 2.34e-05 prints as ``0.000023``): then the shortest exact decimal,
    which MAVProxy reads the same way.
    """
    if fmt == "param":
        return str(value) if isinstance(value, int) else _shortest(value)
    text = f"{value:f}"
    if isinstance(value, int) or _float32(float(text)) == _float32(value):
        return text
    return _shortest(value)


def format_params(values: Mapping[str, int | float], fmt: ParamFormat) -> str:
    """A whole file, sorted by name: ``%-16.16s VALUE`` lines with LF (MAVProxy) or
    ``NAME,VALUE`` lines with CRLF (Mission Planner's ``StreamWriter.WriteLine`` on
    Windows)."""
    if fmt == "parm":
        return "".join(f"{name:<16.16} {format_value(values[name], fmt)}\n"
                       for name in sorted(values))
    return "".join(f"{name},{format_value(values[name], fmt)}\r\n" for name in sorted(values))


def save_params(path: str | os.PathLike[str], values: Mapping[str, int | float]) -> None:
    """Write ``values`` atomically in the format the suffix names (``file_format``); the
    old file stays whole if anything fails (``write_text_atomic``)."""
    write_text_atomic(path, format_params(values, file_format(path)))
