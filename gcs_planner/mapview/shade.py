"""The page's base layer: our DEM around the mission, shaded and coloured by height, as one
PNG rendered once (the page needs no tile server, online or off).

Rows are spaced evenly in Web Mercator, the projection Leaflet draws in, so the image laid
over its lat/lon bounds (``L.imageOverlay``) puts every post where the map puts it. The PNG
is written with numpy and zlib alone (no imaging library): RGB in 64 levels a channel, each
row filtered by the one above (PNG filter 2, "Up"): a whole tile stays near 2 MB.
"""

from __future__ import annotations

import base64
import math
import struct
import zlib
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs_planner.plot import hillshade
from gcs_planner.terrain.dem import Bounds, Terrain, local_radii_m

__all__ = ["Shaded", "RAMP", "MAX_SIDE_PX", "window", "shade", "png_bytes"]

FloatArray = NDArray[np.float64]
MAX_SIDE_PX = 1500  # the image's long side at most: a page of a few MB over a whole tile
MIN_SIDE_PX = 64
LEVEL_STEP = 4  # colours rounded down to multiples of this: half the PNG, no visible bands
# zlib's level: 6 writes a whole tile's image 8 % larger than 9 in a seventh of the time
# (0.93 MB in 1.0 s against 0.86 MB in 6.7 s, bench/map_render.py over N44W072)
ZLIB_LEVEL = 6
# the height ramp, low to high (fraction of the window's height range, RGB 0..255): lowland
# green, yellow, brown, grey rock, snow; no sea blue (heights are ground, not water)
RAMP: tuple[tuple[float, tuple[int, int, int]], ...] = (
    (0.0, (84, 150, 82)), (0.25, (170, 196, 106)), (0.5, (222, 204, 132)),
    (0.75, (168, 124, 84)), (0.9, (160, 150, 146)), (1.0, (250, 250, 250)),
)


@dataclass(frozen=True, slots=True)
class Shaded:
    """The base layer: ``png`` over ``bounds`` (the image's outer edges, degrees), the
    heights its colours run between (``low_m``..``high_m``, NaN: no ground data) and its
    size in pixels."""

    png: bytes
    bounds: Bounds
    low_m: float
    high_m: float
    width: int
    height: int

    @property
    def data_uri(self) -> str:
        return "data:image/png;base64," + base64.b64encode(self.png).decode("ascii")


def window(terrain: Terrain, lats: FloatArray, lons: FloatArray, *,
           margin: float = 0.3, least_deg: float = 0.005) -> Bounds | None:
    """The mission's bounds widened on every side by ``margin`` of their larger size (at
    least ``least_deg``), so a narrow mission still lies on ground, within the DEM's; None
    when they do not meet it."""
    grid = terrain.bounds
    pad_lat = pad_lon = margin * max(float(np.ptp(lats)), float(np.ptp(lons)), least_deg)
    south = max(float(lats.min()) - pad_lat, grid.south)
    north = min(float(lats.max()) + pad_lat, grid.north)
    west = max(float(lons.min()) - pad_lon, grid.west)
    east = min(float(lons.max()) + pad_lon, grid.east)
    if not (south < north and west < east):
        return None
    return Bounds(south, west, north, east)


def _mercator_y(lat_deg: FloatArray | float) -> FloatArray:
    return np.log(np.tan(np.pi / 4 + np.radians(lat_deg) / 2))


def _lat_of_y(y: FloatArray) -> FloatArray:
    return np.degrees(2 * np.arctan(np.exp(y)) - np.pi / 2)


def _size(terrain: Terrain, box: Bounds, max_side: int) -> tuple[int, int]:
    """Width and height in pixels: no finer than the DEM's posts, the long side at most
    ``max_side``, the aspect Web Mercator's."""
    north_m, east_m = local_radii_m(0.5 * (box.south + box.north))
    wide_m = math.radians(box.east - box.west) * east_m
    tall_m = math.radians(box.north - box.south) * north_m
    posts = max(wide_m, tall_m) / max(terrain.min_spacing_m, 1e-3)
    long_side = int(min(max(posts, MIN_SIDE_PX), max_side))
    dx = math.radians(box.east - box.west)
    dy = float(_mercator_y(box.north) - _mercator_y(box.south))
    if dx >= dy:
        return long_side, max(2, round(long_side * dy / dx))
    return max(2, round(long_side * dx / dy)), long_side


def _ramp(fraction: FloatArray) -> NDArray[np.float64]:
    stops = np.array([s for s, _ in RAMP])
    colours = np.array([c for _, c in RAMP], dtype=np.float64)
    return np.stack([np.interp(fraction, stops, colours[:, k]) for k in range(3)], axis=-1)


def shade(terrain: Terrain, box: Bounds, *, max_side: int = MAX_SIDE_PX) -> Shaded:
    """Render ``box`` of ``terrain``: the height ramp lit by slope and aspect from the NW;
    ground without data is mid grey."""
    width, height = _size(terrain, box, max_side)
    half_x = 0.5 * (box.east - box.west) / width  # pixel centres inside the edges
    lons = np.linspace(box.west + half_x, box.east - half_x, width)
    y_north, y_south = _mercator_y(box.north), _mercator_y(box.south)
    half_y = 0.5 * (y_north - y_south) / height
    lats = _lat_of_y(np.linspace(y_north - half_y, y_south + half_y, height))
    grid_lon, grid_lat = np.meshgrid(lons, lats)
    heights = np.asarray(terrain.height(grid_lat, grid_lon), dtype=np.float64)
    known = ~np.isnan(heights)
    if not known.any():
        grey = np.full((height, width, 3), 128, dtype=np.uint8)
        return Shaded(png_bytes(grey), box, math.nan, math.nan, width, height)
    low, high = float(np.nanmin(heights)), float(np.nanmax(heights))
    north_m, east_m = local_radii_m(float(lats.mean()))
    dy = math.radians(float(abs(lats[0] - lats[-1])) / max(height - 1, 1)) * north_m
    dx = math.radians(float(lons[-1] - lons[0]) / max(width - 1, 1)) * east_m
    lit = hillshade(heights, dy, dx)
    colour = _ramp((heights - low) / max(high - low, 1e-9))
    rgb = colour * (0.45 + 0.55 * lit)[..., None]
    rgb[~known] = 128.0
    levels = np.clip(rgb, 0, 255).astype(np.uint8) // LEVEL_STEP * LEVEL_STEP
    return Shaded(png_bytes(levels), box, low, high, width, height)


def png_bytes(rgb: NDArray[np.uint8]) -> bytes:
    """An 8-bit RGB PNG of ``rgb`` (rows, cols, 3), every row with the Up filter."""
    rows, cols, _ = rgb.shape
    diff = rgb.astype(np.int16)
    diff[1:] -= rgb[:-1].astype(np.int16)
    lines = np.empty((rows, 1 + 3 * cols), dtype=np.uint8)
    lines[:, 0] = 2  # filter type Up
    lines[:, 1:] = (diff % 256).astype(np.uint8).reshape(rows, 3 * cols)

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    header = struct.pack(">IIBBBBB", cols, rows, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(lines.tobytes(), ZLIB_LEVEL)) + chunk(b"IEND", b""))
