"""Geographic (EPSG:4326) GeoTIFF DEMs through tifffile: one reader and one writer."""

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
from typing import Any

import numpy as np
import tifffile

from gcs_planner.errors import InputError
from gcs_planner.fileio import write_bytes_atomic
from gcs_planner.terrain.dem import Dem

__all__ = ["read_geotiff", "write_geotiff", "geotiff_bytes", "MAX_POSTS"]

# Codecs tifffile decodes without imagecodecs: none, PackBits, Deflate (both tag values).
_BUILTIN_CODECS = {1, 8, 32773, 32946}
_EPSG_WGS84, _DEGREE, _GEOGRAPHIC, _PROJECTED, _PIXEL_IS_POINT = 4326, 9102, 2, 1, 2
_VERTICAL_EPSG = {5773: "EGM96 geoid", 3855: "EGM2008 geoid", 5714: "MSL height"}
_DTED_DATUM = {"E96": "EGM96 geoid", "E08": "EGM2008 geoid", "MSL": "MSL height"}
_MIN_TIFF_BYTES = 8 + 2 + 12 + 4  # header, then an IFD of one tag: no image fits in less
_TIFF_MAGIC = (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+")  # classic and BigTIFF
MAX_POSTS = 200_000_000
"""Largest raster ``read_geotiff`` loads (1.6 GB as float64; SRTM1 is 13 million posts)."""


@dataclass(frozen=True, slots=True)
class _Georef:
    lat0: float  # centre of row 0 (after any flip to north-up), degrees
    lon0: float  # centre of column 0, degrees
    dlat: float
    dlon: float
    flip_rows: bool  # raster stored south-up (negative ScaleY)


@contextmanager
def _tifffile_warnings(sink: list[str]) -> Iterator[None]:
    """Collect (and keep off the console) what tifffile logs while it reads a damaged file."""

    def keep(record: logging.LogRecord) -> bool:
        sink.append(record.getMessage()[:120])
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
    if model == _PROJECTED:
        code = geo.get("ProjectedCSTypeGeoKey")
        crs = f"EPSG:{int(code)}" if code is not None else "unknown"
        raise InputError(
            f"projected CRS ({crs}) not supported; reproject to geographic EPSG:4326 "
            "(e.g. gdalwarp -t_srs EPSG:4326)",
            path=path,
        )
    if model != _GEOGRAPHIC:
        raise InputError(f"not a geographic GeoTIFF (GTModelTypeGeoKey={model})", path=path)
    gcs = geo.get("GeographicTypeGeoKey")
    if gcs is None or int(gcs) != _EPSG_WGS84:
        found = "not stated" if gcs is None else f"EPSG:{int(gcs)}"
        raise InputError(f"geographic CRS must be EPSG:4326 (WGS 84), got {found}", path=path)
    if int(geo.get("GeogAngularUnitsGeoKey", _DEGREE)) != _DEGREE:
        raise InputError("geographic units must be degrees", path=path)


def _georeference(geo: dict[str, Any] | None, path: Path) -> _Georef:
    """Post (0, 0) centre and spacing from ModelTiepoint/ModelPixelScale (NOTES 2.1)."""
    if geo is None or "ModelPixelScale" not in geo or "ModelTiepoint" not in geo:
        if geo is not None and "ModelTransformation" in geo:
            raise InputError("rotated/sheared raster (ModelTransformation) not supported",
                             path=path)
        raise InputError("no georeference (ModelTiepoint/ModelPixelScale missing)", path=path)
    _require_geographic(geo, path)
    tie = [float(v) for v in np.ravel(geo["ModelTiepoint"])]
    if len(tie) != 6:
        raise InputError(f"{len(tie) // 6} tiepoints found; exactly one is supported", path=path)
    sx, sy = (float(v) for v in np.ravel(geo["ModelPixelScale"])[:2])
    if not (sx > 0 and sy != 0 and math.isfinite(sx) and math.isfinite(sy)):
        raise InputError(f"bad ModelPixelScale ({sx}, {sy})", path=path)
    i, j, _, x, y, _ = tie
    half = 0.0 if int(geo.get("GTRasterTypeGeoKey", 1)) == _PIXEL_IS_POINT else 0.5
    lon0 = x + (half - i) * sx
    lat0 = y - (half - j) * sy
    return _Georef(lat0=lat0, lon0=lon0, dlat=abs(sy), dlon=sx, flip_rows=sy < 0)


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


def _check_raster(page: tifffile.TiffPage, path: Path, file_size: int) -> None:
    """Refuse, before decoding, rasters that are not one band of >= 2x2 posts, that would not
    fit in memory, or whose strips or tiles reach past the end of the file."""
    if page.samplesperpixel != 1 or page.ndim != 2:
        raise InputError(f"expected one band of heights, got shape {page.shape}", path=path)
    rows, cols = page.shape
    if rows < 2 or cols < 2:
        raise InputError(f"raster is {rows} x {cols} posts; a DEM needs at least 2 x 2",
                         path=path)
    if rows * cols > MAX_POSTS:
        raise InputError(f"raster is {rows} x {cols} posts, more than the {MAX_POSTS:,} this "
                         "reader loads; crop it to the area flown (e.g. gdal_translate "
                         "-projwin)", path=path)
    ends = [o + n for o, n in zip(page.dataoffsets, page.databytecounts, strict=False)]
    if not ends or max(ends) > file_size:
        raise InputError("truncated or corrupt raster: its data would end past the file's "
                         f"{file_size} bytes", path=path)


def _read_pixels(page: tifffile.TiffPage, path: Path) -> np.ndarray:
    codec = page.compression
    if int(codec) not in _BUILTIN_CODECS and not _have_imagecodecs():
        name = getattr(codec, "name", str(codec))
        raise InputError(
            f"{name}-compressed GeoTIFF needs imagecodecs: "
            "pip install 'gcs-planner[compression]'",
            path=path,
        )
    try:
        raw = page.asarray()
    except ImportError as err:
        raise InputError(f"cannot decode raster: {err}", path=path) from None
    except (zlib.error, ValueError, KeyError, EOFError, RuntimeError) as err:
        # A cut-off download: the strip/tile offsets point past the end of the file, so the
        # codec (zlib.error, imagecodecs' RuntimeError subclasses) or the reader fails.
        raise InputError(f"truncated or corrupt raster, cannot decode it: {err}",
                         path=path) from None
    if raw.shape != page.shape:
        raise InputError(f"corrupt raster: decoded {raw.shape}, the header says {page.shape}",
                         path=path)
    return raw


def read_geotiff(path: str | os.PathLike[str]) -> Dem:
    """Load a single-band EPSG:4326 GeoTIFF DEM as a :class:`Dem`.

    PixelIsArea tiepoints are moved half a pixel to the post centre; PixelIsPoint ones are
    the post already (NOTES 2.1). GDAL_NODATA (and NaN) samples become NaN voids.

    Raises
    ------
    InputError
        If the file is not a TIFF, has no scale+tiepoint georeference, is not geographic
        EPSG:4326, has several bands, needs a codec that is not installed, or is
        truncated or corrupt.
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
            _check_raster(page, p, size)
            geo = tif.geotiff_metadata
            ref = _georeference(geo, p)
            raw = _read_pixels(page, p)
            nodata = page.nodata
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
    heights = raw.astype(np.float64)
    if nodata is not None and not (isinstance(nodata, float) and math.isnan(nodata)):
        heights[raw == nodata] = np.nan
    lat0 = ref.lat0
    if ref.flip_rows:  # stored south-up: the last raster row is the north edge
        heights = heights[::-1]
        lat0 = ref.lat0 + (heights.shape[0] - 1) * ref.dlat
    arcsec = f'{ref.dlat * 3600:.4g}" x {ref.dlon * 3600:.4g}"'
    try:
        return Dem(heights, lat0=lat0, lon0=ref.lon0, dlat=ref.dlat, dlon=ref.dlon,
                   source=str(p), resolution=f"{arcsec} GeoTIFF", vertical_datum=datum)
    except ValueError as err:  # e.g. a tiepoint off the globe
        raise InputError(f"not a usable DEM: {err}", path=p) from None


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
