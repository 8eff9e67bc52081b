"""GeoTIFF DEMs through tifffile: a reader (EPSG:4326 or projected) and an EPSG:4326 writer."""

from __future__ import annotations

import importlib.util
import io
import logging
import math
import os
import re
import struct
import zlib
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import tifffile

from gcs_planner.errors import InputError
from gcs_planner.fileio import write_bytes_atomic
from gcs_planner.terrain.dem import Bounds, Dem
from gcs_planner.terrain.geokeys import (
    MODEL_PROJECTED,
    model_type,
    parse_geokeys,
    projected_crs,
    vertical_datum,
    vertical_unit_m,
    wkt_in_tags,
)
from gcs_planner.terrain.window import PixelWindow, raster_window, read_window

if TYPE_CHECKING:
    from gcs_planner.terrain.projected import ProjectedDem

__all__ = ["read_geotiff", "write_geotiff", "geotiff_bytes", "MAX_POSTS"]

# Codecs tifffile decodes without imagecodecs: none, PackBits, Deflate (both tag values).
_BUILTIN_CODECS = {1, 8, 32773, 32946}
_EPSG_WGS84, _DEGREE, _GEOGRAPHIC, _PIXEL_IS_POINT = 4326, 9102, 2, 2
_VERTICAL_EPSG = {5773: "EGM96 geoid", 3855: "EGM2008 geoid", 5714: "MSL height"}
_DTED_DATUM = {"E96": "EGM96 geoid", "E08": "EGM2008 geoid", "MSL": "MSL height"}
_MIN_TIFF_BYTES = 8 + 2 + 12 + 4  # header, then an IFD of one tag: no image fits in less
_TIFF_MAGIC = (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+")  # classic and BigTIFF
MAX_POSTS = 200_000_000
"""Largest raster ``read_geotiff`` loads (1.6 GB as float64; SRTM1 is 13 million posts)."""


@dataclass(frozen=True, slots=True)
class _Grid:
    x0: float  # centre of column 0, CRS x (longitude for EPSG:4326)
    y0: float  # centre of row 0 (after any flip to north-up), CRS y (latitude)
    dx: float
    dy: float
    flip_rows: bool  # raster stored south-up (negative ScaleY)


@contextmanager
def _tifffile_warnings(sink: list[str]) -> Iterator[None]:
    """Collect (and keep off the console) what tifffile logs while it reads a damaged file."""

    def keep(record: logging.LogRecord) -> bool:
        message = record.getMessage()
        if "GDAL_NODATA" not in message:  # read by _nodata, which names a bad one itself
            sink.append(message[:120])
        return False

    tiff_logger = logging.getLogger("tifffile")
    tiff_logger.addFilter(keep)
    try:
        yield
    finally:
        tiff_logger.removeFilter(keep)


def _have_imagecodecs() -> bool:
    return importlib.util.find_spec("imagecodecs") is not None


def _require_geographic(geo: dict[str, Any], path: Path) -> None:
    model = int(geo.get("GTModelTypeGeoKey", 0))
    if model != _GEOGRAPHIC:  # projected ones (1) are read by _read_projected
        raise InputError(f"GTModelTypeGeoKey (1024) = {model}: neither projected (1) nor "
                         "geographic (2)", path=path)
    gcs = geo.get("GeographicTypeGeoKey")
    if gcs is None or int(gcs) != _EPSG_WGS84:
        found = "not stated" if gcs is None else f"EPSG:{int(gcs)}"
        raise InputError(f"geographic CRS must be EPSG:4326 (WGS 84), got {found}", path=path)
    if int(geo.get("GeogAngularUnitsGeoKey", _DEGREE)) != _DEGREE:
        raise InputError("geographic units must be degrees", path=path)


def _tag(page: tifffile.TiffPage, code: int) -> Any:
    tag = page.tags.get(code)
    return None if tag is None else tag.value


def _grid(page: tifffile.TiffPage, pixel_is_point: bool, path: Path) -> _Grid:
    """Post (0, 0) centre and spacing from ModelTiepoint/ModelPixelScale, or from an unrotated
    ModelTransformation (NOTES 2.1): PixelIsArea tiepoints are moved half a pixel inward."""
    scale, tie, matrix = _tag(page, 33550), _tag(page, 33922), _tag(page, 34264)
    if (scale is None or tie is None) and matrix is not None:
        m = [float(v) for v in np.ravel(matrix)]
        if len(m) != 16 or m[1] != 0 or m[4] != 0:
            raise InputError("rotated/sheared raster (ModelTransformation) not supported",
                             path=path)
        scale, tie = (m[0], -m[5], 0.0), (0.0, 0.0, 0.0, m[3], m[7], 0.0)
    if scale is None or tie is None:
        raise InputError("no georeference (ModelTiepoint/ModelPixelScale missing)", path=path)
    t = [float(v) for v in np.ravel(tie)]
    if len(t) != 6:
        raise InputError(f"{len(t) // 6} tiepoints found; exactly one is supported", path=path)
    sx, sy = (float(v) for v in np.ravel(scale)[:2])
    if not (sx > 0 and sy != 0 and math.isfinite(sx) and math.isfinite(sy)):
        raise InputError(f"bad ModelPixelScale ({sx}, {sy})", path=path)
    i, j, _, x, y, _ = t
    half = 0.0 if pixel_is_point else 0.5
    return _Grid(x0=x + (half - i) * sx, y0=y - (half - j) * sy, dx=sx, dy=abs(sy),
                 flip_rows=sy < 0)


def _georeference(geo: dict[str, Any] | None, page: tifffile.TiffPage, path: Path) -> _Grid:
    """The EPSG:4326 grid: x is longitude, y latitude."""
    if geo is None or "ModelPixelScale" not in geo or "ModelTiepoint" not in geo:
        if geo is not None and "ModelTransformation" in geo:
            raise InputError("rotated/sheared raster (ModelTransformation) not supported",
                             path=path)
        raise InputError("no georeference (ModelTiepoint/ModelPixelScale missing)", path=path)
    _require_geographic(geo, path)
    return _grid(page, int(geo.get("GTRasterTypeGeoKey", 1)) == _PIXEL_IS_POINT, path)


def _nodata(page: tifffile.TiffPage, path: Path) -> float | None:
    """GDAL_NODATA (42113) as a number (NaN for "nan"); None without the tag."""
    value = _tag(page, 42113)
    if value is None:
        return None
    text = str(value).strip().strip("\x00").strip()
    try:
        return float(text.replace(",", "."))
    except ValueError:
        raise InputError(f"GDAL_NODATA tag (42113) = {text[:40]!r} is not a number",
                         path=path) from None


def _heights(raw: np.ndarray, nodata: float | None, *, keep_float32: bool = False
             ) -> np.ndarray:
    """float64 heights with NODATA (compared in the raster's own type, as GDAL does) -> NaN.

    ``keep_float32``: a float32 raster the caller owns (a fresh read) stays float32, its
    NODATA set to NaN in place: every value is the file's exactly either way, and a survey
    tile's window is not copied into twice the memory (the clearance walk and the bilinear
    interpolator compute in float64 from float32 posts)."""
    with np.errstate(over="ignore", invalid="ignore"):  # signalling NaNs, out-of-range NODATA
        own = keep_float32 and raw.dtype == np.float32 and raw.flags.writeable
        heights = raw if own else raw.astype(np.float64)
        target = raw.dtype.type(nodata) if nodata is not None and raw.dtype.kind == "f" else None
    if nodata is None or math.isnan(nodata):
        return heights  # NaN samples are NaN already
    if target is not None:
        heights[raw == target] = np.nan
    elif raw.dtype.kind not in "iu":  # e.g. a damaged SampleFormat
        heights[raw == nodata] = np.nan
    elif nodata.is_integer():
        limits = np.iinfo(raw.dtype)
        if limits.min <= nodata <= limits.max:
            heights[raw == int(nodata)] = np.nan
    return heights


def _vertical_datum(geo: dict[str, Any], page: tifffile.TiffPage) -> str:
    code = geo.get("VerticalCSTypeGeoKey")
    if code is not None and int(code) in _VERTICAL_EPSG:
        return f"{_VERTICAL_EPSG[int(code)]} (EPSG:{int(code)})"
    tag = page.tags.get(42112)
    text = tag.value if tag is not None and isinstance(tag.value, str) else ""
    m = re.search(r'name="DTED_VerticalDatum">\s*(\w+)', text)
    if m and m.group(1).upper() in _DTED_DATUM:
        return f"{_DTED_DATUM[m.group(1).upper()]} (DTED {m.group(1).upper()})"
    if code is not None:
        return f"EPSG:{int(code)}"
    return "unknown (assumed AMSL)"


def _check_raster(page: tifffile.TiffPage, path: Path, file_size: int, *,
                  windowed: bool = False) -> None:
    """Refuse, before decoding, rasters that are not one band of >= 2x2 posts, that would not
    fit in memory (unless only a window is read: checked on the window), or whose strips or
    tiles reach past the end of the file."""
    if page.samplesperpixel != 1 or page.ndim != 2:
        raise InputError(f"expected one band of heights, got shape {page.shape}", path=path)
    rows, cols = page.shape
    if rows < 2 or cols < 2:
        raise InputError(f"raster is {rows} x {cols} posts; a DEM needs at least 2 x 2",
                         path=path)
    if rows * cols > MAX_POSTS and not windowed:
        raise InputError(f"raster is {rows} x {cols} posts, more than the {MAX_POSTS:,} this "
                         "reader loads; crop it to the area flown (e.g. gdal_translate "
                         "-projwin)", path=path)
    ends = [o + n for o, n in zip(page.dataoffsets, page.databytecounts, strict=False)]
    if not ends or max(ends) > file_size:
        raise InputError("truncated or corrupt raster: its data would end past the file's "
                         f"{file_size} bytes", path=path)


def _read_pixels(page: tifffile.TiffPage, path: Path, window: PixelWindow | None = None
                 ) -> np.ndarray:
    """The raster (or only its posts in ``window``), as stored."""
    codec = page.compression
    if int(codec) not in _BUILTIN_CODECS and not _have_imagecodecs():
        name = getattr(codec, "name", str(codec))
        raise InputError(
            f"{name}-compressed GeoTIFF needs imagecodecs: "
            "pip install 'gcs-planner[compression]'",
            path=path,
        )
    if window is not None and math.prod(window.shape) > MAX_POSTS:
        raise InputError(f"the window read around the route is {window.shape[0]} x "
                         f"{window.shape[1]} posts, more than the {MAX_POSTS:,} this reader "
                         "loads; plan a shorter route", path=path)
    if window is None and int(page.predictor) == 3 and not _have_imagecodecs():
        window = PixelWindow(0, page.shape[0], 0, page.shape[1])  # tifffile needs imagecodecs
    try:
        raw = page.asarray() if window is None else read_window(page, window)
    except ImportError as err:
        raise InputError(f"cannot decode raster: {err}", path=path) from None
    except (zlib.error, ValueError, KeyError, EOFError, RuntimeError) as err:
        # A cut-off download: the strip/tile offsets point past the end of the file, so the
        # codec (zlib.error, imagecodecs' RuntimeError subclasses) or the reader fails.
        raise InputError(f"truncated or corrupt raster, cannot decode it: {err}",
                         path=path) from None
    if raw.shape != (page.shape if window is None else window.shape):
        raise InputError(f"corrupt raster: decoded {raw.shape}, the header says {page.shape}",
                         path=path)
    return raw


def read_geotiff(path: str | os.PathLike[str], *, window: Bounds | None = None
                 ) -> Dem | ProjectedDem:
    """Load a single-band GeoTIFF DEM: EPSG:4326 as a :class:`Dem`, a projected CRS (an EPSG
    code, a user-defined projection from its GeoKeys, or GDAL's/ESRI's WKT) as a
    :class:`ProjectedDem` on its own posts.

    PixelIsArea tiepoints are moved half a pixel to the post centre; PixelIsPoint ones are
    the post already (NOTES 2.1). GDAL_NODATA (any number, or "nan") and NaN samples become
    NaN voids (unknown ground).

    ``window``: read only the posts covering this lat/lon box (and two around it), the
    strips or tiles under it on demand (``terrain.window``): a DEM of exactly the file's
    posts there, its georeference offset by the window's origin; ground beyond is off-DEM.

    Raises
    ------
    InputError
        If the file is not a TIFF, has no scale+tiepoint georeference, is geographic but not
        EPSG:4326, has a GeoKey or tag that is not understood (named, with its value), has
        several bands, needs a codec that is not installed, or is truncated or corrupt.
    """
    p = Path(path)
    warnings: list[str] = []
    try:
        size = p.stat().st_size
        with p.open("rb") as handle:
            magic = handle.read(4)
        if not any(magic.startswith(m[:len(magic)]) for m in _TIFF_MAGIC) or not magic:
            raise InputError(f"not a TIFF file: starts with {magic!r}", path=p)
        if size < _MIN_TIFF_BYTES:
            raise InputError(f"not a GeoTIFF: file too short ({size} bytes)", path=p)
        with _tifffile_warnings(warnings), tifffile.TiffFile(p) as tif:
            if not tif.pages:
                raise InputError("not a GeoTIFF: no image in the file (truncated?)", path=p)
            page = tif.pages.first
            _check_raster(page, p, size, windowed=window is not None)
            if model_type(_tag(page, 34735)) == MODEL_PROJECTED:
                warnings.clear()  # what follows is this reader's own finding, named
                return _read_projected(page, p, window)
            geo = tif.geotiff_metadata
            ref = _georeference(geo, page, p)
            win = None if window is None else _pixel_window(window, page, ref)
            raw = _read_pixels(page, p, win)
            ref = _offset(ref, win)
            nodata = _nodata(page, p)
            datum = _vertical_datum(geo, page)  # type: ignore[arg-type]
    except InputError as err:
        if warnings and "truncated" not in err.message:
            # tifffile skipped parts of a damaged file: say so, not just what is missing.
            raise InputError(f"{err.message} (damaged or truncated TIFF: {warnings[0]})",
                             path=p) from None
        raise
    except (tifffile.TiffFileError, struct.error, TypeError, ValueError) as err:
        # A damaged header or IFD: tifffile's parser fails in its own terms (an unpack past
        # the end, a tag value of the wrong shape).
        raise InputError(f"not a TIFF file or damaged: {err}", path=p) from None
    except OSError as err:
        raise InputError(f"cannot read file: {err.strerror or err}", path=p) from None
    heights, lat0 = _north_up(_heights(raw, nodata), ref)
    arcsec = f'{ref.dy * 3600:.4g}" x {ref.dx * 3600:.4g}"'
    try:
        return Dem(heights, lat0=lat0, lon0=ref.x0, dlat=ref.dy, dlon=ref.dx,
                   source=str(p), resolution=f"{arcsec} GeoTIFF{_of_file(win, page)}",
                   vertical_datum=datum)
    except ValueError as err:  # e.g. a tiepoint off the globe
        raise InputError(f"not a usable DEM: {err}", path=p) from None


def _pixel_window(box: Bounds, page: tifffile.TiffPage, ref: _Grid, crs: Any = None
                  ) -> PixelWindow:
    rows, cols = page.shape
    return raster_window(box, (rows, cols), x0=ref.x0, y0=ref.y0, dx=ref.dx, dy=ref.dy,
                         flip_rows=ref.flip_rows, crs=crs)


def _offset(ref: _Grid, win: PixelWindow | None) -> _Grid:
    """The grid of the window's posts: post (0, 0) is the file's (row0, col0)."""
    if win is None:
        return ref
    y0 = ref.y0 + win.row0 * ref.dy if ref.flip_rows else ref.y0 - win.row0 * ref.dy
    return _Grid(x0=ref.x0 + win.col0 * ref.dx, y0=y0, dx=ref.dx, dy=ref.dy,
                 flip_rows=ref.flip_rows)


def _of_file(win: PixelWindow | None, page: tifffile.TiffPage) -> str:
    if win is None:
        return ""
    return (f", window {win.shape[0]} x {win.shape[1]} of its {page.shape[0]} x "
            f"{page.shape[1]} posts")


def _north_up(heights: np.ndarray, ref: _Grid) -> tuple[np.ndarray, float]:
    """Rows north to south, and the y of row 0's centre."""
    if not ref.flip_rows:
        return heights, ref.y0
    # stored south-up: the last raster row is the north edge
    return heights[::-1], ref.y0 + (heights.shape[0] - 1) * ref.dy


def _read_projected(page: tifffile.TiffPage, path: Path, window: Bounds | None = None
                    ) -> ProjectedDem:
    """A projected GeoTIFF on its own posts (no resampling), heights in metres."""
    from gcs_planner.terrain.projected import ProjectedDem

    keys = parse_geokeys(_tag(page, 34735), _tag(page, 34736), _tag(page, 34737), path)
    wkt = wkt_in_tags(keys, _tag(page, 42112))
    crs = projected_crs(keys, wkt)
    ref = _grid(page, keys.code(1025) == _PIXEL_IS_POINT, path)
    datum = vertical_datum(keys, wkt)
    height_unit_m = vertical_unit_m(keys)
    unit_m = float(crs.axis_info[0].unit_conversion_factor)
    if height_unit_m is None and unit_m != 1.0:
        datum += "; height unit not stated (VerticalUnitsGeoKey): metres assumed"
    win = None if window is None else _pixel_window(window, page, ref, crs)
    raw = _read_pixels(page, path, win)
    ref = _offset(ref, win)
    heights, y0 = _north_up(_heights(raw, _nodata(page, path), keep_float32=True), ref)
    if height_unit_m is not None and height_unit_m != 1.0:
        heights = heights.astype(np.float64) * height_unit_m
    heights.setflags(write=False)  # ours alone: ProjectedDem keeps it without a copy
    unit = crs.axis_info[0].unit_name
    size = (f"{ref.dx:g} m x {ref.dy:g} m" if unit_m == 1.0 else
            f"{ref.dx:g} x {ref.dy:g} {unit} ({ref.dx * unit_m:.4g} m x {ref.dy * unit_m:.4g} m)")
    try:
        return ProjectedDem(heights, x0=ref.x0, y0=y0, dx=ref.dx, dy=ref.dy, crs=crs,
                            source=str(path), resolution=f"{size} GeoTIFF{_of_file(win, page)}",
                            vertical_datum=datum)
    except (ValueError, RuntimeError) as err:  # pyproj's CRSError/ProjError are RuntimeErrors
        raise InputError(f"not a usable DEM: {str(err).splitlines()[0][:160]}",
                         path=path) from None


def _geokeys(pixel_is_point: bool, vertical_epsg: int | None) -> list[int]:
    keys = [
        (1024, _GEOGRAPHIC),
        (1025, _PIXEL_IS_POINT if pixel_is_point else 1),
        (2048, _EPSG_WGS84),
        (2054, _DEGREE),
    ]
    if vertical_epsg is not None:
        keys.append((4096, int(vertical_epsg)))
    out = [1, 1, 0, len(keys)]
    for key, value in keys:
        out += [key, 0, 1, value]
    return out


def geotiff_bytes(
    dem: Dem,
    *,
    pixel_is_point: bool = False,
    nodata: int = -32768,
    vertical_epsg: int | None = None,
    compress: bool = True,
) -> bytes:
    """Encode ``dem`` as an int16 GeoTIFF (heights rounded to metres, NaN -> ``nodata``).

    Deflate with a horizontal predictor is used when ``compress`` (readable without
    imagecodecs). No timestamp is written, so equal input gives equal bytes.
    """
    h = dem.heights
    if np.any(np.isfinite(h) & ((h < -32767) | (h > 32767))) or not -32768 <= nodata <= 32767:
        raise ValueError("heights and nodata must fit int16 for an int16 GeoTIFF")
    pixels = np.where(np.isnan(h), nodata, np.rint(h)).astype(np.int16)
    half = 0.0 if pixel_is_point else 0.5
    tie = (0.0, 0.0, 0.0, dem.lon0 - half * dem.dlon, dem.lat0 + half * dem.dlat, 0.0)
    geokeys = _geokeys(pixel_is_point, vertical_epsg)
    extratags = [
        (33550, "d", 3, (dem.dlon, dem.dlat, 0.0), True),
        (33922, "d", 6, tie, True),
        (34735, "H", len(geokeys), geokeys, True),
        (42113, "s", 0, str(nodata), True),
    ]
    buffer = io.BytesIO()
    tifffile.imwrite(
        buffer, pixels, photometric="minisblack", metadata=None, software=False,
        compression="zlib" if compress else None,
        compressionargs={"level": 9} if compress else None,
        predictor=2 if compress else None, extratags=extratags,
    )
    return buffer.getvalue()


def write_geotiff(
    dem: Dem,
    path: str | os.PathLike[str],
    *,
    pixel_is_point: bool = False,
    nodata: int = -32768,
    vertical_epsg: int | None = None,
    compress: bool = True,
) -> Path:
    """Write ``dem`` atomically as a GeoTIFF (see :func:`geotiff_bytes`); returns the path."""
    target = Path(path)
    data = geotiff_bytes(dem, pixel_is_point=pixel_is_point, nodata=nodata,
                         vertical_epsg=vertical_epsg, compress=compress)
    write_bytes_atomic(target, data)
    return target
