"""The simulated vehicle's own terrain database, as ArduPilot's AP_Terrain keeps and fills it.

What it models (libraries/AP_Terrain: AP_Terrain.cpp, TerrainGCS.cpp, TerrainUtil.cpp,
TerrainMission.cpp), with the grid geometry from ``gcs_planner.terrain.ardupilot_grid``:

- Grids of 28x32 posts (``grid_block``) in an LRU memory cache of 12
  (``TERRAIN_GRID_BLOCK_CACHE_SIZE``, ``find_grid_cache``); a grid pushed out is kept on
  "disk" and read back when looked up again (the terrain folder; disk I/O is instant here).
  Looking a point up creates its grid empty, so it is then requested: that is how
  TERRAIN_CHECK, the mission check and the surrounding tiles pull data in.
- ``height_amsl``: the four posts around the point, bilinear, false when one of their 4x4
  blocks is missing (``AP_Terrain::height_amsl``).
- ``send_request``: at most one TERRAIN_REQUEST per 2 s, for the first grid with blocks
  missing among: the current one, the 3x3 around it (0.7 grid apart), the cached ones.
- TERRAIN_DATA fills one 4x4 block of a cached grid (``handle_terrain_data``); data for a
  grid not in the cache is ignored.
- TERRAIN_REPORT (``send_terrain_report``) and the pre-arm check (``pre_arm_checks``: nothing
  pending, heights known here and at home, every mission waypoint's five points loaded).
- The 1 Hz ``update``: home and current heights, ``update_mission_data``,
  ``update_surrounding_tiles``.

Not modelled: the reference offset (TERRAIN_OFS_MAX; it cancels in Copter's
terrain-relative-to-home navigation), rally points, the dirty-grid count while a disk write
is pending, TERRAIN_OPTIONS.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from gcs_planner.link.mav import Message, mavlink
from gcs_planner.mission.commands import NAV_WAYPOINT
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Home
from gcs_planner.terrain.ardupilot_grid import (
    BLOCK_POSTS,
    BLOCKS_EAST,
    BLOCKS_NORTH,
    MASK_ALL,
    Block,
    grid_bitnum,
    grid_info,
    offset_e7,
)

__all__ = ["TerrainDatabase", "VehiclePosition", "CACHE_GRIDS", "REQUEST_GAP_S"]

CACHE_GRIDS = 12  # TERRAIN_GRID_BLOCK_CACHE_SIZE
REQUEST_GAP_S = 2.0  # send_request: "did we request recently?" (2000 ms per channel)
_GRID_NORTH = BLOCKS_NORTH * BLOCK_POSTS  # TERRAIN_GRID_BLOCK_SIZE_X, 28 posts
_GRID_EAST = BLOCKS_EAST * BLOCK_POSTS  # TERRAIN_GRID_BLOCK_SIZE_Y, 32 posts
_SURROUND = 0.7  # send_request / update_surrounding_tiles: neighbours 0.7 grid away
_RING_SPACINGS = 10  # update_mission_data: 4 points 10 spacings from each waypoint
_RING_BEARINGS = (45.0, 135.0, 225.0, 315.0)
_MISSION_BATCH = 20  # update_mission_data: "don't do more than 20 waypoints at a time"
_SPLINE_WAYPOINT = mavlink.MAV_CMD_NAV_SPLINE_WAYPOINT

Key = tuple[int, int]  # grid SW corner, degE7


@dataclass(slots=True)
class _Grid:
    """``grid_block``: which 4x4 blocks are filled (56-bit ``bitmap``) and the int16 heights
    ``[x north, y east]`` of its 28x32 posts."""

    bitmap: int = 0
    heights: NDArray[np.int16] = field(
        default_factory=lambda: np.zeros((_GRID_NORTH, _GRID_EAST), dtype=np.int16))


@dataclass(frozen=True, slots=True)
class VehiclePosition:
    """Where the vehicle is (degE7 and metres AMSL) and its home, for reports and updates."""

    lat_e7: int
    lon_e7: int
    alt_amsl_m: float
    home: Home


class TerrainDatabase:
    """One vehicle's terrain database (``AP_Terrain``) at ``spacing_m`` (TERRAIN_SPACING).

    Driven by the vehicle: ``request`` when its TERRAIN_REQUEST stream is due, ``on_data``
    for TERRAIN_DATA, ``report`` for TERRAIN_REPORT, ``update`` once a second. Holds no
    clock; ``now`` is the caller's (real) time, as for the vehicle's other streams.
    """

    def __init__(self, spacing_m: int = 100) -> None:
        grid_info(0, 0, spacing_m)  # ValueError naming the allowed range
        self.spacing_m = spacing_m
        self._cache: OrderedDict[Key, _Grid] = OrderedDict()  # oldest access first
        self._disk: dict[Key, _Grid] = {}
        self._last_request_s = -math.inf
        self.requests_sent = 0
        self._have_home_height = False
        self._current_height: float | None = None  # last_current_loc_height
        self._mission_version: int | None = None
        self._next_index = 0  # next_mission_index (0: every waypoint checked)
        self._next_pos = 0  # next_mission_pos

    # --- the grid cache ------------------------------------------------------------------
    def _find(self, key: Key) -> _Grid:
        """``find_grid_cache``: the cached grid, else the oldest slot reused for it (read
        back from disk if it was ever filled)."""
        grid = self._cache.get(key)
        if grid is not None:
            self._cache.move_to_end(key)
            return grid
        if len(self._cache) >= CACHE_GRIDS:
            old_key, old = self._cache.popitem(last=False)
            if old.bitmap:
                self._disk[old_key] = old
        grid = self._disk.pop(key, None) or _Grid()
        self._cache[key] = grid
        return grid

    def height_amsl(self, lat_e7: int, lon_e7: int) -> float | None:
        """``AP_Terrain::height_amsl``: metres AMSL from the four posts around the point
        (bilinear, north then east, in float32 as the firmware's ``float``); None when a
        post's block is missing. Creates the point's grid in the cache, as it does."""
        info = grid_info(lat_e7, lon_e7, self.spacing_m)
        grid = self._find((int(info.grid_lat_e7), int(info.grid_lon_e7)))
        x, y = int(info.idx_x), int(info.idx_y)
        bits = grid_bitnum([x, x, x + 1, x + 1], [y, y + 1, y, y + 1])
        if any(not grid.bitmap >> int(bit) & 1 for bit in bits):
            return None
        h = grid.heights
        fx, fy = np.float32(info.frac_x), np.float32(info.frac_y)
        one = np.float32(1.0)
        avg1 = (one - fx) * np.float32(h[x, y]) + fx * np.float32(h[x + 1, y])
        avg2 = (one - fx) * np.float32(h[x, y + 1]) + fx * np.float32(h[x + 1, y + 1])
        return float((one - fy) * avg1 + fy * avg2)

    def statistics(self) -> tuple[int, int]:
        """``get_statistics``: (pending, loaded) 4x4 blocks over the grids in memory."""
        loaded = sum(grid.bitmap.bit_count() for grid in self._cache.values())
        return len(self._cache) * BLOCKS_NORTH * BLOCKS_EAST - loaded, loaded

    # --- the protocol --------------------------------------------------------------------
    def on_data(self, msg: Message) -> bool:
        """``handle_terrain_data``: store one 4x4 block of a cached grid; False (ignored) for
        another spacing, gridbit >= 56, or a grid not in the cache."""
        key = (msg.lat, msg.lon)
        if (msg.grid_spacing != self.spacing_m or not 0 <= msg.gridbit < BLOCKS_NORTH
                * BLOCKS_EAST or key not in self._cache):
            return False
        grid = self._cache[key]
        block = Block(msg.lat, msg.lon, self.spacing_m, msg.gridbit)
        x, y = block.north * BLOCK_POSTS, block.east * BLOCK_POSTS
        data = np.asarray(msg.data, dtype=np.int16).reshape(BLOCK_POSTS, BLOCK_POSTS)
        grid.heights[x:x + BLOCK_POSTS, y:y + BLOCK_POSTS] = data
        grid.bitmap |= 1 << msg.gridbit
        return True

    def _grid_key(self, lat_e7: int, lon_e7: int) -> Key:
        info = grid_info(lat_e7, lon_e7, self.spacing_m)
        return int(info.grid_lat_e7), int(info.grid_lon_e7)

    def _around(self, lat_e7: int, lon_e7: int) -> list[tuple[int, int]]:
        """The 3x3 points 0.7 grid apart around a position (``send_request``,
        ``update_surrounding_tiles``), x north outer, y east inner."""
        out = []
        for x in (-1, 0, 1):
            for y in (-1, 0, 1):
                lat, lon = offset_e7(lat_e7, lon_e7, x * _GRID_NORTH * _SURROUND * self.spacing_m,
                                     y * _GRID_EAST * _SURROUND * self.spacing_m)
                out.append((int(lat), int(lon)))
        return out

    def request(self, now: float, lat_e7: int, lon_e7: int) -> Message | None:
        """``send_request``: TERRAIN_REQUEST (grid SW corner, spacing, mask of the blocks
        still missing) for the first grid not full, or None when one went out less than
        2 s ago or nothing is missing."""
        if now - self._last_request_s < REQUEST_GAP_S:
            return None
        here = self._grid_key(lat_e7, lon_e7)
        keys = [here, *(self._grid_key(*p) for p in self._around(lat_e7, lon_e7))]
        for key in [*keys, *list(self._cache), here]:
            grid = self._find(key)
            if grid.bitmap & MASK_ALL != MASK_ALL:
                self._last_request_s = now
                self.requests_sent += 1
                return mavlink.MAVLink_terrain_request_message(
                    key[0], key[1], self.spacing_m, MASK_ALL & ~grid.bitmap)
        return None

    def report(self, lat_e7: int, lon_e7: int, here: VehiclePosition | None, *,
               extrapolate: bool) -> Message:
        """``send_terrain_report`` for a point: spacing non-zero only when the heights there
        and at home are known; ``current_height`` the vehicle's height above that terrain
        (relative to home, as ``height_above_terrain``). Without data SITL reports
        ``terrain_height`` 0 and the vehicle's AMSL altitude (measured, May 2025 build)."""
        terrain = home_terrain = 0.0
        spacing = 0
        point = self.height_amsl(lat_e7, lon_e7)
        home = None if here is None else self.height_amsl(here.home.lat_e7, here.home.lon_e7)
        if here is not None and point is not None and home is not None:
            terrain, home_terrain, spacing = point, home, self.spacing_m
        elif extrapolate and self._current_height is not None:
            terrain = self._current_height
        pending, loaded = self.statistics()
        if here is None:
            current = 0.0
        elif spacing == 0 and not (extrapolate and self._current_height is not None):
            current = here.alt_amsl_m
        else:
            current = here.alt_amsl_m - here.home.alt_amsl_m + home_terrain - terrain
        return mavlink.MAVLink_terrain_report_message(lat_e7, lon_e7, spacing, terrain, current,
                                                      pending, loaded)

    # --- the vehicle's use of it ---------------------------------------------------------
    def update(self, here: VehiclePosition, mission: list[MissionItem],
               mission_version: int) -> None:
        """``AP_Terrain::update`` (1 Hz): heights at home and here (kept for extrapolation),
        the mission's waypoints, the surrounding tiles."""
        home = here.home
        self._have_home_height |= self.height_amsl(home.lat_e7, home.lon_e7) is not None
        height = self.height_amsl(here.lat_e7, here.lon_e7)
        if height is not None:
            self._current_height = height
        self._update_mission(mission, mission_version)
        for lat, lon in self._around(here.lat_e7, here.lon_e7):
            self.height_amsl(lat, lon)

    def _update_mission(self, mission: list[MissionItem], version: int) -> None:
        """``update_mission_data``: look up five points per waypoint (the point and four at
        10 spacings on the diagonals), waiting while blocks are pending; a changed mission
        starts again at item 1."""
        if version != self._mission_version:
            self._mission_version, self._next_index, self._next_pos = version, 1, 0
        if self._next_index == 0 or self.statistics()[0]:
            return
        for _ in range(_MISSION_BATCH):
            while self._next_index < len(mission) and not _checked(mission[self._next_index]):
                self._next_index += 1
            if self._next_index >= len(mission):
                self._next_index = self._next_pos = 0
                return
            item = mission[self._next_index]
            lat, lon = item.x, item.y
            if self._next_pos != len(_RING_BEARINGS):
                bearing = math.radians(_RING_BEARINGS[self._next_pos])
                distance = _RING_SPACINGS * self.spacing_m
                lat, lon = (int(v) for v in offset_e7(lat, lon, math.cos(bearing) * distance,
                                                      math.sin(bearing) * distance))
            if self.height_amsl(lat, lon) is None:
                return  # requested meanwhile; checked again next time
            self._next_pos += 1
            if self._next_pos > len(_RING_BEARINGS):
                self._next_index, self._next_pos = self._next_index + 1, 0

    def ready(self) -> bool:
        """``AP_Terrain::pre_arm_checks``: nothing pending, heights known here and at home,
        every mission waypoint checked ("waiting for terrain data" otherwise)."""
        return (self.statistics()[0] == 0 and self._current_height is not None
                and self._have_home_height and self._next_index == 0
                and self._mission_version is not None)

    def follow_datum(self, lat_e7: int, lon_e7: int, home: Home) -> float | None:
        """The AMSL altitude a terrain-frame altitude of 0 means here: home altitude plus
        the terrain's rise from home (``height_terrain_difference_home``, extrapolated from
        the last known height here as ``AC_WPNav::get_terrain_offset`` asks); None without
        the height at home or any height here."""
        home_height = self.height_amsl(home.lat_e7, home.lon_e7)
        if home_height is None:
            return None
        height = self.height_amsl(lat_e7, lon_e7)
        if height is None:
            height = self._current_height
        else:
            self._current_height = height
        return None if height is None else home.alt_amsl_m + height - home_height


def _checked(item: MissionItem) -> bool:
    """Items whose terrain ``update_mission_data`` fetches: waypoints with a position."""
    return item.command in (NAV_WAYPOINT, _SPLINE_WAYPOINT) and not (item.x == 0 and item.y == 0)

