"""Where a plane's route can begin and end: a clear climb-out, and the altitudes from which its
climb and sink limits can clear the terrain (issue 22 point 2: climb first, or refuse).

A copter climbs where it stands; a plane climbs out along a heading at no more than its
climb angle. So before the route is planned, ``plane_ends`` picks:

- the takeoff heading and altitude: among ``HEADINGS`` headings (the given one only, if the
  request names it) and takeoff altitudes from the requested start altitude up, the first
  whose climb-out stays above ground and whose circle at the top (WP_LOITER_RAD, flown at the
  takeoff altitude) keeps the required clearance all round; headings nearer the goal first;
- the altitude the route starts from at the top of the climb-out: no lower than every cone
  ``ground + required - distance * tan(climb)`` over the DEM posts near the line start-goal,
  the
  least altitude from which any path within the climb limit can clear them. Above the
  takeoff altitude, the plane climbs to it on that circle (NAV_LOITER_TO_ALT).
- the goal's altitudes: it finishes at the requested one, or higher where its circle there
  would not keep the clearance all round; it arrives at no lower than that and the same
  cone, and circles down (NAV_LOITER_TO_ALT) to finish, proven on the same circle;
- neither end more than 80 % of the climb limit over the straight line between them above
  the other: the higher end is kept, the lower one raised, and the plane circles up or down
  the rest there.

The cones are a necessary condition for a path, not a path: the planner then plans between
these ends and the exact verdict on the flown path (``mission.plane_track``) decides.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from gcs_planner.errors import InputError
from gcs_planner.mission.plane_landing import Approach
from gcs_planner.mission.plane_track import local_enu, moved, ring_pieces
from gcs_planner.terrain.dem import Dem, Terrain, TileSet, local_radii_m
from gcs_planner.terrain.projected import ProjectedDem
from gcs_planner.vehicles.flight_limits import PlaneFlight

__all__ = ["PlaneEnds", "plane_ends", "HEADINGS", "TAKEOFF_STEPS_M"]

HEADINGS = 16
_SLACK = 0.8  # the share of the climb limit the route may use to climb or sink between ends
TAKEOFF_STEPS_M = (0.0, 20.0, 40.0, 60.0, 100.0)
"""Takeoff altitudes tried above the requested start altitude."""

Point = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class PlaneEnds:
    """A plane route's ends: ``heading_deg`` and ``takeoff_m`` (above home) of the climb-out,
    ``top`` where it ends (lat, lon, alt AMSL), ``start_alt_m`` the altitude the route starts
    from over ``top`` (higher than the top: a climbing circle first), ``goal_alt_m`` the one
    it arrives at over the goal, ``finish_alt_m`` the one it finishes at there (the
    requested one, or the least at which its circle keeps the clearance all round; below
    the arrival: a descending circle first); ``approach`` its landing, if it lands (the
    goal is then the approach point)."""

    heading_deg: float
    takeoff_m: float
    top: Point
    start_alt_m: float
    goal_alt_m: float
    finish_alt_m: float
    approach: Approach | None = None

    @property
    def climbs_first(self) -> bool:
        return self.start_alt_m > self.top[2] + 0.5


def _cone(terrain: Terrain, at: Point, start: Point, goal: Point, band_m: float,
          required_m: float, climb_deg: float) -> float:
    """The least altitude over ``at`` from which a path climbing (or sinking) at most
    ``climb_deg`` keeps ``required_m`` over every DEM post within ``band_m`` of the straight
    line ``start`` -> ``goal`` (the ground the route is likely to cross)."""
    box = _box(start[:2], goal[:2], band_m)
    south, north, west, east = box
    best = -math.inf
    slope = math.tan(math.radians(climb_deg))
    rn, re = local_radii_m(at[0])
    ge, gn = local_enu(start, goal)
    length = max(math.hypot(ge, gn), 1e-6)
    for lat, lon, g in _posts_in(terrain, box):
        pn = np.radians(lat - start[0]) * rn
        pe = np.radians(lon - start[1]) * re
        along = np.clip((pe * ge + pn * gn) / length, 0.0, length)
        off = np.hypot(pe - along * ge / length, pn - along * gn / length)
        dn = np.radians(lat - at[0]) * rn
        de = np.radians(lon - at[1]) * re
        need = np.where(off <= band_m, g + required_m - np.hypot(dn, de) * slope, np.nan)
        if np.any(np.isfinite(need)):
            best = max(best, float(np.nanmax(need)))
    return best


FloatArray = NDArray[np.float64]


def _posts_in(terrain: Terrain, box: tuple[float, float, float, float]
              ) -> list[tuple[FloatArray, FloatArray, FloatArray]]:
    """(lat, lon, height) arrays of the DEM posts in ``box`` (south, north, west, east), per
    tile: a lat/lon tile's by its rows and columns, a projected grid's by the window of its
    posts around the box's corners mapped to it, kept if inside the box."""
    south, north, west, east = box
    out = []
    tiles = terrain.tiles if isinstance(terrain, TileSet) else (terrain,)
    for tile in tiles:
        if isinstance(tile, Dem):
            rows = np.arange(tile.heights.shape[0])
            cols = np.arange(tile.heights.shape[1])
            lats = tile.lat0 - rows * tile.dlat
            lons = tile.lon0 + cols * tile.dlon
            r = rows[(lats >= south) & (lats <= north)]
            c = cols[(lons >= west) & (lons <= east)]
            if r.size and c.size:
                lat, lon = np.meshgrid(lats[r], lons[c], indexing="ij")
                out.append((lat, lon, tile.heights[np.ix_(r, c)]))
        elif isinstance(tile, ProjectedDem):
            ri, ci = tile.grid_index(np.array([south, south, north, north]),
                                     np.array([west, east, west, east]))
            n_rows, n_cols = tile.shape
            r0 = max(int(np.floor(ri.min())) - 1, 0)
            r1 = min(int(np.ceil(ri.max())) + 1, n_rows - 1)
            c0 = max(int(np.floor(ci.min())) - 1, 0)
            c1 = min(int(np.ceil(ci.max())) + 1, n_cols - 1)
            if r0 > r1 or c0 > c1:
                continue
            r, c = np.mgrid[r0:r1 + 1, c0:c1 + 1]
            lat, lon = tile.post_lat_lon(r, c)
            inside = (lat >= south) & (lat <= north) & (lon >= west) & (lon <= east)
            out.append((lat, lon, np.where(inside, tile.heights[r0:r1 + 1, c0:c1 + 1],
                                           np.nan)))
    return out


def _box(start: tuple[float, float], goal: tuple[float, float], pad_m: float
         ) -> tuple[float, float, float, float]:
    rn, re = local_radii_m(start[0])
    dlat, dlon = math.degrees(pad_m / rn), math.degrees(pad_m / re)
    return (min(start[0], goal[0]) - dlat, max(start[0], goal[0]) + dlat,
            min(start[1], goal[1]) - dlon, max(start[1], goal[1]) + dlon)


def plane_ends(terrain: Terrain, home: Point, start_agl_m: float, goal: Point,
                flight: PlaneFlight, *, required_m: float, climb_deg: float, pad_m: float,
                margin_m: float = 5.0, heading_deg: float | None = None) -> PlaneEnds:
    """The ends of a plane's route (module docstring) from ``home`` (lat, lon, its ground
    AMSL), taking off to at least ``start_agl_m`` above it, to ``goal`` (lat, lon, requested
    altitude AMSL). The cones keep ``required_m`` plus ``margin_m`` (what the planner adds)
    over the posts within ``pad_m`` of the line start-goal; ``heading_deg`` fixes the
    takeoff heading. Raises InputError naming the best
    climb-out found when none is clear."""
    from gcs_planner.terrain.clearance.swath import swath_clearance

    lat, lon, ground = home
    toward = math.degrees(math.atan2(*local_enu(home, goal))) % 360.0
    if heading_deg is not None:
        headings = [heading_deg % 360.0]
    else:
        steps = [toward + k * 360.0 / HEADINGS for k in range(HEADINGS)]
        headings = sorted((h % 360.0 for h in steps),
                          key=lambda h: abs((h - toward + 180.0) % 360.0 - 180.0))
    takeoffs = [start_agl_m + step for step in TAKEOFF_STEPS_M]
    radius = flight.loiter_radius_m
    a, b, width, owner = [], [], [], []
    tops: list[tuple[float, float, Point]] = []
    for t in takeoffs:
        run = flight.takeoff_run_m(t)
        for h in headings:
            hr = math.radians(h)
            k = len(tops)
            lift = flight.ground_run_m
            top = moved(home, run * math.sin(hr), run * math.cos(hr), ground + t)
            tops.append((t, h, top))
            a.append(moved(home, lift * math.sin(hr), lift * math.cos(hr), ground))
            b.append(top)
            width.append(5.0)
            owner.append((k, 0))
            for ra, rb, rw, _ in ring_pieces(top, radius, top[2], flight):
                a.append(ra)
                b.append(rb)
                width.append(rw)
                owner.append((k, 1))
    clear = swath_clearance(np.array(a), np.array(b), terrain, half_width_m=np.array(width))
    low = np.where(np.isnan(clear.min_clearance_m) | clear.unknown, -np.inf,
                   clear.min_clearance_m)
    kind = np.array([o[1] for o in owner])
    which = np.array([o[0] for o in owner])
    climb_out = np.full(len(tops), np.inf)
    ring = np.full(len(tops), np.inf)
    np.minimum.at(climb_out, which[kind == 0], low[kind == 0])
    np.minimum.at(ring, which[kind == 1], low[kind == 1])
    ok = (climb_out >= 0.0) & (ring >= required_m)
    if not np.any(ok):
        score = np.minimum(climb_out, ring - required_m)
        best = int(np.argmax(score))
        t, h, _ = tops[best]
        raise InputError(
            f"no clear climb-out for a plane from the start: the best, heading {h:.0f} deg "
            f"to {t:g} m, climbs out {climb_out[best]:.1f} m above ground and circles "
            f"{ring[best]:.1f} m above it (required {required_m:g} m) at WP_LOITER_RAD "
            f"{radius:g} m", field="route.start" if heading_deg is None
            else "route.start.heading_deg")
    t, h, top = tops[int(np.flatnonzero(ok)[0])]
    need = required_m + margin_m
    start_alt = max(top[2], _cone(terrain, top, top, goal, pad_m, need, climb_deg))
    finish = max(goal[2], _ring_floor(terrain, goal, radius, flight, required_m))
    arrive = max(finish, _cone(terrain, goal, top, goal, pad_m, need, climb_deg))
    # one end far above the other: the route cannot climb or sink the difference at the
    # limit (the straight line is the shortest way), so it circles for the rest at the ends
    reach = math.hypot(*local_enu(top, goal)) * math.tan(math.radians(climb_deg)) * _SLACK
    arrive = max(arrive, start_alt - reach)
    start_alt = max(start_alt, arrive - reach)
    return PlaneEnds(h, t, top, math.ceil(start_alt), math.ceil(arrive), math.ceil(finish))


def _ring_floor(terrain: Terrain, centre: Point, radius: float, flight: PlaneFlight,
                required_m: float) -> float:
    """The least altitude at which a circle of ``radius`` around ``centre`` keeps
    ``required_m`` all round, exactly (``plane_track.ring_pieces``)."""
    from gcs_planner.terrain.clearance.swath import swath_clearance

    pieces = ring_pieces((*centre[:2], 0.0), radius, 0.0, flight)
    clear = swath_clearance(np.array([p[0] for p in pieces]), np.array([p[1] for p in pieces]),
                            terrain, half_width_m=np.array([p[2] for p in pieces]))
    if np.any(clear.unknown):
        return math.inf
    return float(-np.min(clear.min_clearance_m)) + required_m + 0.5
