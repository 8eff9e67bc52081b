"""Reading only a window of a big GeoTIFF raster: the strips or tiles under it, on demand.

A route needs only the DEM around it, and a 1 m survey tile of 10 000 x 10 000 posts is
400 MB as float32 (800 MB as float64). ``raster_window`` turns a lat/lon box into the box of
the raster's own posts covering it, and ``read_window`` reads just those posts: uncompressed
strips or tiles through a memory map (only the rows and columns of the window are touched),
compressed ones segment by segment (only the segments the window overlaps are decoded).
The posts read are the file's posts, unchanged: the reader offsets the georeference by the
window's origin, so the exact clearance proof over the window is the proof over the file
wherever the window reaches, and a leg leaving the window meets unknown (off-DEM) ground.

Decoding is tifffile's (deflate, PackBits, and with imagecodecs LZW, ZSTD, ...), except the
floating-point predictor (3) with deflate, which tifffile leaves to imagecodecs: it is undone
here (libtiff's ``fpAcc``), so GDAL's usual float32 survey tiles read without the extra.
"""

from __future__ import annotations

import importlib.util
import math
import mmap
import os
import zlib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tifffile

from gcs_planner.terrain.dem import Bounds

__all__ = ["PixelWindow", "raster_window", "read_window", "raster_posts"]

_EDGE_SAMPLES = 64  # points per edge of the lat/lon box when it is mapped to a projected grid
_PAD_POSTS = 2  # posts added around the mapped box (its edges bow between samples)
_DEFLATE = {8, 32946}
_FLOAT_PREDICTOR = 3


@dataclass(frozen=True, slots=True)
class PixelWindow:
    """Raster rows ``row0 <= r < row1`` and columns ``col0 <= c < col1``, in the file's own
    order (row 0 is the first stored row, north or south)."""

    row0: int
    row1: int
    col0: int
    col1: int

    @property
    def shape(self) -> tuple[int, int]:
        return self.row1 - self.row0, self.col1 - self.col0


def raster_posts(path: Path) -> int:
    """Posts of the first image of a TIFF (its header only; 0 if it is not one)."""
    try:
        with tifffile.TiffFile(path) as tif:
            shape = tif.pages.first.shape
    except (tifffile.TiffFileError, OSError, ValueError, IndexError, TypeError):
        return 0
    return math.prod(shape) if shape else 0


def _span(lo: float, hi: float, size: int) -> tuple[int, int]:
    """Posts ``[a, b)`` covering fractional indices lo..hi, padded, clipped to the raster,
    at least two (a box off the raster keeps the two posts nearest it, so the route's
    points are still found outside the DEM and named so)."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return 0, size
    a = min(max(math.floor(lo) - _PAD_POSTS, 0), size - 2)
    b = max(min(math.ceil(hi) + _PAD_POSTS + 1, size), a + 2)
    return a, b


def raster_window(box: Bounds, shape: tuple[int, int], *, x0: float, y0: float, dx: float,
                  dy: float, flip_rows: bool, crs: Any = None) -> PixelWindow:
    """The posts of a raster of ``shape`` covering the lat/lon ``box``: column c is at CRS
    x ``x0 + c dx``, file row r at y ``y0 - r dy`` (``y0 + r dy`` when stored south-up);
    ``crs`` a projected ``pyproj.CRS`` (its box edges are mapped densely), None for
    EPSG:4326 (x is longitude, y latitude)."""
    t = np.linspace(0.0, 1.0, _EDGE_SAMPLES)
    lat = np.concatenate([np.full_like(t, box.south), np.full_like(t, box.north),
                          box.south + t * (box.north - box.south),
                          box.south + t * (box.north - box.south)])
    lon = np.concatenate([box.west + t * (box.east - box.west),
                          box.west + t * (box.east - box.west),
                          np.full_like(t, box.west), np.full_like(t, box.east)])
    if crs is None:
        x, y = lon, lat
    else:
        from pyproj import Transformer

        x, y = Transformer.from_crs("EPSG:4326", crs, always_xy=True).transform(lon, lat)
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    cols = (x - x0) / dx
    rows = (y - y0) / dy if flip_rows else (y0 - y) / dy
    rows, cols = rows[np.isfinite(rows)], cols[np.isfinite(cols)]
    r0, r1 = _span(float(rows.min()) if rows.size else math.nan,
                   float(rows.max()) if rows.size else math.nan, shape[0])
    c0, c1 = _span(float(cols.min()) if cols.size else math.nan,
                   float(cols.max()) if cols.size else math.nan, shape[1])
    return PixelWindow(r0, r1, c0, c1)


def _segments(page: tifffile.TiffPage, win: PixelWindow) -> tuple[int, int, list[int]]:
    """(segment rows, segment columns, indices of the strips/tiles the window overlaps)."""
    rows, cols = page.shape
    if page.is_tiled:
        th, tw = int(page.tilelength), int(page.tilewidth)
    else:
        th, tw = min(int(page.rowsperstrip or rows), rows), cols
    across = -(-cols // tw)
    return th, tw, [tr * across + tc
                    for tr in range(win.row0 // th, (win.row1 - 1) // th + 1)
                    for tc in range(win.col0 // tw, (win.col1 - 1) // tw + 1)]


def _place(out: np.ndarray, block: np.ndarray, top: int, left: int, win: PixelWindow) -> None:
    """Copy the part of ``block`` (raster rows from ``top``, columns from ``left``) that
    lies in the window into ``out``."""
    r0, r1 = max(top, win.row0), min(top + block.shape[0], win.row1)
    c0, c1 = max(left, win.col0), min(left + block.shape[1], win.col1)
    if r1 > r0 and c1 > c0:
        out[r0 - win.row0:r1 - win.row0, c0 - win.col0:c1 - win.col0] = \
            block[r0 - top:r1 - top, c0 - left:c1 - left]


def _unpredict_float(data: bytes, rows: int, cols: int, dtype: np.dtype) -> np.ndarray:
    """Undo TIFF predictor 3 on a decoded segment: per row, bytes summed along the row
    (mod 256), then byte planes (most significant first) put back into samples."""
    size = dtype.itemsize
    raw = np.frombuffer(data, dtype=np.uint8, count=rows * cols * size).reshape(rows, -1)
    summed = np.cumsum(raw, axis=1, dtype=np.uint8)
    samples = summed.reshape(rows, size, cols).transpose(0, 2, 1)
    return np.ascontiguousarray(samples).view(dtype.newbyteorder(">")).reshape(rows, cols)


def _own_float_predictor(page: tifffile.TiffPage) -> bool:
    """Deflate/none with predictor 3, which tifffile decodes only with imagecodecs."""
    if int(page.predictor) != _FLOAT_PREDICTOR or int(page.compression) not in {1, *_DEFLATE}:
        return False
    return importlib.util.find_spec("imagecodecs") is None


def read_window(page: tifffile.TiffPage, win: PixelWindow) -> np.ndarray:
    """The raster's posts in ``win`` (file order, the file's sample type, native byte order).

    Raises what the codecs raise on damaged data (``zlib.error``, ``ValueError``, ...) and
    ``KeyError``/``ImportError`` for a codec that is not installed; the reader names them.
    """
    dtype = np.dtype(page.dtype)
    out = np.empty(win.shape, dtype=dtype.newbyteorder("="))
    th, tw, indices = _segments(page, win)
    across = -(-page.shape[1] // tw)
    offsets, counts = page.dataoffsets, page.databytecounts
    fh = page.parent.filehandle
    if int(page.compression) == 1 and int(page.predictor) == 1 and page.bitspersample == \
            8 * dtype.itemsize:
        stored = dtype.newbyteorder(page.parent.byteorder)
        with open(fh.path, "rb") as handle, \
                mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ) as mapped:
            for i in indices:
                top, left = (i // across) * th, (i % across) * tw
                if not counts[i]:
                    _place(out, np.full((th, tw), page.nodata, dtype=out.dtype), top, left,
                           win)
                    continue
                seg_rows = min(th, counts[i] // (tw * dtype.itemsize))
                block = np.ndarray((seg_rows, tw), dtype=stored, buffer=mapped,
                                   offset=offsets[i])
                _place(out, block, top, left, win)
                del block  # the map closes only once no array looks into it
        return out
    own_float = _own_float_predictor(page)
    decode = page.decode

    def decoded(i: int, data: bytes) -> tuple[np.ndarray, int, int]:
        top, left = (i // across) * th, (i % across) * tw
        if own_float:
            seg_rows = min(th, page.shape[0] - top) if not page.is_tiled else th
            plain = zlib.decompress(data) if int(page.compression) in _DEFLATE else data
            return _unpredict_float(plain, seg_rows, tw, dtype), top, left
        segment, where, _ = decode(data, i, jpegtables=page.jpegtables)
        return np.asarray(segment)[0, :, :, 0], int(where[2]), int(where[3])

    # the codecs (zlib, imagecodecs) let go of the GIL: decode on every core, a batch at a
    # time so that only a batch of decoded segments waits to be placed
    workers = min(4, os.cpu_count() or 1)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        for start in range(0, len(indices), 8 * workers):
            pending = []
            for i in indices[start:start + 8 * workers]:
                if not counts[i]:  # an empty segment: what tifffile's full read fills it with
                    top, left = (i // across) * th, (i % across) * tw
                    _place(out, np.full((th, tw), page.nodata, dtype=out.dtype), top, left,
                           win)
                    continue
                fh.seek(offsets[i])
                pending.append(pool.submit(decoded, i, fh.read(counts[i])))
            for job in pending:
                _place(out, *job.result(), win)
    return out
