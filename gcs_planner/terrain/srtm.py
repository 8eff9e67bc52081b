"""SRTM ``.hgt`` tiles (SRTM1, SRTM3, plain or zipped): one reader and one writer."""

from __future__ import annotations

import os
import re
import zipfile
import zlib
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gcs_planner.errors import InputError
from gcs_planner.fileio import write_bytes_atomic
from gcs_planner.terrain.dem import Dem, tile_name

__all__ = ["HGT_SIZES", "VOID", "parse_hgt_name", "read_hgt", "hgt_bytes", "write_hgt"]

VOID = -32768
"""Void marker of SRTM tiles."""

HGT_SIZES = {1201: "SRTM3 (3 arc-second)", 3601: "SRTM1 (1 arc-second)"}
"""Posts per side -> resolution label. The side spans exactly one degree (NOTES 1.1)."""

_NAME = re.compile(r"([NS])(\d{2})([EW])(\d{3})", re.IGNORECASE)


def parse_hgt_name(name: str, *, path: str | os.PathLike[str] | None = None) -> tuple[int, int]:
    """(lat, lon) of the south-west post from a tile name such as ``N44W072.hgt``.

    ``path`` is the file named in the error (default: ``name``).

    Raises
    ------
    InputError
        If the name does not start with ``[NS]dd[EW]ddd`` or is off the globe.
    """
    stem = Path(name).name.split(".")[0]
    m = _NAME.fullmatch(stem)
    if m is None:
        raise InputError(
            "SRTM tile name must be like N44W072.hgt (south-west corner), got "
            f"{Path(name).name!r}",
            path=path if path is not None else name,
        )
    lat = int(m.group(2)) * (1 if m.group(1).upper() == "N" else -1)
    lon = int(m.group(4)) * (1 if m.group(3).upper() == "E" else -1)
    if not (-90 <= lat < 90 and -180 <= lon < 180):
        raise InputError(
            f"tile name {stem!r} is off the globe", path=path if path is not None else name
        )
    return lat, lon


def _read_payload(path: Path) -> tuple[bytes, str]:
    """Raw bytes of the tile and the name that georeferences it (the member's, if zipped)."""
    if path.name.lower().endswith(".zip"):
        try:
            with zipfile.ZipFile(path) as archive:
                members = [n for n in archive.namelist() if n.lower().endswith(".hgt")]
                if len(members) != 1:
                    raise InputError(
                        f"zip must hold exactly one .hgt file, found {len(members)}", path=path
                    )
                # Size from the directory first: a wrong one is refused before inflating it.
                _side(archive.getinfo(members[0]).file_size, path)
                return archive.read(members[0]), Path(members[0]).name
        except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as err:
            raise InputError(f"cannot read zip archive: {err}", path=path) from None
        except (NotImplementedError, RuntimeError) as err:  # unknown method, encrypted member
            raise InputError(f"cannot unpack zip archive: {err}", path=path) from None
    try:
        return path.read_bytes(), path.name
    except OSError as err:
        raise InputError(f"cannot read file: {err.strerror or err}", path=path) from None


def _side(n_bytes: int, path: Path) -> int:
    for side in HGT_SIZES:
        if n_bytes == 2 * side * side:
            return side
    expected = ", ".join(f"{2 * s * s} ({s}x{s})" for s in HGT_SIZES)
    raise InputError(
        f"not an SRTM tile: {n_bytes} bytes, expected {expected}; truncated or not .hgt?",
        path=path,
    )


def read_hgt(path: str | os.PathLike[str]) -> Dem:
    """Load an SRTM ``.hgt`` or ``.hgt.zip`` tile as a :class:`Dem`.

    The name gives the south-west post; rows run north to south; big-endian int16 metres
    above the EGM96 geoid; -32768 becomes NaN.

    Raises
    ------
    InputError
        If the name is not an SRTM tile name, or the size is not 1201^2 or 3601^2 samples.
    """
    p = Path(path)
    payload, name = _read_payload(p)
    lat_sw, lon_sw = parse_hgt_name(name, path=p)
    side = _side(len(payload), p)
    raw = np.frombuffer(payload, dtype=">i2").reshape(side, side)
    heights = raw.astype(np.float64)
    heights[raw == VOID] = np.nan
    step = 1.0 / (side - 1)
    return Dem(
        heights,
        lat0=lat_sw + 1.0,
        lon0=float(lon_sw),
        dlat=step,
        dlon=step,
        source=str(p),
        resolution=HGT_SIZES[side],
        vertical_datum="EGM96 geoid (SRTM)",
    )


def hgt_bytes(heights: NDArray[np.floating] | NDArray[np.integer]) -> bytes:
    """Encode a (n, n) grid, rows north to south, as ``.hgt`` bytes (NaN -> -32768).

    Raises ``ValueError`` if the side is not a known SRTM size or a height does not fit int16.
    """
    h = np.asarray(heights, dtype=np.float64)
    if h.ndim != 2 or h.shape[0] != h.shape[1] or h.shape[0] not in HGT_SIZES:
        raise ValueError(f"an .hgt grid must be 1201x1201 or 3601x3601, got {h.shape}")
    finite = h[np.isfinite(h)]
    if finite.size and (finite.min() <= VOID or finite.max() > 32767):
        raise ValueError("heights must lie in -32767..32767 m to fit an .hgt tile")
    out = np.where(np.isnan(h), VOID, np.rint(h)).astype(">i2")
    return out.tobytes()


def write_hgt(
    heights: NDArray[np.floating] | NDArray[np.integer],
    folder: str | os.PathLike[str],
    lat_sw: int,
    lon_sw: int,
) -> Path:
    """Write ``heights`` as ``<folder>/N..E...hgt`` for the cell with south-west post (lat, lon).

    Returns the path written (atomically).
    """
    target = Path(folder) / f"{tile_name(lat_sw, lon_sw)}.hgt"
    write_bytes_atomic(target, hgt_bytes(heights))
    return target
