"""The DEM resampled once onto a route-aligned grid, so the optimizer's lookups stay fast.

The grid (``HeightGrid`` in the route frame: x along the route, y across it) holds the DEM
height at each post, half a DEM spacing apart; it sets the search box and seeds the
population. The ground the cost function checks comes from ``upper_columns``: at the fixed x
of every plane and segment sample, a profile across the corridor that is never below the DEM
anywhere on that line (the DEM height at each post, raised by the most the DEM rises above
the straight chords to its neighbours, found exactly by ``terrain.clearance``). So the
optimizer cannot cut a crest it checks; it only tends to lift over ground that is not quite
as high as the profile says, by the few metres a crest rises above a chord. Void or missing
posts become a wall far above the terrain, so paths avoid them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs_planner.geo import RouteFrame, route_to_geodetic
from gcs_planner.terrain.clearance import segment_clearance
from gcs_planner.terrain.dem import Terrain
from gcs_planner.terrain.grid import HeightGrid

__all__ = ["Corridor", "build_corridor", "WALL_ABOVE_M"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

WALL_ABOVE_M = 5000.0
"""How far above the highest known ground void/outside posts are put."""


@dataclass(frozen=True, slots=True, eq=False)
class Corridor:
    """The DEM resampled onto a route-aligned grid.

    Attributes
    ----------
    frame : the route frame the grid lives in.
    grid : DEM heights (metres AMSL, voids walled) on posts ``spacing_m`` apart, x in
        ``[-spacing_m, length + spacing_m]`` and y in ``[-width_m/2, width_m/2]``.
    unknown : (rows, cols) True where a post, or a grid cell touching it, has no DEM height.
    width_m, spacing_m : corridor width across the route and post spacing, metres.
    known_min_m, known_max_m : lowest and highest height over known posts, metres.
    terrain : the DEM the grid was resampled from.
    """

    frame: RouteFrame
    grid: HeightGrid
    unknown: BoolArray
    width_m: float
    spacing_m: float
    known_min_m: float
    known_max_m: float
    terrain: Terrain

    @property
    def wall_m(self) -> float:
        """The height void/outside posts were given, metres."""
        return self.known_max_m + WALL_ABOVE_M

    def upper_columns(self, xs: FloatArray) -> FloatArray:
        """(len(xs), rows) ground across the corridor at route x = ``xs``, on the grid's rows.

        Linear interpolation along each column is never below the DEM on that column's line:
        each post holds the DEM height plus the largest rise of the DEM above the straight
        chord of either interval next to it (``segment_clearance`` of the chords, exact on the
        bilinear DEM). Posts next to a void or outside the DEM get the wall.
        """
        g = self.grid
        ys = g.y0 + g.dy * np.arange(g.shape[0])
        gx, gy = np.meshgrid(np.asarray(xs, dtype=np.float64), ys, indexing="ij")
        lat, lon, _ = route_to_geodetic(gx, gy, 0.0, self.frame)
        z = self.terrain.height(lat, lon)
        wall = np.isnan(z)
        posts = np.stack([lat, lon, np.where(wall, 0.0, z)], axis=-1)  # (k, rows, 3)
        # chord j of column k joins posts j and j+1
        clear = segment_clearance(posts[:, :-1].reshape(-1, 3), posts[:, 1:].reshape(-1, 3),
                                  self.terrain)
        rise = -clear.min_clearance_m.reshape(gx.shape[0], -1)
        void = clear.unknown.reshape(rise.shape) | np.isnan(rise)
        lift = np.zeros(gx.shape)
        lift[:, :-1] = np.fmax(lift[:, :-1], np.where(void, 0.0, rise))
        lift[:, 1:] = np.fmax(lift[:, 1:], np.where(void, 0.0, rise))
        wall[:, :-1] |= void
        wall[:, 1:] |= void
        return np.where(wall, self.wall_m, z + lift)


def _heights(terrain: Terrain, frame: RouteFrame, xs: FloatArray,
                  ys: FloatArray) -> FloatArray:
    """DEM heights (ny, nx) at route-frame posts ``xs`` x ``ys``; NaN for void/outside."""
    gx, gy = np.meshgrid(xs, ys)
    lat, lon, _ = route_to_geodetic(gx, gy, 0.0, frame)
    return terrain.height(lat, lon)


def build_corridor(terrain: Terrain, frame: RouteFrame, *, width_m: float,
                   spacing_m: float | None = None) -> Corridor:
    """Resample ``terrain`` onto a route-aligned grid.

    Parameters
    ----------
    terrain : a ``Dem`` or ``TileSet``.
    frame : the route frame.
    width_m : corridor width across the route, metres (> 0).
    spacing_m : grid post spacing, metres; default half the DEM's finest post spacing.

    Returns
    -------
    Corridor

    Raises
    ------
    ValueError
        If no post of the corridor has ground data (the caller names the points).
    """
    step = float(spacing_m) if spacing_m is not None else 0.5 * float(terrain.min_spacing_m)
    if not (width_m > 0 and step > 0):
        raise ValueError(f"width_m and spacing_m must be > 0, got {width_m}, {step}")
    nx = int(math.ceil((frame.length_m + 2 * step) / step)) + 1
    ny = max(2, int(math.ceil(width_m / step)) + 1)
    dy = width_m / (ny - 1)
    xs: FloatArray = -step + step * np.arange(nx, dtype=np.float64)
    ys: FloatArray = -0.5 * width_m + dy * np.arange(ny, dtype=np.float64)
    z = _heights(terrain, frame, xs, ys)
    void = np.isnan(z)
    if void.all():
        raise ValueError("the corridor has no ground data")
    low, high = float(np.nanmin(z)), float(np.nanmax(z))
    unknown = void.copy()  # a post is unknown if any cell around it has a void corner
    unknown[1:, :] |= void[:-1, :]
    unknown[:-1, :] |= void[1:, :]
    unknown[:, 1:] |= unknown[:, :-1].copy()
    unknown[:, :-1] |= unknown[:, 1:].copy()
    unknown.setflags(write=False)
    grid = HeightGrid(np.where(void, high + WALL_ABOVE_M, z), x0=-step, y0=-0.5 * width_m,
                      dx=step, dy=dy)
    return Corridor(frame, grid, unknown, float(width_m), step, low, high, terrain)
