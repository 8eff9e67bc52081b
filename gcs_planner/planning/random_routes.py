"""Seeded random routes over a DEM, for tests and benchmarks that must not pick easy ground.

A hand-picked route shows what its author thought of; a uniform draw mostly lands on gentle
ground (or, on a coastal tile, on the sea), where any planner looks safe. ``random_routes``
draws straight start -> goal lines that

- are ``min_m``..``max_m`` long, both ends at least ``edge_m`` inside the terrain's bounds, so
  the corridor the planner builds around the line (at most 2 km wide) stays on the tile;
- have ground data on the whole line, sampled every <= half the DEM spacing (the step the
  planner and the clearance checks use), so a refusal means the planner said no, not that
  the route ran off the data;
- go over high relief: each route is the highest-relief one (height range along the line) of
  ``draws`` such lines, counting only lines whose relief is at least ``min_relief_m``.

Everything comes from ``rng`` in a fixed order, so the same seed gives the same routes.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from gcs_planner.geo import RouteFrame, route_to_geodetic
from gcs_planner.planning.route import Endpoint
from gcs_planner.terrain.dem import Terrain, local_radii_m

__all__ = ["RouteLine", "random_routes", "route_line"]

_ATTEMPTS_PER_ROUTE = 2000  # draws before giving up on a tile that has no such ground


@dataclass(frozen=True, slots=True)
class RouteLine:
    """The straight line of a route on the DEM: its length and the ground along it."""

    length_m: float
    ground_m: np.ndarray  # heights sampled every <= half the DEM spacing, ends included

    @property
    def has_data(self) -> bool:
        return bool(np.isfinite(self.ground_m).all())

    @property
    def relief_m(self) -> float:
        """Height range along the line, metres (NaN if part of it has no data)."""
        return float(np.ptp(self.ground_m)) if self.has_data else math.nan


def route_line(terrain: Terrain, start: Endpoint, goal: Endpoint) -> RouteLine:
    """Ground along the straight start -> goal line (the route frame's x axis), sampled every
    <= ``0.5 * terrain.min_spacing_m``."""
    frame = RouteFrame.from_endpoints(start.lat, start.lon, goal.lat, goal.lon)
    step = 0.5 * terrain.min_spacing_m
    x = np.linspace(0.0, frame.length_m, math.ceil(frame.length_m / step) + 1)
    lat, lon, _ = route_to_geodetic(x, 0.0, 0.0, frame)
    return RouteLine(frame.length_m, np.asarray(terrain.height(lat, lon), dtype=np.float64))


def random_routes(terrain: Terrain, rng: np.random.Generator, count: int, *,
                  min_m: float = 2000.0, max_m: float = 8000.0, edge_m: float = 3000.0,
                  min_relief_m: float = 150.0, draws: int = 4
                  ) -> Iterator[tuple[Endpoint, Endpoint]]:
    """``count`` (start, goal) pairs over high relief (see the module docstring).

    Starts are uniform in the bounds shrunk by ``edge_m``, bearings uniform, lengths uniform
    in ``min_m..max_m``; a line is a candidate when its goal is also ``edge_m`` inside, its
    ground has no void and its relief is >= ``min_relief_m``. Each route is the top-relief
    candidate of ``draws``. Endpoints are 50 m above ground (``Endpoint``'s default).

    Raises ``ValueError`` for bad arguments or a terrain too small for the edge and length
    (at once), and when 2000 draws in a row give no candidate (terrain too flat or void).
    """
    if count < 0 or draws < 1:
        raise ValueError(f"need count >= 0 and draws >= 1, got {count}, {draws}")
    if not 0 < min_m <= max_m or edge_m < 0 or min_relief_m < 0:
        raise ValueError(f"need 0 < min_m <= max_m, edge_m >= 0, min_relief_m >= 0; got "
                         f"{min_m}, {max_m}, {edge_m}, {min_relief_m}")
    b = terrain.bounds
    # The smallest radii over the bounds, so no end is closer than edge_m anywhere on the tile.
    poleward, equatorward = sorted((b.south, b.north), key=abs, reverse=True)
    equatorward = 0.0 if b.south < 0.0 < b.north else equatorward
    meridian, parallel = local_radii_m(equatorward)[0], local_radii_m(poleward)[1]
    edge_lat = math.degrees(edge_m / meridian)
    edge_lon = math.degrees(edge_m / parallel)
    south, north = b.south + edge_lat, b.north - edge_lat
    west, east = b.west + edge_lon, b.east - edge_lon
    span = max(math.radians(north - south) * meridian, math.radians(east - west) * parallel)
    if not (south < north and west < east and span >= min_m):
        raise ValueError(f"the terrain ({b}) has no room for a {min_m:g} m route "
                         f"{edge_m:g} m from its edges")
    return _routes(terrain, rng, count, (south, west, north, east), (min_m, max_m),
                   min_relief_m, draws)


def _routes(terrain: Terrain, rng: np.random.Generator, count: int,
            box: tuple[float, float, float, float], lengths: tuple[float, float],
            min_relief_m: float, draws: int) -> Iterator[tuple[Endpoint, Endpoint]]:
    south, west, north, east = box
    for _ in range(count):
        best: tuple[float, Endpoint, Endpoint] | None = None
        found = 0
        for _ in range(_ATTEMPTS_PER_ROUTE):
            lat = float(rng.uniform(south, north))
            lon = float(rng.uniform(west, east))
            length = float(rng.uniform(*lengths))
            bearing = float(rng.uniform(0.0, 360.0))
            frame = RouteFrame(lat, lon, lat, lon, bearing, length)  # only start, bearing used
            lat1, lon1, _ = (float(v) for v in route_to_geodetic(length, 0.0, 0.0, frame))
            if not (south <= lat1 <= north and west <= lon1 <= east):
                continue
            start, goal = Endpoint(lat, lon), Endpoint(lat1, lon1)
            relief = route_line(terrain, start, goal).relief_m
            if not relief >= min_relief_m:  # NaN: the line crosses a void
                continue
            if best is None or relief > best[0]:
                best = (relief, start, goal)
            found += 1
            if found == draws:
                break
        if best is None:
            raise ValueError(f"no {lengths[0]:g}-{lengths[1]:g} m line with ground data and "
                             f">= {min_relief_m:g} m of relief in {_ATTEMPTS_PER_ROUTE} draws")
        yield best[1], best[2]
