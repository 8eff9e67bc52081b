"""The GeoKeys of a GeoTIFF (OGC 19-008r4): its GeoKeyDirectoryTag with the double and ASCII
parameter tags decoded into ``GeoKeys`` (and encoded back, for writing and tests), the model
type read cheaply, and GDAL's/ESRI's WKT found in the tags. What PROJ makes of them is
``geokeys``'s (the CRS).

Nothing here loads pyproj.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gcs_planner.errors import InputError

__all__ = ["GeoKeys", "GeoKeyValue", "parse_geokeys", "encode_geokeys", "key_name",
           "model_type", "wkt_in_tags", "USER_DEFINED", "MODEL_PROJECTED", "MODEL_GEOGRAPHIC"]

GeoKeyValue = int | float | tuple[float, ...] | str
USER_DEFINED, MODEL_PROJECTED, MODEL_GEOGRAPHIC = 32767, 1, 2
_DIRECTORY, _DOUBLES, _ASCII = 34735, 34736, 34737
_TAG_NAMES = {_DIRECTORY: "GeoKeyDirectoryTag", _DOUBLES: "GeoDoubleParamsTag",
              _ASCII: "GeoAsciiParamsTag"}
_WKT_START = re.compile(r"(PROJCS|PROJCRS|COMPD_CS|COMPOUNDCRS)\[")


def key_name(key: int) -> str:
    """'ProjCoordTransGeoKey (3075)': a key by its name and number, for messages."""
    from tifffile import TIFF

    try:
        return f"{TIFF.GEO_KEYS(key).name} ({key})"
    except ValueError:
        return f"GeoKey {key}"


@dataclass(frozen=True, slots=True)
class GeoKeys:
    """The GeoKeys of one GeoTIFF, by key number; ``path`` names the file in errors."""

    values: Mapping[int, GeoKeyValue]
    path: Path

    def error(self, message: str) -> InputError:
        return InputError(message, path=self.path)

    def code(self, key: int) -> int | None:
        """A SHORT-valued key (a code), None when absent."""
        value = self.values.get(key)
        if value is None or isinstance(value, int):
            return value
        raise self.error(f"{key_name(key)} should be a code (SHORT), got {value!r}")

    def number(self, key: int) -> float | None:
        """A DOUBLE-valued key, None when absent."""
        value = self.values.get(key)
        if value is None or isinstance(value, int | float):
            return None if value is None else float(value)
        raise self.error(f"{key_name(key)} should be one number (DOUBLE), got {value!r}")

    def text(self, key: int) -> str | None:
        value = self.values.get(key)
        return value if isinstance(value, str) else None

    def first(self, keys: Sequence[int]) -> tuple[int, float] | None:
        """The first of ``keys`` present, with its value."""
        for key in keys:
            value = self.number(key)
            if value is not None:
                return key, value
        return None


def model_type(directory: Sequence[int] | None) -> int | None:
    """GTModelTypeGeoKey straight from the directory (cheap: no other key is resolved)."""
    if directory is None or len(directory) < 4:
        return None
    for i in range(4, min(len(directory), 4 + 4 * int(directory[3])) - 3, 4):
        if directory[i] == 1024 and directory[i + 1] == 0:
            return int(directory[i + 3])
    return None


def parse_geokeys(directory: Sequence[int], doubles: Sequence[float] | None,
                  ascii: str | None, path: Path) -> GeoKeys:
    """Decode a GeoKeyDirectoryTag (34735) with its GeoDoubleParams (34736) and GeoAsciiParams
    (34737) into :class:`GeoKeys`.

    Raises
    ------
    InputError
        Naming the tag and key when the directory is not version 1, is shorter than it says,
        or a key points into a tag that is missing or too short.
    """
    d = [int(v) for v in directory]
    if len(d) < 4 or d[0] != 1:
        raise InputError(f"GeoKeyDirectoryTag (34735) starts {d[:4]}: not a version 1 key "
                         "directory", path=path)
    if len(d) < 4 + 4 * d[3]:
        raise InputError(f"GeoKeyDirectoryTag (34735) says {d[3]} keys but holds "
                         f"{(len(d) - 4) // 4}", path=path)
    stores: dict[int, Sequence[Any] | str | None] = {_DIRECTORY: d, _DOUBLES: doubles,
                                                     _ASCII: ascii}
    values: dict[int, GeoKeyValue] = {}
    for i in range(4, 4 + 4 * d[3], 4):
        key, where, count, offset = d[i:i + 4]
        if where == 0:
            values[key] = offset
            continue
        store = stores.get(where)
        if store is None:
            tag = _TAG_NAMES.get(where, f"tag {where}")
            raise InputError(f"{key_name(key)} refers to {tag} ({where}), which the file "
                             "does not have", path=path)
        if offset + count > len(store):
            raise InputError(f"{key_name(key)} points past the end of {_TAG_NAMES[where]} "
                             f"({where}): values {offset}..{offset + count} of {len(store)}",
                             path=path)
        part = store[offset:offset + count]
        if isinstance(part, str):
            values[key] = part.rstrip("|\x00").strip()
        elif where == _DIRECTORY:
            values[key] = int(part[0]) if count == 1 else tuple(float(v) for v in part)
        else:
            values[key] = float(part[0]) if count == 1 else tuple(float(v) for v in part)
    return GeoKeys(values, path)


def encode_geokeys(values: Mapping[int, GeoKeyValue]) -> tuple[list[int], list[float], str]:
    """The (34735 directory, 34736 doubles, 34737 ascii) tag values that hold ``values``:
    int -> SHORT in the directory, float/tuple -> doubles, str -> ascii ('|'-terminated)."""
    directory, ascii = [1, 1, 1, len(values)], ""
    doubles: list[float] = []
    for key in sorted(values):
        value = values[key]
        if isinstance(value, bool) or not isinstance(value, int | float | tuple | str):
            raise TypeError(f"GeoKey {key}: unsupported value {value!r}")
        if isinstance(value, int):
            directory += [key, 0, 1, value]
        elif isinstance(value, str):
            text = value + "|"
            directory += [key, _ASCII, len(text), len(ascii)]
            ascii += text
        else:
            numbers = (value,) if isinstance(value, float) else value
            directory += [key, _DOUBLES, len(numbers), len(doubles)]
            doubles += [float(v) for v in numbers]
    return directory, doubles, ascii


def wkt_in_tags(keys: GeoKeys, gdal_metadata: str | None) -> tuple[str, str] | None:
    """(WKT, where it was found): an ESRI PE string in a citation key, or a WKT item in GDAL's
    GDAL_METADATA (42112)."""
    import html

    for key in (3073, 1026):
        text = keys.text(key) or ""
        if "ESRI PE String = " in text:
            return text.split("ESRI PE String = ", 1)[1], f"the ESRI PE string in {key_name(key)}"
    for item in re.findall(r"<Item[^>]*>(.*?)</Item>", gdal_metadata or "", flags=re.S):
        text = html.unescape(item).strip()
        if _WKT_START.match(text):
            return text, "the WKT in GDAL_METADATA (42112)"
    return None
