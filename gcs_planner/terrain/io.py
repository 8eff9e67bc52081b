"""Load any supported DEM file, or a folder of tiles, by its name."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TypeVar

from gcs_planner.errors import InputError
from gcs_planner.terrain.dem import Dem, TileSet, tile_name
from gcs_planner.terrain.geotiff import read_geotiff
from gcs_planner.terrain.npz import read_npz
from gcs_planner.terrain.projected import ProjectedDem
from gcs_planner.terrain.srtm import read_hgt

__all__ = ["SUFFIXES", "DemRules", "load_dem", "load_tiles", "is_dem_file", "apply_rules"]

D = TypeVar("D", Dem, ProjectedDem)


@dataclass(frozen=True, slots=True)
class DemRules:
    """What a request's ``[terrain]`` says about the DEM's heights (``request.py``).

    ``vertical``: the datum of heights whose file states none (``terrain.vertical``:
    ``vertical.parse_vertical``), None: as the file says, else EGM96 assumed; ``fill``:
    fill NODATA holes (``nodata = "fill"``, ``nodata.fill_dem``) ``fill_margin_m`` above
    their highest rim; ``fallback``: a second DEM whose heights NODATA posts take.
    With ``convert`` False heights stay in the file's datum (``terrain info``/``height``).
    """

    vertical: str | None = None
    fill: bool = False
    fill_margin_m: float | None = None
    fallback: Path | None = None
    convert: bool = True

_READERS: dict[str, Callable[[Path], Dem | ProjectedDem]] = {
    ".hgt": read_hgt,
    ".hgt.zip": read_hgt,
    ".tif": read_geotiff,
    ".tiff": read_geotiff,
    ".npz": read_npz,
}
SUFFIXES = tuple(_READERS)
"""File endings ``load_dem`` understands (case-insensitive)."""


def _suffix(path: Path) -> str | None:
    name = path.name.lower()
    # Longest first, so ".hgt.zip" wins over a bare ".zip".
    for suffix in sorted(_READERS, key=len, reverse=True):
        if name.endswith(suffix):
            return suffix
    return None


def is_dem_file(path: str | os.PathLike[str]) -> bool:
    """True if ``path`` is a file whose name ``load_dem`` would read."""
    p = Path(path)
    return p.is_file() and _suffix(p) is not None


def _load_file(path: Path) -> Dem | ProjectedDem:
    suffix = _suffix(path)
    if suffix is None:
        raise InputError(f"unknown DEM format; expected one of {', '.join(SUFFIXES)}", path=path)
    return _READERS[suffix](path)


def _cell(dem: Dem) -> tuple[int, int]:
    return TileSet((dem,)).keys[0]  # the cell TileSet files the tile under


def load_tiles(paths: Iterable[str | os.PathLike[str]]) -> TileSet:
    """Load several tile files (lat/lon DEMs, not projected ones) as one :class:`TileSet`.

    One tile per 1-degree cell: two files for one cell (``N43E006.hgt`` beside
    ``N43E006.tiff``, or any two DEMs centred in the same cell) are refused naming both, as
    nothing says which the user meant to fly on (they may differ in source, resolution or
    datum); move one of them out.

    Raises
    ------
    InputError
        If a file cannot be read, none is given, or two tiles cover the same 1-degree cell.
    """
    files = [Path(p) for p in paths]
    dems: list[Dem] = []
    for file in files:
        dem = _load_file(file)
        if isinstance(dem, ProjectedDem):  # tiles are filed by 1-degree cell, on lat/lon posts
            raise InputError(f"a projected DEM ({dem.describe_crs()}) cannot be a tile of a "
                             "folder or list yet; give this file on its own", path=file)
        dems.append(dem)
    if not dems:
        raise InputError("no DEM tiles given")
    seen: dict[tuple[int, int], Path] = {}
    for file, dem in zip(files, dems, strict=True):  # name files: a .npz keeps its own source
        cell = _cell(dem)
        if cell in seen:
            raise InputError(f"covers cell {tile_name(*cell)}, as does {seen[cell]}; keep one "
                             "tile per 1-degree cell (move one of them out)", path=file)
        seen[cell] = file
    return TileSet(tuple(dems))


def load_dem(path: str | os.PathLike[str], rules: DemRules | None = None
             ) -> Dem | ProjectedDem | TileSet:
    """Read a DEM file (``.hgt``, ``.hgt.zip``, ``.tif``/``.tiff``, ``.npz``) or a folder.

    A DEM on lat/lon posts (SRTM, EPSG:4326 GeoTIFF, ``.npz``) is a :class:`Dem`; a GeoTIFF in
    a projected CRS (UTM, national grids, LAEA, user-defined) is a :class:`ProjectedDem` kept
    on its own grid's posts, never resampled.

    A folder becomes a :class:`TileSet` of every DEM file directly inside it (sorted by name),
    one tile per 1-degree cell (see :func:`load_tiles`).

    With ``rules`` (a request's ``[terrain]``), :func:`apply_rules` converts the heights to
    EGM96 (ArduPilot's AMSL) and fills NODATA as asked; without, the file's heights as read.

    Raises
    ------
    InputError
        If the path does not exist, the format is unknown, a file is bad, or a folder holds no
        DEM file, two tiles for the same cell, or a projected DEM; and as ``apply_rules``.
    """
    p = Path(path)
    if p.is_dir():
        files = sorted(f for f in p.iterdir() if is_dem_file(f))
        if not files:
            raise InputError(f"no DEM files ({', '.join(SUFFIXES)}) in folder", path=p)
        terrain: Dem | ProjectedDem | TileSet = load_tiles(files)
    elif not p.exists():
        raise InputError("no such file", path=p)
    else:
        terrain = _load_file(p)
    return terrain if rules is None else apply_rules(terrain, rules)


def apply_rules(terrain: Dem | ProjectedDem | TileSet, rules: DemRules
                ) -> Dem | ProjectedDem | TileSet:
    """``terrain`` (each tile of a set) in EGM96 heights (``vertical.to_amsl``; the file's
    datum, else ``rules.vertical``), its NODATA posts given the fallback DEM's heights (in
    EGM96 too), then, with ``rules.fill``, the remaining holes filled (``nodata.fill_dem``).

    Raises
    ------
    InputError
        Naming the key: a bad ``vertical``, one contradicting the file, a missing PROJ grid
        (named, with how to install it), a fallback file that cannot be read.
    """
    from gcs_planner.terrain.vertical import parse_vertical

    try:
        requested = None if rules.vertical is None else parse_vertical(rules.vertical)
    except ValueError as err:
        raise InputError(str(err), field="terrain.vertical") from None
    other = None
    if rules.fallback is not None:
        if not rules.fallback.exists():
            raise InputError("fallback DEM file or folder not found", path=rules.fallback,
                             field="terrain.fallback")
        other = load_dem(rules.fallback, DemRules(convert=rules.convert))

    def one(dem: D) -> D:
        from gcs_planner.terrain import nodata
        from gcs_planner.terrain.vertical import to_amsl

        if rules.convert:
            dem = to_amsl(dem, requested)
        if other is not None:
            dem = nodata.with_fallback(dem, other)
        if rules.fill:
            margin = (nodata.DEFAULT_FILL_MARGIN_M if rules.fill_margin_m is None
                      else rules.fill_margin_m)
            dem = nodata.fill_dem(dem, margin)
        return dem

    if isinstance(terrain, TileSet):
        return TileSet(tuple(one(tile) for tile in terrain.tiles))
    if isinstance(terrain, ProjectedDem):
        return one(terrain)
    return one(terrain)
