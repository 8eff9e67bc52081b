"""ArduPilot's terrain grid (AP_Terrain) as pure functions: requests, 4x4 blocks, posts, heights.

ArduPilot keeps terrain in 32x28-post grid blocks (x north, y east) anchored on whole degrees
and overlapping their neighbours by one 4x4 block, and fills them from the ground station
4x4 posts at a time: TERRAIN_REQUEST names a grid block's SW corner, the spacing and a 56-bit
mask of the 8 (east) x 7 (north) blocks still missing; each TERRAIN_DATA answers one bit with
16 int16 heights in metres AMSL. Positions use ArduPilot's own flat-earth arithmetic
(``Location::offset_latlng``, ``Location::get_distance_NE``) with its float32 constants, so a
grid corner computed here is the one the vehicle names (to the 1e-7 degree; float32 flight
controllers can differ by one unit, about 1 cm). ``ftype`` is double, as on SITL.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gcs_planner.terrain.dem import HeightSource

__all__ = ["BLOCK_POSTS", "BLOCKS_NORTH", "BLOCKS_EAST", "GRID_SPACING_NORTH",
           "GRID_SPACING_EAST", "MASK_ALL", "Block", "GridInfo", "offset_e7", "distance_ne_m",
           "longitude_scale", "grid_info", "grid_bitnum", "mask_bits", "request_blocks",
           "block_corner_e7", "block_posts", "post_height_m", "block_heights",
           "terrain_height"]

BLOCK_POSTS = 4  # TERRAIN_GRID_MAVLINK_SIZE: a TERRAIN_DATA carries 4x4 posts
BLOCKS_NORTH = 7  # TERRAIN_GRID_BLOCK_MUL_X
BLOCKS_EAST = 8  # TERRAIN_GRID_BLOCK_MUL_Y
GRID_SPACING_NORTH = (BLOCKS_NORTH - 1) * BLOCK_POSTS  # TERRAIN_GRID_BLOCK_SPACING_X, 24
GRID_SPACING_EAST = (BLOCKS_EAST - 1) * BLOCK_POSTS  # TERRAIN_GRID_BLOCK_SPACING_Y, 28
MASK_ALL = (1 << (BLOCKS_NORTH * BLOCKS_EAST)) - 1  # AP_Terrain::bitmap_mask, 56 bits

# AP_Common/Location.h defines both as float literals ("f"): their float32 values count.
_SCALING = float(np.float32(0.011131884502145034))  # LOCATION_SCALING_FACTOR, m per 1e-7 deg
_SCALING_INV = float(np.float32(89.83204953368922))  # LOCATION_SCALING_FACTOR_INV
_E7 = 10_000_000

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]


def longitude_scale(lat_e7: ArrayLike) -> FloatArray:
    """``longitude_scale(lat)``: cos(latitude), at least 0.01 (AP_Math/location.cpp)."""
    lat = np.asarray(lat_e7, dtype=np.float64)
    return np.maximum(np.cos(lat * (1.0e-7 * math.pi / 180.0)), 0.01)


def _c_div(a: IntArray, b: int) -> IntArray:
    """C integer division (truncates toward zero), as int32 arithmetic does."""
    return np.where(a >= 0, a // b, -((-a) // b))


def offset_e7(lat_e7: ArrayLike, lon_e7: ArrayLike, north_m: ArrayLike, east_m: ArrayLike
              ) -> tuple[IntArray, IntArray]:
    """``Location::offset_latlng``: move int degE7 positions by metres north and east.

    The latitude step is truncated to int32 first and the longitude step is scaled at the
    mid latitude ``lat + dlat/2`` (int32 division), both as the firmware does. Arrays
    broadcast; returns int64 degE7 arrays.
    """
    lat = np.asarray(lat_e7, dtype=np.int64)
    lon = np.asarray(lon_e7, dtype=np.int64)
    dlat = np.trunc(np.asarray(north_m, dtype=np.float64) * _SCALING_INV).astype(np.int64)
    mid = lat + _c_div(dlat, 2)
    dlng = np.trunc(np.asarray(east_m, dtype=np.float64) * _SCALING_INV
                    / longitude_scale(mid)).astype(np.int64)
    return lat + dlat, lon + dlng


def distance_ne_m(lat1_e7: ArrayLike, lon1_e7: ArrayLike, lat2_e7: ArrayLike,
                  lon2_e7: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """``Location::get_distance_NE`` from point 1 to point 2, metres north and east
    (longitude scaled at the int32 mean latitude)."""
    lat1, lat2 = np.asarray(lat1_e7, dtype=np.int64), np.asarray(lat2_e7, dtype=np.int64)
    lon1, lon2 = np.asarray(lon1_e7, dtype=np.int64), np.asarray(lon2_e7, dtype=np.int64)
    north = (lat2 - lat1) * _SCALING
    east = (lon2 - lon1) * _SCALING * longitude_scale(_c_div(lat1 + lat2, 2))
    return north.astype(np.float64), east.astype(np.float64)


@dataclass(frozen=True, slots=True)
class GridInfo:
    """``AP_Terrain::grid_info`` of positions: the 32x28 grid block holding each (its SW
    corner ``grid_lat_e7``/``grid_lon_e7``, what TERRAIN_REQUEST names), the post index
    within it (``idx_x`` north 0..23, ``idx_y`` east 0..27) and the fraction (0..1) of the way
    to the next post. All arrays of the input's shape."""

    grid_lat_e7: IntArray
    grid_lon_e7: IntArray
    idx_x: IntArray
    idx_y: IntArray
    frac_x: FloatArray
    frac_y: FloatArray


def grid_info(lat_e7: ArrayLike, lon_e7: ArrayLike, spacing_m: int) -> GridInfo:
    """``AP_Terrain::calculate_grid_info``: which grid block and post hold each position.

    Grid blocks start on whole degrees (floor, also west and south of 0) and repeat every
    24 posts north and 28 east (``TERRAIN_GRID_BLOCK_SPACING_X/Y``), so neighbours share one
    row of 4x4 blocks and any point's 4 surrounding posts lie in one block.
    """
    _check_spacing(spacing_m)
    lat = np.asarray(lat_e7, dtype=np.int64)
    lon = np.asarray(lon_e7, dtype=np.int64)
    ref_lat, ref_lon = (lat // _E7) * _E7, (lon // _E7) * _E7  # floor division = the C code
    north, east = distance_ne_m(ref_lat, ref_lon, lat, lon)
    idx_n = np.trunc(north / spacing_m).astype(np.int64)  # uint32(offset / spacing)
    idx_e = np.trunc(east / spacing_m).astype(np.int64)
    grid_n, grid_e = idx_n // GRID_SPACING_NORTH, idx_e // GRID_SPACING_EAST
    corner_lat, corner_lon = offset_e7(ref_lat, ref_lon,
                                       grid_n * GRID_SPACING_NORTH * float(spacing_m),
                                       grid_e * GRID_SPACING_EAST * float(spacing_m))
    return GridInfo(corner_lat, corner_lon, idx_n % GRID_SPACING_NORTH,
                    idx_e % GRID_SPACING_EAST, (north - idx_n * spacing_m) / spacing_m,
                    (east - idx_e * spacing_m) / spacing_m)


def grid_bitnum(idx_x: ArrayLike, idx_y: ArrayLike) -> IntArray:
    """``AP_Terrain::grid_bitnum``: the mask bit of the 4x4 block holding post (x north,
    y east) of a grid block; low bits run east first (bit = 8 * north block + east block)."""
    x, y = np.asarray(idx_x, dtype=np.int64), np.asarray(idx_y, dtype=np.int64)
    return (y // BLOCK_POSTS + BLOCKS_EAST * (x // BLOCK_POSTS)).astype(np.int64)


@dataclass(frozen=True, slots=True)
class Block:
    """One 4x4 block a TERRAIN_REQUEST asks for: the request's grid SW corner (degE7, sent
    back unchanged in TERRAIN_DATA), its spacing (m) and the mask bit (0..55)."""

    lat_e7: int
    lon_e7: int
    spacing_m: int
    bit: int

    def __post_init__(self) -> None:
        _check_spacing(self.spacing_m)
        if not 0 <= self.bit < BLOCKS_NORTH * BLOCKS_EAST:
            raise ValueError(f"gridbit must be in 0..55, got {self.bit}")

    @property
    def north(self) -> int:
        """Block row, 0..6 (``gridbit / TERRAIN_GRID_BLOCK_MUL_Y``)."""
        return self.bit // BLOCKS_EAST

    @property
    def east(self) -> int:
        """Block column, 0..7 (``gridbit % TERRAIN_GRID_BLOCK_MUL_Y``)."""
        return self.bit % BLOCKS_EAST


def _check_spacing(spacing_m: int) -> None:
    if not 1 <= spacing_m <= 65535:
        raise ValueError(f"grid_spacing must be an int in 1..65535 m, got {spacing_m}")


def mask_bits(mask: int) -> list[int]:
    """The set bits of a TERRAIN_REQUEST mask below bit 56, ascending (higher bits are not
    blocks: ``AP_Terrain::handle_terrain_data`` ignores gridbit >= 56)."""
    mask &= MASK_ALL
    return [bit for bit in range(BLOCKS_NORTH * BLOCKS_EAST) if mask >> bit & 1]


def request_blocks(lat_e7: int, lon_e7: int, spacing_m: int, mask: int) -> list[Block]:
    """The blocks a TERRAIN_REQUEST (grid SW corner, spacing, mask) asks for, by bit."""
    return [Block(int(lat_e7), int(lon_e7), int(spacing_m), bit) for bit in mask_bits(mask)]


def block_corner_e7(block: Block) -> tuple[int, int]:
    """SW corner (degE7) of a block: the grid corner moved 4 posts per block row/column."""
    lat, lon = offset_e7(block.lat_e7, block.lon_e7,
                         block.north * BLOCK_POSTS * float(block.spacing_m),
                         block.east * BLOCK_POSTS * float(block.spacing_m))
    return int(lat), int(lon)


def block_posts(block: Block) -> tuple[FloatArray, FloatArray]:
    """Degrees lat, lon ``(4, 4)`` of a block's posts, ``[x north, y east]``.

    ``AP_Terrain::handle_terrain_data`` stores ``data[x*4 + y]`` at grid post
    ``(4*north + x, 4*east + y)``; each post is placed from the grid corner in one
    ``offset_latlng`` step, as ArduPilot's ``create_terrain.py`` places them.
    """
    k = np.arange(BLOCK_POSTS)
    x = (block.north * BLOCK_POSTS + k)[:, None] * float(block.spacing_m)
    y = (block.east * BLOCK_POSTS + k)[None, :] * float(block.spacing_m)
    lat, lon = offset_e7(block.lat_e7, block.lon_e7, x, y)
    lat, lon = np.broadcast_arrays(lat, lon)
    return (lat * 1e-7).astype(np.float64), (lon * 1e-7).astype(np.float64)


def post_height_m(height_m: ArrayLike) -> NDArray[np.int16]:
    """Our DEM heights as TERRAIN_DATA carries them: int16 metres, rounded up (the vehicle's
    terrain is then never below ours; MAVProxy truncates). Finite input only."""
    h = np.ceil(np.asarray(height_m, dtype=np.float64))
    info = np.iinfo(np.int16)
    if np.any((h < info.min) | (h > info.max)):
        raise ValueError("terrain heights must lie within int16 metres")
    return h.astype(np.int16)


def block_heights(terrain: HeightSource, block: Block) -> NDArray[np.int16] | None:
    """The 16 heights (m AMSL, int16, ``data[x*4 + y]``) of a block from ``terrain``, or None
    when any post is a void or off the DEM (the block is then not sent at all: a partial
    block would be taken as ground truth)."""
    lat, lon = block_posts(block)
    heights = np.asarray(terrain.height(lat.ravel(), lon.ravel()), dtype=np.float64)
    if not np.all(np.isfinite(heights)):
        return None
    return post_height_m(heights)


def terrain_height(terrain: HeightSource, lat_deg: ArrayLike, lon_deg: ArrayLike,
                   spacing_m: int) -> FloatArray:
    """The terrain height (m AMSL) the vehicle computes at each position from the posts we
    serve (``AP_Terrain::height_amsl``): its 4 surrounding posts, int16 as sent, blended
    bilinearly (north first, then east). NaN where a post is a void or off ``terrain``.
    """
    lat_e7 = np.round(np.asarray(lat_deg, dtype=np.float64) * 1e7).astype(np.int64)
    lon_e7 = np.round(np.asarray(lon_deg, dtype=np.float64) * 1e7).astype(np.int64)
    info = grid_info(lat_e7, lon_e7, spacing_m)
    dx, dy = np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1])  # h00, h01, h10, h11
    lat, lon = offset_e7(info.grid_lat_e7[..., None], info.grid_lon_e7[..., None],
                         (info.idx_x[..., None] + dx) * float(spacing_m),
                         (info.idx_y[..., None] + dy) * float(spacing_m))
    raw = np.asarray(terrain.height(lat * 1e-7, lon * 1e-7), dtype=np.float64)
    posts = np.where(np.isfinite(raw), np.ceil(raw), np.nan)
    fx, fy = info.frac_x, info.frac_y
    avg1 = (1.0 - fx) * posts[..., 0] + fx * posts[..., 2]
    avg2 = (1.0 - fx) * posts[..., 1] + fx * posts[..., 3]
    return (1.0 - fy) * avg1 + fy * avg2
