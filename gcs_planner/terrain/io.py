"""Load any supported DEM file, a folder of tiles, or a list of them, by name: one loader.

Several lat/lon tiles (SRTM, EPSG:4326 GeoTIFF) become a ``TileSet``, one tile per 1-degree
cell; several projected GeoTIFF tiles on one lattice become one ``mosaic.ProjectedMosaic``;
a GDAL ``.vrt`` mosaic is read by ``vrt``. The seam rules are those modules' docstrings'.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TypeVar

import numpy as np

from gcs_planner.errors import InputError
from gcs_planner.terrain.dem import Bounds, Dem, TileSet, tile_name
from gcs_planner.terrain.gdal_reader import GDAL_SUFFIXES, read_gdal, read_tiff
from gcs_planner.terrain.geotiff import read_geotiff
from gcs_planner.terrain.mosaic import LatLonMosaic, ProjectedMosaic, mosaic
from gcs_planner.terrain.npz import read_npz
from gcs_planner.terrain.projected import ProjectedDem
from gcs_planner.terrain.srtm import read_hgt
from gcs_planner.terrain.vrt import read_vrt

__all__ = ["SUFFIXES", "DemFiles", "DemPaths", "DemRules", "load_dem", "load_tiles", "is_dem_file",
           "apply_rules", "dem_paths", "modified_ns", "windowed_posts"]

D = TypeVar("D", Dem, ProjectedDem)

DemPaths = str | os.PathLike[str] | Sequence[str | os.PathLike[str]]
"""What ``load_dem`` takes: a file or folder, or several (a list of tiles)."""


class DemFiles(tuple[Path, ...]):
    """Several DEM files or folders named as one DEM (``[terrain] dem = [...]``, a repeated
    ``--dem``): a tuple of paths that reads as a label where one path did (``name``,
    ``str``), e.g. ``a.tif + 3 more``."""

    __slots__ = ()

    @property
    def name(self) -> str:
        return f"{self[0].name} + {len(self) - 1} more" if len(self) > 1 else self[0].name

    def __str__(self) -> str:
        return ", ".join(str(p) for p in self)

    def resolve(self) -> DemFiles:
        """Every path made absolute, as ``Path.resolve``."""
        return DemFiles(p.resolve() for p in self)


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
    ".tif": read_tiff,  # our reader; GDAL (extra gdal) only for codecs it lacks
    ".tiff": read_tiff,
    ".npz": read_npz,
    ".vrt": lambda path: read_vrt(path, _read_source),
    **dict.fromkeys(GDAL_SUFFIXES, read_gdal),  # the optional gdal extra (rasterio)
}
_WINDOWED = (".tif", ".tiff", ".vrt")  # read only around a route when asked (``window``)
_SOURCE_SUFFIXES = (".tif", ".tiff", ".hgt", ".hgt.zip")  # what a VRT's sources may be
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


def _load_file(path: Path, window: Bounds | None = None) -> Dem | ProjectedDem:
    suffix = _suffix(path)
    if suffix is None:
        raise InputError(f"unknown DEM format; expected one of {', '.join(SUFFIXES)}", path=path)
    if window is not None and suffix in _WINDOWED:
        if suffix == ".vrt":
            return read_vrt(path, _read_source, window=window)
        return read_geotiff(path, window=window)
    return _READERS[suffix](path)


def _read_source(path: Path, window: Bounds | None) -> Dem | ProjectedDem:
    """One source of a VRT: a GeoTIFF or ``.hgt`` (not another VRT: no nesting)."""
    suffix = _suffix(path)
    if suffix not in _SOURCE_SUFFIXES:
        raise InputError(f"a VRT source must be one of {', '.join(_SOURCE_SUFFIXES)}",
                         path=path)
    return _load_file(path, window)


def _cell(dem: Dem) -> tuple[int, int]:
    return TileSet((dem,)).keys[0]  # the cell TileSet files the tile under


def load_tiles(paths: Iterable[str | os.PathLike[str]], *,
               dems: Sequence[Dem | ProjectedDem] | None = None) -> TileSet:
    """Load several tile files (lat/lon DEMs, not projected ones) as one :class:`TileSet`.

    One tile per 1-degree cell: two files for one cell (``N43E006.hgt`` beside
    ``N43E006.tiff``, or any two DEMs centred in the same cell) are refused naming both, as
    nothing says which the user meant to fly on (they may differ in source, resolution or
    datum); move one of them out. ``dems``: the files already read, in order.

    Raises
    ------
    InputError
        If a file cannot be read, none is given, or two tiles cover the same 1-degree cell.
    """
    files = [Path(p) for p in paths]
    tiles: list[Dem] = []
    for i, file in enumerate(files):
        dem = _load_file(file) if dems is None else dems[i]
        if isinstance(dem, ProjectedDem):  # tiles are filed by 1-degree cell, on lat/lon posts
            raise InputError(f"a projected DEM ({dem.describe_crs()}) cannot be a tile of a "
                             "set of lat/lon tiles; give projected tiles on their own",
                             path=file)
        tiles.append(dem)
    if not tiles:
        raise InputError("no DEM tiles given")
    seen: dict[tuple[int, int], Path] = {}
    for file, dem in zip(files, tiles, strict=True):  # name files: a .npz keeps its own source
        cell = _cell(dem)
        if cell in seen:
            raise InputError(f"covers cell {tile_name(*cell)}, as does {seen[cell]}; keep one "
                             "tile per 1-degree cell (move one of them out)", path=file)
        seen[cell] = file
    return TileSet(tuple(tiles))


def dem_paths(paths: DemPaths) -> list[Path]:
    """The paths of ``paths`` (one, or a sequence), as given (folders not yet expanded)."""
    if isinstance(paths, str | os.PathLike):
        return [Path(paths)]
    return [Path(p) for p in paths]


def windowed_posts(path: DemPaths) -> int:
    """Posts of the GeoTIFFs and VRTs of ``path`` (folders expanded), the rasters a read
    around the route (``load_dem``'s ``window``) would spare; 0 when there are none or a
    path cannot be read (``load_dem`` then names it)."""
    from gcs_planner.terrain.vrt import vrt_posts
    from gcs_planner.terrain.window import raster_posts

    try:
        files = [f for p in dem_paths(path) for f in _files(p)]
    except InputError:
        return 0
    total = 0
    for f in files:
        suffix = _suffix(f)
        if suffix in (".tif", ".tiff"):
            total += raster_posts(f)
        elif suffix == ".vrt":
            total += vrt_posts(f)
    return total


def modified_ns(path: DemPaths) -> int | None:
    """The latest modification time (ns) of the paths of ``path`` and the DEM files of its
    folders, to tell a DEM changed since it was loaded; None if one cannot be read."""
    try:
        stamps = [p.stat().st_mtime_ns for p in dem_paths(path)]
        stamps += [f.stat().st_mtime_ns for p in dem_paths(path) for f in _files(p)]
    except (OSError, InputError):
        return None
    return max(stamps) if stamps else None


def _files(path: Path) -> list[Path]:
    """A file as itself; a folder as the DEM files directly inside it, sorted by name (its
    ``.vrt`` files left out: they would repeat the tiles beside them; name one directly)."""
    if path.is_dir():
        files = sorted(f for f in path.iterdir()
                       if is_dem_file(f) and not f.name.lower().endswith(".vrt"))
        if not files:
            raise InputError(f"no DEM files ({', '.join(SUFFIXES)}) in folder", path=path)
        return files
    if not path.exists():
        raise InputError("no such file", path=path)
    return [path]


def _load_many(files: list[Path], window: Bounds | None) -> Dem | ProjectedDem | TileSet:
    """Several files as one terrain: lat/lon tiles as a ``TileSet``, projected ones as one
    ``ProjectedMosaic``; a mix is refused naming a file of each kind."""
    dems = [_load_file(f, window) for f in files]
    projected = [isinstance(d, ProjectedDem) for d in dems]
    if all(projected):
        names = [str(f) for f in files]
        return mosaic(dems, names, box=window,
                      source=None if len(files) > 1 else names[0])
    if any(projected):
        p, q = projected.index(True), projected.index(False)
        first = dems[p]
        described = first.describe_crs() if isinstance(first, ProjectedDem) else ""
        raise InputError(f"a projected DEM ({described}) cannot share a mosaic with "
                         f"lat/lon tiles such as {files[q]}; give one kind", path=files[p])
    if window is not None:  # TileSet tiles are whole 1-degree cells: read them whole
        return load_tiles(files)
    return load_tiles(files, dems=dems)


def load_dem(path: DemPaths, rules: DemRules | None = None, *,
             window: Bounds | None = None) -> Dem | ProjectedDem | TileSet:
    """Read a DEM file (``.hgt``, ``.hgt.zip``, ``.tif``/``.tiff``, ``.npz``, ``.vrt``), a
    folder, or a sequence of files and folders (a list of tiles), as one terrain.

    A DEM on lat/lon posts (SRTM, EPSG:4326 GeoTIFF, ``.npz``) is a :class:`Dem`; a GeoTIFF in
    a projected CRS (UTM, national grids, LAEA, user-defined) is a :class:`ProjectedDem` kept
    on its own grid's posts, never resampled. A GDAL VRT is one mosaic (``vrt.read_vrt``).

    Several files (a folder's DEM files, sorted by name, or a list): lat/lon tiles become a
    :class:`TileSet`, one tile per 1-degree cell (see :func:`load_tiles`); projected GeoTIFF
    tiles in one CRS on one lattice one :class:`mosaic.ProjectedMosaic`, assembled with exact
    seams (``mosaic``'s rule: the higher height where tiles share posts).

    ``window`` (a lat/lon box): only the posts around it are read from projected GeoTIFFs
    and VRTs, their strips or tiles on demand (``geotiff.read_geotiff``); a mosaic is
    assembled only there. Ground outside is off the DEM.

    With ``rules`` (a request's ``[terrain]``), :func:`apply_rules` converts the heights to
    EGM96 (ArduPilot's AMSL) and fills NODATA as asked; without, the file's heights as read.

    Raises
    ------
    InputError
        If a path does not exist, the format is unknown, a file is bad, or a folder holds no
        DEM file, two lat/lon tiles for the same cell, tiles of different kinds, CRSs or
        resolutions, or off one lattice (both files named); and as ``apply_rules``.
    """
    given = dem_paths(path)
    if not given:
        raise InputError("no DEM file given")
    files = [f for p in given for f in _files(p)]
    if len(files) > 1 or given[0].is_dir():
        terrain = _load_many(files, window)
    else:
        terrain = _load_file(files[0], window)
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
            dem = _covering(nodata.with_fallback(dem, other))
        if rules.fill:
            margin = (nodata.DEFAULT_FILL_MARGIN_M if rules.fill_margin_m is None
                      else rules.fill_margin_m)
            dem = _fill(dem, margin)
        return dem

    if isinstance(terrain, TileSet):
        return TileSet(tuple(one(tile) for tile in terrain.tiles))
    if isinstance(terrain, ProjectedDem):
        return one(terrain)
    return one(terrain)


def _covering(dem: D) -> D:
    """A mosaic whose gaps a fallback DEM gave heights: those posts are covered now."""
    if isinstance(dem, ProjectedMosaic | LatLonMosaic):
        known = ~np.isnan(dem.heights)
        if (known & ~dem.covered).any():
            return replace(dem, covered=dem.covered | known)
    return dem


def _fill(dem: D, margin_m: float) -> D:
    """``nodata.fill_dem``; on a mosaic, only the NODATA holes of its tiles: ground no tile
    (nor the fallback) gives stays unknown (it takes no part in a hole's rim either)."""
    from gcs_planner.terrain import nodata

    if not isinstance(dem, ProjectedMosaic | LatLonMosaic) or dem.covered.all():
        return nodata.fill_dem(dem, margin_m)
    gaps = replace(dem, heights=np.where(dem.covered, dem.heights, -np.inf))
    filled = nodata.fill_dem(gaps, margin_m)
    if filled is gaps:
        return dem
    heights = np.where(dem.covered & np.isfinite(filled.heights), filled.heights, np.nan)
    notes = [n.replace("-inf m", "unknown") for n in nodata.terrain_notes(filled)]
    return nodata._remember(replace(dem, heights=heights), notes)
