"""What a vehicle flying a terrain-frame leg (MAV_FRAME_GLOBAL_TERRAIN_ALT) holds to.

ArduPilot does not fly a terrain-frame leg as a straight line between two AMSL heights. Its
navigator (``AC_WPNav::update_wpnav``, ``advance_wp_target_along_track``) moves the target
along the straight 3-D segment from origin to destination in a frame whose z is the height
above terrain, so the target height above terrain changes linearly with the distance along
the leg, and adds ``AC_WPNav::get_terrain_offset`` to it: the vehicle's terrain height
under its position relative to home (``AP_Terrain::height_above_terrain`` and
``height_terrain_difference_home``). Its terrain is its own database
(``AP_Terrain::height_amsl``): int16 heights on grid posts ``TERRAIN_SPACING`` metres apart
(default 100 m) north and east of the integer-degree corner below the point
(``AP_Terrain::calculate_grid_info``), filled by the ground station (TERRAIN_DATA) and
interpolated bilinearly within the four posts around the point. So, in our DEM's heights,
the vehicle flies

    alt(t) = V(p(t)) + agl_a + t (agl_b - agl_a) + (home_amsl - V(home))

for the leg fraction t, V the bilinear surface of the vehicle's posts. ``offset_m`` below is
the last term: zero when the vehicle's terrain at home equals the altitude it armed at.

This module holds the small interface to the vehicle's grid (``VehicleTerrain``), our DEM
as the vehicle holds it once we serve it (``ServedTerrain``, on ``terrain.ardupilot_grid``'s
geometry and int16 heights), the vehicle's height as ``AP_Terrain::height_amsl`` computes
it (``vehicle_height``), and the description
of which legs follow terrain (``FollowedLegs``) that ``terrain.clearance.segment_clearance``
takes to give the exact clearance of the flown profile over our full-resolution DEM.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gcs_planner.terrain.ardupilot_grid import (
    BLOCK_POSTS,
    BLOCKS_EAST,
    BLOCKS_NORTH,
    GRID_SPACING_EAST,
    GRID_SPACING_NORTH,
    Block,
    block_heights,
    distance_ne_m,
    offset_e7,
)
from gcs_planner.terrain.dem import HeightSource
from gcs_planner.terrain.interp import cell_bilinear

__all__ = ["VehicleTerrain", "ServedTerrain", "FollowedLegs", "vehicle_height",
           "served_terrain", "grid_cell", "MAX_PIECE_M", "DEFAULT_SPACING_M"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

DEFAULT_SPACING_M = 100
"""``TERRAIN_SPACING``'s default (``AP_Terrain::var_info``), the spacing we assume when the
vehicle has not asked us for terrain."""
_E7 = 10_000_000

MAX_PIECE_M = 500.0
"""Terrain-following legs are also cut every this many metres. The vehicle's post rows are
lines of latitude, so its north index is linear along a leg; its east index scales with the
cosine of the latitude and bends by about 1 cm over a 1 km leg at 45 degrees (f'' L^2 / 8),
which over pieces of at most 500 m stays below 3 mm: the exact walk takes both indices
linear along each piece."""


class VehicleTerrain(Protocol):
    """The vehicle's terrain database, as ``AP_Terrain`` indexes it.

    Posts lie on a grid per integer-degree cell ``(lat_deg, lon_deg)`` (its SW corner):
    post ``(x, y)`` is ``x`` spacings north and ``y`` spacings east of that corner. The
    posts are stored in grid blocks every ``block_posts`` posts, each placed from its own
    corner, so the two copies of a post shared by neighbouring blocks need not agree: a
    point's four posts come from the block holding it (``calculate_grid_info``).
    """

    @property
    def spacing_m(self) -> int:
        """``TERRAIN_SPACING``: metres between posts."""
        ...

    @property
    def block_posts(self) -> tuple[int, int]:
        """Posts (north, east) from one grid block's corner to the next."""
        ...

    def post_index(self, lat: FloatArray, lon: FloatArray, lat_deg: IntArray,
                   lon_deg: IntArray) -> tuple[FloatArray, FloatArray]:
        """Fractional post indices (north ``x``, east ``y``) of points (degrees) in the grid
        of the given degree cells (``AP_Terrain::calculate_grid_info``: idx + frac)."""
        ...

    def post_heights(self, lat_deg: int, lon_deg: int, block: tuple[int, int], x0: int,
                     y0: int, nx: int, ny: int) -> FloatArray:
        """(nx, ny) heights (metres) of posts ``x0..x0+nx-1`` north, ``y0..y0+ny-1`` east
        of one cell as grid block ``block`` (north, east count) stores them; NaN where the
        vehicle has no data."""
        ...


def grid_cell(lat: ArrayLike, lon: ArrayLike) -> tuple[IntArray, IntArray]:
    """The integer-degree cell ArduPilot grids a point in: floor of lat and lon, as
    ``calculate_grid_info`` rounds degE7 towards minus infinity."""
    return (np.floor(np.asarray(lat, dtype=np.float64)).astype(np.int64),
            np.floor(np.asarray(lon, dtype=np.float64)).astype(np.int64))


def vehicle_height(vehicle: VehicleTerrain, lat: ArrayLike, lon: ArrayLike) -> FloatArray:
    """The vehicle's terrain height (metres) at points (degrees), ``AP_Terrain::height_amsl``.

    The cell's four posts around the point, interpolated bilinearly in the point's fractions
    north and east (ArduPilot's ``avg1``/``avg2``/``avg``, the same surface as
    ``terrain.interp.cell_bilinear``); NaN where a post is missing, as ``height_amsl``
    returns false. Any broadcastable shapes.
    """
    la, lo = np.broadcast_arrays(np.asarray(lat, dtype=np.float64),
                                 np.asarray(lon, dtype=np.float64))
    flat_lat, flat_lon = la.ravel(), lo.ravel()
    cell_lat, cell_lon = grid_cell(flat_lat, flat_lon)
    x, y = vehicle.post_index(flat_lat, flat_lon, cell_lat, cell_lon)
    ix, iy = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    bn, be = vehicle.block_posts
    out = np.full(flat_lat.shape, np.nan)
    keys = np.column_stack([cell_lat, cell_lon, ix // bn, iy // be])
    for key in np.unique(keys, axis=0):
        sel = np.flatnonzero((keys == key).all(axis=1))
        x0, y0 = int(ix[sel].min()), int(iy[sel].min())
        patch = vehicle.post_heights(int(key[0]), int(key[1]), (int(key[2]), int(key[3])),
                                     x0, y0, int(ix[sel].max()) - x0 + 2,
                                     int(iy[sel].max()) - y0 + 2)
        px, py = ix[sel] - x0, iy[sel] - y0
        out[sel] = cell_bilinear(patch[px, py], patch[px, py + 1], patch[px + 1, py],
                                 patch[px + 1, py + 1], x[sel] - ix[sel], y[sel] - iy[sel])
    return out.reshape(la.shape)


@dataclass(frozen=True, eq=False)
class ServedTerrain:
    """Our DEM as the vehicle holds it once we serve it: every 4x4 block as TERRAIN_DATA
    carries it (``ardupilot_grid.block_heights``: int16 metres rounded up, a block touching
    a void or the DEM's edge not sent), indexed as ``AP_Terrain::calculate_grid_info``
    indexes it (``ardupilot_grid.distance_ne_m`` from the degree corner, at the vehicle's
    1e-7 degree positions). A ``VehicleTerrain``; grid blocks are built on first use and kept.
    """

    terrain: HeightSource
    spacing_m: int = DEFAULT_SPACING_M
    _grids: dict[tuple[int, int, int, int], FloatArray] = field(
        default_factory=dict, repr=False, compare=False)

    @property
    def block_posts(self) -> tuple[int, int]:
        return GRID_SPACING_NORTH, GRID_SPACING_EAST

    def post_index(self, lat: FloatArray, lon: FloatArray, lat_deg: IntArray,
                   lon_deg: IntArray) -> tuple[FloatArray, FloatArray]:
        lat_e7 = np.round(np.asarray(lat, dtype=np.float64) * 1e7).astype(np.int64)
        lon_e7 = np.round(np.asarray(lon, dtype=np.float64) * 1e7).astype(np.int64)
        north, east = distance_ne_m(np.asarray(lat_deg) * _E7, np.asarray(lon_deg) * _E7,
                                    lat_e7, lon_e7)
        return north / self.spacing_m, east / self.spacing_m

    def post_heights(self, lat_deg: int, lon_deg: int, block: tuple[int, int], x0: int,
                     y0: int, nx: int, ny: int) -> FloatArray:
        grid = self._grid(lat_deg, lon_deg, block)
        out = np.full((nx, ny), np.nan)
        lx, ly = x0 - block[0] * GRID_SPACING_NORTH, y0 - block[1] * GRID_SPACING_EAST
        rows, cols = grid.shape
        r0, r1, c0, c1 = max(lx, 0), min(lx + nx, rows), max(ly, 0), min(ly + ny, cols)
        if r0 < r1 and c0 < c1:
            out[r0 - lx:r1 - lx, c0 - ly:c1 - ly] = grid[r0:r1, c0:c1]
        return out

    def _grid(self, lat_deg: int, lon_deg: int, block: tuple[int, int]) -> FloatArray:
        """(28, 32) posts of one grid block, NaN for blocks not served."""
        key = (lat_deg, lon_deg, *block)
        if key not in self._grids:
            corner = offset_e7(lat_deg * _E7, lon_deg * _E7,
                               block[0] * GRID_SPACING_NORTH * float(self.spacing_m),
                               block[1] * GRID_SPACING_EAST * float(self.spacing_m))
            grid = np.full((BLOCKS_NORTH * BLOCK_POSTS, BLOCKS_EAST * BLOCK_POSTS), np.nan)
            for bit in range(BLOCKS_NORTH * BLOCKS_EAST):
                sub = Block(int(corner[0]), int(corner[1]), self.spacing_m, bit)
                data = block_heights(self.terrain, sub)
                if data is not None:
                    grid[sub.north * BLOCK_POSTS:(sub.north + 1) * BLOCK_POSTS,
                         sub.east * BLOCK_POSTS:(sub.east + 1) * BLOCK_POSTS] = (
                        data.reshape(BLOCK_POSTS, BLOCK_POSTS))
            self._grids[key] = grid
        return self._grids[key]


def served_terrain(terrain: HeightSource, spacing_m: int = DEFAULT_SPACING_M
                   ) -> ServedTerrain:
    """``terrain`` as a vehicle with ``TERRAIN_SPACING = spacing_m`` holds it once served."""
    return ServedTerrain(terrain, int(spacing_m))


@dataclass(frozen=True, slots=True)
class FollowedLegs:
    """Which legs of a ``segment_clearance`` call the vehicle flies above its own terrain.

    Attributes
    ----------
    vehicle : the vehicle's terrain database.
    agl_m : (L, 2) target heights above the vehicle's terrain at each leg's start and end,
        metres; a NaN row is a leg flown straight between its AMSL ends. Read-only copy.
    offset_m : home AMSL minus the vehicle's terrain at home, metres, added to every
        terrain-following altitude (the vehicle holds terrain heights relative to home:
        ``AP_Terrain::height_terrain_difference_home``).
    """

    vehicle: VehicleTerrain
    agl_m: FloatArray
    offset_m: float = 0.0

    def __post_init__(self) -> None:
        agl = np.array(self.agl_m, dtype=np.float64).reshape(-1, 2)
        agl.setflags(write=False)
        object.__setattr__(self, "agl_m", agl)
        if not np.isfinite(self.offset_m):
            raise ValueError(f"offset_m must be finite, got {self.offset_m}")

    @property
    def legs(self) -> NDArray[np.bool_]:
        """(L,) True for the legs that follow terrain."""
        return np.asarray(~np.isnan(self.agl_m).any(axis=1), dtype=bool)
