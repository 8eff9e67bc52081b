"""Where and how a plane lands at the goal: a flat touchdown, a glide clear of the terrain, and
a circle clear all round to sink to the glide's start (issue 22 point 3, ``finish = "land"``).

ArduPlane glides straight from the waypoint before NAV_LAND to the landing point at the slope
their heights give ("Landing glide slope 3.9 degrees" on SITL), whatever lies under that line:
on SITL a glide over rising ground hit it again and again from 1.5 km out. So the approach is
chosen, not assumed. For each approach length (``APPROACH_M``) and landing heading (nearest the
direction the route arrives from first), the first that holds:

- the touchdown is flat: the ground from ``ROLLOUT_BEFORE_M`` before to ``ROLLOUT_AFTER_M``
  after the landing point stays within ``FLAT_M`` of its height (a steeper site is refused);
- the glide at ``GLIDE_DEG`` from the approach point keeps the required clearance over its
  swath down to where the line itself is that high above the touchdown, and stays above
  ground after it;
- the circle two radii before the approach point, on its line, at the glide's start height
  keeps the required clearance all round (the plane sinks to it there, NAV_LOITER_TO_ALT),
  and so does the level leg from it to the approach point, where the plane lines up
  (measured on SITL: gliding straight off the circle at the approach point it came in
  unaligned and stopped 56 m past the landing point; lined up first, 3 m from it).

The route ends at that circle; the mission then flies [the circle down], DO_LAND_START, a
waypoint at the approach point, NAV_LAND at the landing point at ``aim_m``.

Where it aims (``aim_m``): ArduPlane flares by its height above NAV_LAND's altitude, so the
touchdown moves along the ground by the height error over the glide's slope (14 m a metre at
4 deg). The caller gives the ground as the vehicle's own terrain database places it
relative to its home (``AP_Terrain::height_above_terrain``), which is the ground ArduPlane
SITL flies over: on the default tile's shelf our DEM's height there was 4.2 m off it (the
grid at a rough home), and the plane, aiming at our height, touched down 34 m and rested
54 m past the point. The glide and the flat touchdown are proven over our DEM as well: the
touchdown window is widened by where the glide would meet our ground instead (before the
point if it aims below our ground, past it if above), and the glide may end that much
below our ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gcs_planner.errors import InputError
from gcs_planner.mission.plane_track import moved, ring_pieces
from gcs_planner.terrain.dem import Terrain, flat_distance_m
from gcs_planner.vehicles.flight_limits import PlaneFlight

__all__ = ["Approach", "plane_approach", "GLIDE_DEG", "APPROACH_M", "FLAT_M",
           "ROLLOUT_BEFORE_M", "ROLLOUT_AFTER_M", "ALIGN_M", "glide_pieces"]

GLIDE_DEG = 4.0
APPROACH_M = (600.0, 900.0, 1200.0, 1800.0)
FLAT_M = 3.0
ROLLOUT_BEFORE_M, ROLLOUT_AFTER_M = 100.0, 50.0
HEADINGS = 16
LEAD_RADII = 2.0
ALIGN_M = 200.0
"""How far into the glide the plane may still swing as wide as the circle it left; lined up
after it (ArduPlane SITL converged on a new leg within about 250 m)."""

Point = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Approach:
    """A landing: ``heading_deg`` it lands along, ``start`` the approach point (lat, lon, the
    glide's start height AMSL), ``touchdown`` the landing point (lat, lon, the height AMSL it
    aims to touch down at, NAV_LAND's), ``circle``
    where the route ends and it sinks to the glide's height (``LEAD_RADII`` circle radii
    before the approach point, on its line, so that it lines up before it glides)."""

    heading_deg: float
    start: Point
    touchdown: Point
    circle: tuple[float, float]


def _between(p: Point, q: Point, s: float) -> Point:
    return (p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1]), p[2] + s * (q[2] - p[2]))


def _moved_ll(lat: float, lon: float, east_m: float, north_m: float) -> tuple[float, float]:
    lat2, lon2, _ = moved((lat, lon, 0.0), east_m, north_m, 0.0)
    return lat2, lon2


def glide_pieces(start: Point, touchdown: Point, wide_m: float, narrow_m: float
                 ) -> list[tuple[Point, Point, float]]:
    """The glide from ``start`` to ``touchdown`` as swath pieces (a, b, half width):
    ``wide_m`` for the first ``ALIGN_M`` (it may still swing from a turn), ``narrow_m`` after
    (lined up)."""
    length = flat_distance_m(*start[:2], *touchdown[:2])
    s = min(1.0, ALIGN_M / length) if length > 0 else 1.0
    mid = _between(start, touchdown, s)
    pieces = [(start, mid, wide_m)]
    if s < 1.0:
        pieces.append((mid, touchdown, narrow_m))
    return pieces


def _glide(start: Point, touchdown: Point, low_at: float, width: float, required_m: float,
           short_m: float) -> tuple[list[Point], list[Point], list[float], list[float]]:
    """The glide's swath pieces (ends, half widths) and the clearance each must keep:
    ``required_m`` while the line is farther than ``low_at`` from the touchdown (that high
    above it), then above ground, or at most ``short_m`` below it (where the touchdown
    aims below our ground)."""
    split = max(0.0, 1.0 - low_at / max(flat_distance_m(*start[:2], *touchdown[:2]), 1e-9))
    cut = _between(start, touchdown, split)
    a, b, widths, need = [], [], [], []
    for p, q, keep in ((start, cut, required_m), (cut, touchdown, -short_m)):
        if flat_distance_m(*p[:2], *q[:2]) > 0.0:
            a.append(p)
            b.append(q)
            widths.append(width)
            need.append(keep)
    return a, b, widths, need


def plane_approach(terrain: Terrain, site: tuple[float, float], flight: PlaneFlight, *,
                   required_m: float, arriving_deg: float,
                   aim_m: float | None = None) -> Approach:
    """The approach to land at ``site`` (lat, lon) for a route arriving along
    ``arriving_deg``, touching down at ``aim_m`` AMSL (None: our ground there; module
    docstring); InputError naming what failed when none holds."""
    from gcs_planner.terrain.clearance import segment_clearance
    from gcs_planner.terrain.clearance.swath import swath_clearance

    lat, lon = site
    ground = terrain.height_at(lat, lon)
    if not math.isfinite(ground):
        raise InputError("no ground height at the landing point (DEM void or outside)",
                         field="route.goal")
    aim = float(ground) if aim_m is None else float(aim_m)
    slope = math.tan(math.radians(GLIDE_DEG))
    short_m = max(0.0, ground - aim)  # the glide meets our ground this much higher up
    before = ROLLOUT_BEFORE_M + short_m / slope
    after = ROLLOUT_AFTER_M + max(0.0, aim - ground) / slope
    steps = [arriving_deg + k * 360.0 / HEADINGS for k in range(HEADINGS)]
    headings = sorted((h % 360.0 for h in steps),
                      key=lambda h: abs((h - arriving_deg + 180.0) % 360.0 - 180.0))
    radius = flight.loiter_radius_m
    wide = radius + flight.sway_m(0.0)  # it glides from the edge of the circle it leaves
    flat_ok: list[float] = []
    for h in headings:
        e, n = math.sin(math.radians(h)), math.cos(math.radians(h))
        a = _moved_ll(lat, lon, -before * e, -before * n)
        b = _moved_ll(lat, lon, after * e, after * n)
        roll = segment_clearance(np.array([(*a, ground)]), np.array([(*b, ground)]), terrain)
        if (not roll.unknown[0] and roll.min_clearance_m[0] >= -FLAT_M
                and roll.max_agl_m[0] <= FLAT_M):
            flat_ok.append(h)
    if not flat_ok:
        raise InputError(f"the landing point is not flat: along no heading does the ground "
                         f"from {before:.0f} m before to {after:.0f} m after it "
                         f"stay within {FLAT_M:g} m of its height", field="route.goal")
    best = (-math.inf, "")
    narrow = flight.sway_m(0.0)
    lead = LEAD_RADII * radius
    for length in APPROACH_M:
        top = aim + length * slope
        for h in flat_ok:
            e, n = math.sin(math.radians(h)), math.cos(math.radians(h))
            start = _moved_ll(lat, lon, -length * e, -length * n)
            circle = _moved_ll(lat, lon, -(length + lead) * e, -(length + lead) * n)
            low_at = (required_m + short_m) / slope  # the line required_m above both grounds
            froms, tos, widths, need = _glide((*start, top), (lat, lon, aim), low_at, narrow,
                                              required_m, short_m)
            froms.append((*circle, top))  # from the circle's edge, lining up on the approach
            tos.append((*start, top))
            widths.append(wide)
            need.append(required_m)
            for ra, rb, rw, _ in ring_pieces((*circle, top), radius, top, flight):
                froms.append(ra)
                tos.append(rb)
                widths.append(rw)
            clear = swath_clearance(np.array(froms), np.array(tos), terrain,
                                    half_width_m=np.array(widths))
            low = np.where(clear.unknown, -np.inf, clear.min_clearance_m)
            k = len(need)
            glide = float(np.min(low[:k] - np.array(need)))
            around = float(np.min(low[k:]))
            margin = min(glide, around - required_m)
            if margin >= 0.0:
                return Approach(h, (*start, math.ceil(top * 100.0) / 100.0),
                                (lat, lon, math.ceil(aim * 100.0) / 100.0), circle)
            if margin > best[0]:
                best = (margin, f"heading {h:.0f} deg from {length:g} m: the glide is "
                        f"{-glide:.1f} m short of its clearance (required {required_m:g} m "
                        f"until {low_at:.0f} m out, then above ground) and the circle keeps "
                        f"{around:.1f} m")
    raise InputError(f"no clear approach to the landing point; the best, {best[1]}",
                     field="route.goal")
