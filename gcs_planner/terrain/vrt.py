"""GDAL VRT mosaics (``.vrt`` XML), as ``gdalbuildvrt`` writes them, read without GDAL.

A ``VRTDataset`` of one ``VRTRasterBand`` whose ``SimpleSource``/``ComplexSource`` elements
place GeoTIFF or ``.hgt`` files (read by our own readers) at the mosaic's resolution, with
whole-pixel ``SrcRect``/``DstRect``: the result is one DEM on the VRT's lattice
(``mosaic``: its seam rule, the higher known height where sources overlap, not GDAL's
last-source-wins). Each source is placed by its own georeference, which must land on the
VRT's lattice and agree with its ``DstRect``; only the posts inside the ``DstRect`` count.

Anything that would change heights or posts (resampling, scaling, lookup tables, kernel
filters, derived bands, warped datasets, several bands) is refused naming the element:
a DEM made up by rules this reader does not follow must not be flown on.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gcs_planner.errors import InputError
from gcs_planner.terrain.dem import Bounds, Dem
from gcs_planner.terrain.mosaic import (
    Extent,
    LatLonMosaic,
    Lattice,
    Piece,
    ProjectedMosaic,
    assemble,
    build,
    check_on_lattice,
    lattice_of,
    window_of,
)
from gcs_planner.terrain.projected import ProjectedDem

__all__ = ["read_vrt", "vrt_posts", "SourceReader"]

SourceReader = Callable[[Path, Bounds | None], Dem | ProjectedDem]
"""Reads one source file (only around the lat/lon box, when given)."""

# The elements each level may hold: what this reader follows, and what carries no heights
# or posts (metadata, overviews, statistics), skipped.
_SKIPPED = ("Metadata", "Description", "Histograms", "CategoryNames", "ColorInterp")
_ALLOWED = {
    "VRTDataset": {"SRS", "GeoTransform", "VRTRasterBand", "Metadata", "BlockXSize",
                   "BlockYSize", "OverviewList"},
    "VRTRasterBand": {"NoDataValue", "SimpleSource", "ComplexSource", "Offset", "Scale",
                      "UnitType", *_SKIPPED},
    "source": {"SourceFilename", "SourceBand", "SourceProperties", "SrcRect", "DstRect",
               "NODATA", "UseMaskBand", "ScaleOffset", "ScaleRatio"},
}
_SOURCES = ("SimpleSource", "ComplexSource")
_METRES = {"", "m", "metre", "meter", "metres", "meters"}


@dataclass(frozen=True, slots=True)
class _Rect:
    x: int
    y: int
    width: int
    height: int


@dataclass(frozen=True, slots=True)
class _Source:
    file: Path
    src: _Rect | None
    dst: _Rect | None
    nodata: float | None
    element: str


def _refuse(path: Path, what: str) -> InputError:
    return InputError(f"VRT {what}, which this reader does not follow (it reads sources at "
                      "the mosaic's resolution, unscaled); build the VRT with plain "
                      "gdalbuildvrt, or convert it: gdal_translate in.vrt out.tif", path=path)


def _number(text: str | None, path: Path, what: str) -> float:
    try:
        value = float((text or "").strip())
    except ValueError:
        raise InputError(f"{what}: not a number: {text!r}", path=path) from None
    if not math.isfinite(value) and "nodata" not in what.lower():
        raise InputError(f"{what}: not a finite number: {text!r}", path=path)
    return value


def _whole(value: float, path: Path, what: str) -> int:
    if abs(value - round(value)) > 1e-6:
        raise _refuse(path, f"{what} {value:g} is not a whole pixel (a resampled placement)")
    return round(value)


def _rect(el: ET.Element, tag: str, path: Path, where: str) -> _Rect | None:
    node = el.find(tag)
    if node is None:
        return None
    vals = [_number(node.get(k), path, f"{where} {tag} {k}")
            for k in ("xOff", "yOff", "xSize", "ySize")]
    x, y, w, h = (_whole(v, path, f"{where} {tag}") for v in vals)
    if w <= 0 or h <= 0:
        raise InputError(f"{where} {tag} is empty ({w} x {h} pixels)", path=path)
    return _Rect(x, y, w, h)


def _check_children(el: ET.Element, path: Path, where: str, level: str) -> None:
    for child in el:
        tag = child.tag if isinstance(child.tag, str) else ""
        if tag not in _ALLOWED[level]:
            raise _refuse(path, f"element <{tag}> in <{where}>")


def _neutral(el: ET.Element, tag: str, neutral: float, path: Path, where: str) -> None:
    node = el.find(tag)
    if node is not None and _number(node.text, path, f"{where} {tag}") != neutral:
        raise _refuse(path, f"<{tag}>{(node.text or '').strip()}</{tag}> in <{where}> "
                      "(scaled heights)")


def _source(el: ET.Element, path: Path, index: int) -> _Source:
    where = f"{el.tag} {index}"
    _check_children(el, path, where, "source")
    for tag in ("ScaleOffset", "ScaleRatio"):
        _neutral(el, tag, 0.0 if tag == "ScaleOffset" else 1.0, path, where)
    mask = el.find("UseMaskBand")
    if mask is not None and (mask.text or "").strip().lower() in {"true", "1", "yes"}:
        raise _refuse(path, f"<UseMaskBand> in <{where}>")
    name = el.find("SourceFilename")
    if name is None or not (name.text or "").strip():
        raise InputError(f"<{where}> has no <SourceFilename>", path=path)
    text = (name.text or "").strip()
    if text.startswith("/vsi") or "://" in text:
        raise _refuse(path, f"source {text!r} (GDAL virtual file systems)")
    file = Path(text)
    if name.get("relativeToVRT", "0").strip() == "1" or not file.is_absolute():
        file = path.parent / file  # relativeToVRT="0" with a relative name: GDAL's cwd;
        # the VRT's folder is where gdalbuildvrt users keep the tiles, and a wrong guess
        # fails as a missing file, never as other ground
    band = el.find("SourceBand")
    if band is not None and (band.text or "").strip() not in {"1", ""}:
        raise _refuse(path, f"<SourceBand>{(band.text or '').strip()}</SourceBand> in "
                      f"<{where}> (only band 1 of a source is read)")
    src, dst = _rect(el, "SrcRect", path, where), _rect(el, "DstRect", path, where)
    if src is not None and dst is not None and (src.width, src.height) != (dst.width,
                                                                            dst.height):
        raise _refuse(path, f"resampling in <{where}> (SrcRect {src.width} x {src.height} "
                      f"to DstRect {dst.width} x {dst.height} pixels)")
    nd = el.find("NODATA")
    nodata = None if nd is None else _number(nd.text, path, f"{where} NODATA")
    return _Source(file, src, dst, nodata, where)


@dataclass(frozen=True, slots=True)
class _Vrt:
    lattice: Lattice
    rows: int
    cols: int
    nodata: float | None
    sources: tuple[_Source, ...]


def _crs(text: str, path: Path) -> Any:
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        crs = CRS.from_user_input(text.strip())
    except CRSError as err:
        raise InputError(f"VRT <SRS> not understood: {str(err).splitlines()[0][:160]}",
                         path=path) from None
    if crs.is_projected:
        return crs
    if crs.is_geographic and crs.equals(CRS.from_epsg(4326), ignore_axis_order=True):
        return None
    raise InputError(f"VRT <SRS> is {crs.name}: a DEM's CRS must be EPSG:4326 or projected",
                     path=path)


def _parse(path: Path) -> _Vrt:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise InputError(f"not a valid VRT (XML): {err}", path=path) from None
    except OSError as err:
        raise InputError(f"cannot read file: {err.strerror or err}", path=path) from None
    if root.tag != "VRTDataset":
        raise InputError(f"not a GDAL VRT: the root element is <{root.tag}>", path=path)
    if root.get("subClass"):
        raise _refuse(path, f"<VRTDataset subClass={root.get('subClass')!r}>")
    _check_children(root, path, "VRTDataset", "VRTDataset")
    cols = _whole(_number(root.get("rasterXSize"), path, "VRTDataset rasterXSize"), path,
                  "rasterXSize")
    rows = _whole(_number(root.get("rasterYSize"), path, "VRTDataset rasterYSize"), path,
                  "rasterYSize")
    if rows < 2 or cols < 2:
        raise InputError(f"VRT raster is {rows} x {cols} pixels; a DEM needs at least 2 x 2",
                         path=path)
    srs, gt = root.find("SRS"), root.find("GeoTransform")
    if srs is None or not (srs.text or "").strip():
        raise InputError("VRT has no <SRS>: the mosaic's CRS is not stated", path=path)
    if gt is None:
        raise InputError("VRT has no <GeoTransform>: the mosaic is not georeferenced",
                         path=path)
    terms = [_number(t, path, "GeoTransform") for t in (gt.text or "").split(",")]
    if len(terms) != 6:
        raise InputError(f"VRT <GeoTransform> has {len(terms)} terms, expected 6", path=path)
    if terms[2] != 0.0 or terms[4] != 0.0 or terms[1] <= 0.0 or terms[5] >= 0.0:
        raise _refuse(path, f"<GeoTransform> {', '.join(f'{t:g}' for t in terms)} "
                      "(rotated or not north-up)")
    dx, dy = terms[1], -terms[5]
    lattice = Lattice(terms[0] + 0.5 * dx, terms[3] - 0.5 * dy, dx, dy, _crs(srs.text or "",
                                                                             path))
    bands = root.findall("VRTRasterBand")
    if len(bands) != 1:
        raise _refuse(path, f"{len(bands)} <VRTRasterBand> elements (a DEM has one band)")
    band = bands[0]
    if band.get("subClass"):
        raise _refuse(path, f"<VRTRasterBand subClass={band.get('subClass')!r}> (a derived "
                      "band)")
    _check_children(band, path, "VRTRasterBand", "VRTRasterBand")
    _neutral(band, "Offset", 0.0, path, "VRTRasterBand")
    _neutral(band, "Scale", 1.0, path, "VRTRasterBand")
    unit = band.find("UnitType")
    if unit is not None and (unit.text or "").strip().lower() not in _METRES:
        raise _refuse(path, f"<UnitType>{(unit.text or '').strip()}</UnitType> (heights not in "
                      "metres)")
    nd = band.find("NoDataValue")
    nodata = None if nd is None else _number(nd.text, path, "VRTRasterBand NoDataValue")
    sources = tuple(_source(el, path, i) for i, el in
                    enumerate((el for el in band if el.tag in _SOURCES), start=1))
    if not sources:
        raise InputError("VRT band has no <SimpleSource> or <ComplexSource>", path=path)
    return _Vrt(lattice, rows, cols, nodata, sources)


def vrt_posts(path: Path) -> int:
    """Posts of the VRT's raster (its ``rasterXSize`` x ``rasterYSize``); 0 if unreadable."""
    try:
        root = ET.parse(path).getroot()
        return int(root.get("rasterXSize", "0")) * int(root.get("rasterYSize", "0"))
    except (ET.ParseError, OSError, ValueError):
        return 0


def _voids(heights: np.ndarray, values: tuple[float | None, ...]) -> np.ndarray:
    """``heights`` with posts equal to a NODATA value (as stored, float32 too) as NaN."""
    out = np.array(heights, dtype=np.float64)
    for v in values:
        if v is None:
            continue
        if math.isnan(v):
            continue  # NaN is void already
        out[(out == v) | (out == float(np.float32(v)))] = np.nan
    return out


def _clip(piece: Piece, dst: _Rect | None) -> Piece:
    """Only the posts of ``piece`` inside ``dst`` (NaN and not given elsewhere is done by
    cutting the array to the rectangle)."""
    if dst is None:
        return piece
    r0, c0 = max(piece.row, dst.y), max(piece.col, dst.x)
    r1 = min(piece.row + piece.heights.shape[0], dst.y + dst.height)
    c1 = min(piece.col + piece.heights.shape[1], dst.x + dst.width)
    if r1 <= r0 or c1 <= c0:
        return Piece(piece.heights[:0, :0], dst.y, dst.x, piece.name)
    return Piece(piece.heights[r0 - piece.row:r1 - piece.row, c0 - piece.col:c1 - piece.col],
                 r0, c0, piece.name)


def _hits(extent: Extent, dst: _Rect | None) -> bool:
    if dst is None:
        return True
    top, left, rows, cols = extent
    return (dst.y < top + rows and dst.y + dst.height > top and dst.x < left + cols
            and dst.x + dst.width > left)


def read_vrt(path: Path, read_source: SourceReader, *, window: Bounds | None = None
             ) -> LatLonMosaic | ProjectedMosaic:
    """The DEM of a GDAL VRT mosaic (module docstring); with ``window``, only its posts
    covering that lat/lon box (sources outside it are not opened, the others read in the
    box: ``read_source``).

    Raises
    ------
    InputError
        Naming the VRT and, where it applies, the source: invalid XML, an unsupported
        element (named), a missing or unreadable source, a source in another CRS, of
        another resolution, off the VRT's lattice, or disagreeing with its ``DstRect``.
    """
    vrt = _parse(path)
    extent = window_of((0, 0, vrt.rows, vrt.cols), vrt.lattice, window)
    pieces: list[Piece] = []
    names: list[str] = []
    template: Dem | ProjectedDem | None = None
    for s in vrt.sources:
        if not _hits(extent, s.dst):
            continue
        if not s.file.is_file():
            raise InputError(f"VRT source {s.file} ({s.element}) not found", path=path)
        try:
            dem = read_source(s.file, window)
        except InputError as err:  # the source's own error, and which VRT named it
            raise InputError(f"{err} (source of {path.name})", path=None) from None
        name = str(s.file)
        row, col = check_on_lattice(vrt.lattice, path.name, lattice_of(dem), name)
        full = window is None
        if full and s.src is not None and s.dst is not None and (
                row, col) != (s.dst.y - s.src.y, s.dst.x - s.src.x):
            raise InputError(f"its georeference places it at pixel ({col}, {row}) of "
                             f"{path.name}, whose {s.element} DstRect/SrcRect say "
                             f"({s.dst.x - s.src.x}, {s.dst.y - s.src.y})", path=name)
        heights = _voids(dem.heights, (vrt.nodata, s.nodata))
        pieces.append(_clip(Piece(heights, row, col, name), s.dst))
        names.append(name)
        if template is None:
            template = dem
        elif dem.vertical_datum != template.vertical_datum:
            raise InputError(f"vertical datum {dem.vertical_datum!r} differs from "
                             f"{template.vertical_datum!r} of {names[0]}: sources of one "
                             "mosaic must share one datum", path=name)
    if template is None:  # the window misses every source: the nearest posts, all unknown
        heights = np.full((extent[2], extent[3]), np.nan)
        covered = np.zeros(heights.shape, dtype=bool)
        return _empty(heights, covered, vrt, extent, path)
    heights, covered = assemble(pieces, extent, where=str(path))
    return build(heights, covered, vrt.lattice, extent[0], extent[1], template=template,
                 source=str(path), names=names, note=f" (VRT {path.name})")


def _empty(heights: np.ndarray, covered: np.ndarray, vrt: _Vrt, extent: Extent, path: Path
           ) -> LatLonMosaic | ProjectedMosaic:
    lat = vrt.lattice
    x0, y0 = lat.x0 + extent[1] * lat.dx, lat.y0 - extent[0] * lat.dy
    label = f"VRT {path.name}, window off every source"
    heights.setflags(write=False)
    if lat.crs is None:
        return LatLonMosaic(heights, lat0=y0, lon0=x0, dlat=lat.dy, dlon=lat.dx,
                            source=str(path), resolution=label, covered=covered)
    return ProjectedMosaic(heights, x0=x0, y0=y0, dx=lat.dx, dy=lat.dy, crs=lat.crs,
                           source=str(path), resolution=label, covered=covered)
