"""The paper's two environments (ALGORITHMS.md section 4.4) as height grids.

Both maps are 200 m x 200 m with S = (1, 5, 10) and T = (201, 190, 70); the grids extend to
210 m so that T (x = 201) lies inside them. Ground is ``max(base, peaks)`` with building roofs
inside their footprints; peaks are ``h * exp(-((x - xc)/s)^2 - ((y - yc)/s)^2)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs_planner.terrain.dem import Dem, local_radii_m
from gcs_planner.terrain.grid import HeightGrid

__all__ = ["PaperEnvironment", "simple_environment", "complex_environment", "PAPER_ENVIRONMENTS",
           "PAPER_ORIGIN", "paper_dem", "local_to_geodetic", "geodetic_to_local"]

FloatArray = NDArray[np.float64]

START = (1.0, 5.0, 10.0)
GOAL = (201.0, 190.0, 70.0)
MAP_EXTENT_M = 210.0
GRID_SPACING_M = 0.5


@dataclass(frozen=True, slots=True)
class PaperEnvironment:
    """A paper scenario: terrain grid, start, goal and the box the waypoints live in."""

    name: str
    terrain: HeightGrid
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    y_bounds: tuple[float, float] = (0.0, 200.0)
    z_bounds: tuple[float, float] = (0.0, 200.0)


def _peaks(x: FloatArray, y: FloatArray, peaks: tuple[tuple[float, ...], ...]) -> FloatArray:
    """Gaussian mountains (xc, yc, height, spread), combined by maximum."""
    out = np.zeros(np.broadcast(x, y).shape)
    for xc, yc, height, spread in peaks:
        out = np.maximum(out, height * np.exp(-(((x - xc) / spread) ** 2)
                                               - ((y - yc) / spread) ** 2))
    return out


def _roofs(x: FloatArray, y: FloatArray, ground: FloatArray,
           boxes: tuple[tuple[float, ...], ...]) -> FloatArray:
    """Raise the ground to the roof height inside each (x0, x1, y0, y1, height) footprint."""
    for x0, x1, y0, y1, height in boxes:
        inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        ground = np.where(inside, np.maximum(ground, height), ground)
    return ground


SIMPLE_PEAKS = ((100.0, 100.0, 200.0, 20.0),)
COMPLEX_PEAKS = (
    (70.0, 78.0, 200.0, 14.5),   # A: 9 m north of the S-T line
    (135.0, 120.0, 200.0, 14.5),  # B: 9 m south of the S-T line
    (40.0, 150.0, 150.0, 22.0),  # C: closes wide northern detours
    (170.0, 45.0, 150.0, 22.0),  # D: closes wide southern detours
)
COMPLEX_BUILDINGS = (
    (58.0, 83.0, 21.0, 43.0, 110.0),     # narrows the pass south of A
    (123.0, 148.0, 155.0, 177.0, 110.0),  # narrows the pass north of B
)


def simple_ground(x: FloatArray, y: FloatArray) -> FloatArray:
    """Flat ground plus one 200 m mountain at (100, 100)."""
    return _peaks(x, y, SIMPLE_PEAKS)


def complex_ground(x: FloatArray, y: FloatArray) -> FloatArray:
    """Gently rolling base, four mountains and two 110 m buildings."""
    base = (2.0 + np.sin(0.05 * y + 1.0) + 0.8 * np.cos(0.04 * x)
            + 0.6 * np.sin(0.03 * np.sqrt(x**2 + y**2)))
    return _roofs(x, y, np.maximum(base, _peaks(x, y, COMPLEX_PEAKS)), COMPLEX_BUILDINGS)


def _environment(name: str, func) -> PaperEnvironment:
    grid = HeightGrid.from_function(func, 0.0, MAP_EXTENT_M, 0.0, MAP_EXTENT_M, GRID_SPACING_M)
    return PaperEnvironment(name=name, terrain=grid, start=START, goal=GOAL)


def simple_environment() -> PaperEnvironment:
    """The paper's section 4.2 map: one obstacle."""
    return _environment("simple", simple_ground)


def complex_environment() -> PaperEnvironment:
    """The paper's section 4.3 map: mountains and buildings."""
    return _environment("complex", complex_ground)


PAPER_ENVIRONMENTS = {"simple": simple_environment, "complex": complex_environment}


# Where the paper's maps are placed to fly them as missions: the map's (0, 0) corner, in the
# open North Atlantic like the embedded default tile, so nobody mistakes them for real ground.
PAPER_ORIGIN = (46.5, -30.5)


def _degrees_per_metre() -> tuple[float, float]:
    north, east = local_radii_m(PAPER_ORIGIN[0])
    return math.degrees(1.0 / north), math.degrees(1.0 / east)


def local_to_geodetic(x: FloatArray, y: FloatArray, z: FloatArray
                      ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Paper-map metres (x east, y north, z AMSL) to (lat, lon, alt AMSL) at ``PAPER_ORIGIN``.

    The mapping is linear (plate carree at the origin), so ``paper_dem`` gives exactly the
    grid's bilinear heights at the mapped points; over 210 m it differs from a geodesic
    projection by millimetres.
    """
    per_north, per_east = _degrees_per_metre()
    lat = PAPER_ORIGIN[0] + np.asarray(y, dtype=float) * per_north
    lon = PAPER_ORIGIN[1] + np.asarray(x, dtype=float) * per_east
    return lat, lon, np.asarray(z, dtype=float)


def geodetic_to_local(lat: FloatArray, lon: FloatArray, alt: FloatArray
                      ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The inverse of ``local_to_geodetic``."""
    per_north, per_east = _degrees_per_metre()
    x = (np.asarray(lon, dtype=float) - PAPER_ORIGIN[1]) / per_east
    y = (np.asarray(lat, dtype=float) - PAPER_ORIGIN[0]) / per_north
    return x, y, np.asarray(alt, dtype=float)


def paper_dem(env: PaperEnvironment) -> Dem:
    """The environment's grid as a DEM at ``PAPER_ORIGIN`` (rows flipped to north first)."""
    grid = env.terrain
    per_north, per_east = _degrees_per_metre()
    lat_top, lon_left, _ = local_to_geodetic(np.array(grid.x0), np.array(grid.y1),
                                             np.array(0.0))
    return Dem(grid.z[::-1], float(lat_top), float(lon_left), grid.dy * per_north,
               grid.dx * per_east, source=f"paper {env.name} environment (synthetic)",
               resolution=f"{grid.dx:g} m", vertical_datum="synthetic (metres AMSL)")
