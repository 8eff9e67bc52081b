"""The path a plane really flies through its mission, and its exact clearance.

A copter flies the mission's lines; a plane does not (``vehicles.flight_limits`` has what was
measured on ArduPlane SITL). So each flown leg of a plane is proven over a swath: the leg's
line widened by how far the plane swings wide of it (``PlaneFlight.sway_m`` of the larger
turn at its ends) and lengthened by as much at both ends (the overshoot past a corner), at an
altitude that is a lower bound of what the plane holds there: the line ArduPlane slopes
between waypoints, less the climb lag (``lag_s`` of the leg's climb rate, built up within
``lag_m`` and carried into the next leg, where it decays). Over that swath the clearance is
exact (``terrain.clearance.swath``), so a ridge beside the line cannot hide.

The flown legs, in order:

- ``takeoff``: NAV_TAKEOFF's climb-out along the takeoff heading (the mission's
  ``takeoff_heading_deg``, else towards the first waypoint): a ground run, then the plane's
  steepest climb to the takeoff altitude (judged to stay above ground, as every takeoff);
- ``route``: from the end of the climb-out to each waypoint in turn (turn and climb limits
  apply);
- ``loiter``: a NAV_LOITER_* circle at its radius (param3, else WP_LOITER_RAD) all round;
- ``return``: an RTL's way home at no less than the lower of its start and RTL_ALTITUDE,
  then the circle over home;
- ``landing``: a NAV_LAND's glide from the previous waypoint to the ground at the landing
  point (above ground only).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from gcs_planner.errors import InputError
from gcs_planner.mission.commands import (
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_LOITER_TO_ALT,
    NAV_LOITER_TURNS,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    command_name,
)
from gcs_planner.mission.legs import LegKind, LegReport, climb_angles_deg
from gcs_planner.mission.model import Mission
from gcs_planner.mission.track import TrackPoint, flight_track
from gcs_planner.terrain.dem import Terrain, local_radii_m
from gcs_planner.vehicles.flight_limits import PlaneFlight

__all__ = ["PlaneLeg", "plane_path", "plane_legs", "ring_pieces", "local_enu", "moved",
           "LOITERS", "RING_CHORDS",
           "RING_WIDER"]

LOITERS = frozenset({NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME, NAV_LOITER_TO_ALT})
RING_CHORDS = 24
"""Chords of a loiter circle; each chord's swath is widened by the arc's sagitta."""
RING_WIDER = 1.15
"""The circle's swath is centred this much wider than commanded and covers as much more
again: ArduPlane SITL flew 80 m circles at 92 m (60 m AMSL) to 103 m (1477 m AMSL)."""
_TAKEOFF_SWAY_M = 5.0  # it holds its course on the climb-out
_POINT_M = 1.0  # closer than this horizontally, two items are one place
_DECAY = 3.0  # a carried lag is bounded by the chord of exp(-s / lag_m) over 3 lag_m

Point = tuple[float, float, float]  # lat deg, lon deg, alt AMSL m


@dataclass
class PlaneLeg:
    """One flown leg of a plane: its kind and items, its nominal ends (where it starts and
    the altitude it is flown to), and the pieces (a, b, half width, extension) whose swaths
    together cover where the plane flies it."""

    kind: LegKind
    from_seq: int | None
    to_seq: int
    start: Point
    end: Point
    turn_deg: float = 0.0
    pieces: list[tuple[Point, Point, float, float]] = field(default_factory=list)


def local_enu(origin: Point, p: Point) -> tuple[float, float]:
    """East and north metres of ``p`` from ``origin`` in the local flat frame at it."""
    north, east = local_radii_m(origin[0])
    return (math.radians(p[1] - origin[1]) * east, math.radians(p[0] - origin[0]) * north)


def moved(origin: Point, east_m: float, north_m: float, alt: float) -> Point:
    """The point ``east_m``, ``north_m`` from ``origin`` (its local flat frame), at ``alt``."""
    north, east = local_radii_m(origin[0])
    return (origin[0] + math.degrees(north_m / north), origin[1] + math.degrees(east_m / east),
            alt)


def _bearing(a: Point, b: Point) -> float | None:
    e, n = local_enu(a, b)
    return None if math.hypot(e, n) < _POINT_M else math.degrees(math.atan2(e, n)) % 360.0


def _turn(before: float | None, after: float | None) -> float:
    if before is None or after is None:
        return 0.0
    return abs((after - before + 180.0) % 360.0 - 180.0)


def _along(a: Point, b: Point, s: float, alt: float) -> Point:
    """The point ``s`` (0..1) of the way from ``a`` to ``b`` horizontally, at ``alt``."""
    return (a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), alt)


def _profile(a: Point, b: Point, carry: float, flight: PlaneFlight
             ) -> tuple[list[tuple[float, float]], float]:
    """The lower bound of the altitude flown from ``a`` to ``b`` as (fraction, altitude)
    vertices, and the lag carried out of the leg (``carry`` is the lag carried in).

    TECS follows the sloped altitude as a first-order lag: the deficit ``d`` moves from
    ``carry`` towards this leg's ``lag`` (``lag_s`` times its climb rate, 0 when level or
    descending) as ``w = exp(-x / lag_m)`` decays: ``d = carry w + lag (1 - w)``. Rising,
    that is below its tangent at 0 (capped at ``lag``); falling, below its chord over
    ``3 lag_m`` (and constant after). The bound is the line ``a`` -> ``b`` less that.
    A descent by less than ALT_SLOPE_MIN is targeted at once, not sloped, and flown as
    a lag from where the plane entered towards ``b``: its bound is the lower of the two.
    """
    e, n = local_enu(a, b)
    length = math.hypot(e, n)
    z0, z1 = a[2], b[2]
    if length < 1e-3:
        low = min(z0, z1) - carry
        return [(0.0, low), (1.0, low)], carry
    if 0.0 < z0 - z1 < flight.alt_slope_min_m:
        # targeted at once (ALT_SLOPE_MIN): the plane sinks towards z1 sooner than the
        # sloped line does, but never below it nor below where it entered
        low = min(z1, z0 - carry)
        return [(0.0, low), (1.0, low)], max(0.0, carry - (z0 - z1))
    climb = max(z1 - z0, 0.0) / length * flight.ground_speed_m_s
    lag = flight.lag_s * climb
    span = flight.lag_m if lag >= carry else _DECAY * flight.lag_m
    knee = min(span, length)
    if lag >= carry:
        d_knee = carry + (lag - carry) * knee / span
    else:
        d_knee = carry - (carry - lag) * (1.0 - math.exp(-_DECAY)) * knee / span
    s = knee / length
    vertices = [(0.0, z0 - carry), (s, z0 + s * (z1 - z0) - d_knee)]
    if s < 1.0:
        vertices.append((1.0, z1 - d_knee))
    return vertices, d_knee


def _straight(leg: PlaneLeg, carry: float, flight: PlaneFlight, sway: float) -> float:
    """Pieces for a straight leg at ``sway``; the lag carried out."""
    vertices, out = _profile(leg.start, leg.end, carry, flight)
    for (s0, z0), (s1, z1) in zip(vertices[:-1], vertices[1:], strict=True):
        if s1 > s0:
            leg.pieces.append((_along(leg.start, leg.end, s0, z0),
                               _along(leg.start, leg.end, s1, z1), sway, sway))
    if not leg.pieces:
        leg.pieces.append((leg.start, leg.end, sway, sway))
    return out


def ring_pieces(centre: Point, radius: float, alt: float, flight: PlaneFlight
                ) -> list[tuple[Point, Point, float, float]]:
    """The swaths (a, b, half width, 0) that cover a circle of ``radius`` flown at ``alt``
    around ``centre``: ``RING_CHORDS`` chords on a circle ``RING_WIDER`` times wider, each
    widened by the sway after a 90 deg turn, the difference and the arc's sagitta, so that
    they cover from ``radius`` less that sway to ``RING_WIDER ** 2`` times it plus the sway
    (ArduPlane SITL circled 92-103 m for 80 m, wider as it flew higher)."""
    step = 2.0 * math.pi / RING_CHORDS
    middle = radius * RING_WIDER
    corners = [moved(centre, middle * math.sin(i * step), middle * math.cos(i * step), alt)
               for i in range(RING_CHORDS + 1)]
    width = flight.sway_m(90.0) + middle - radius + middle * (1.0 - math.cos(step / 2.0))
    return [(a, b, width, 0.0) for a, b in zip(corners[:-1], corners[1:], strict=True)]


def _radius(item_param: float, flight: PlaneFlight) -> float:
    return abs(item_param) if item_param and math.isfinite(item_param) else \
        flight.loiter_radius_m


def plane_path(mission: Mission, terrain: Terrain, flight: PlaneFlight) -> list[PlaneLeg]:
    """The legs a plane flies through ``mission`` (module docstring), with their pieces."""
    home = mission.home
    if home is None:
        raise InputError("a plane's mission needs a home: its takeoff climbs out from there",
                         field="home")
    track = flight_track(mission, terrain)
    items = {item.seq: item for item in mission.items}
    legs: list[PlaneLeg] = []
    here: Point = (home.lat_deg, home.lon_deg, home.alt_amsl_m)
    heading: float | None = mission.takeoff_heading_deg
    points = list(track)
    if points and points[0].command == NAV_TAKEOFF:
        takeoff = points.pop(0)
        ahead = next((p for p in points if _bearing(here, _point(p)) is not None), None)
        if heading is None and ahead is not None:
            heading = _bearing(here, _point(ahead))
        heading = 0.0 if heading is None else heading
        run = flight.takeoff_run_m(takeoff.alt_amsl_m - home.alt_amsl_m)
        h = math.radians(heading)
        start = moved(here, flight.ground_run_m * math.sin(h),
                       flight.ground_run_m * math.cos(h), home.alt_amsl_m)
        top = moved(here, run * math.sin(h), run * math.cos(h), takeoff.alt_amsl_m)
        climb = PlaneLeg(LegKind.TAKEOFF, None, takeoff.wire_seq, here, top)
        climb.pieces.append((start, top, _TAKEOFF_SWAY_M, 0.0))
        legs.append(climb)
        here, last_seq = top, takeoff.wire_seq
    else:
        last_seq = points[0].wire_seq if points else 0
        if points:
            here = _point(points.pop(0))
    carry = 0.0
    course = heading
    circled = 0.0  # the radius of the circle it leaves, 0 if none
    at_waypoint = False  # the leg starts at a waypoint (a planned turn)
    for i, p in enumerate(points):
        target = _point(p)
        if p.command == NAV_RETURN_TO_LAUNCH:
            target = (home.lat_deg, home.lon_deg,
                      min(here[2], home.alt_amsl_m + flight.rtl_alt_m))
        kind = {NAV_RETURN_TO_LAUNCH: LegKind.RETURN, NAV_LAND: LegKind.LANDING}.get(
            p.command, LegKind.ROUTE)
        if p.command == NAV_LAND:
            target = (target[0], target[1], _ground(terrain, target))
        bearing = _bearing(here, target)
        after = next((_bearing(target, _point(q)) for q in points[i + 1:]
                      if _bearing(target, _point(q)) is not None), None)
        turn = max(_turn(course, bearing), _turn(bearing, after))
        if bearing is not None:
            # the turn limit is the planner's, at its waypoints: not where the climb-out
            # ends or a circle is left (those swing wide, as the sway covers)
            planned_turn = _turn(course, bearing) if at_waypoint else 0.0
            leg = PlaneLeg(kind, last_seq, p.wire_seq, here, target, planned_turn)
            sway = max(flight.sway_m(turn), circled + flight.sway_m(0.0))
            if kind is LegKind.LANDING:  # lined up after its first ALIGN_M
                from gcs_planner.mission.plane_landing import glide_pieces

                leg.pieces.extend((a, b, w, 0.0) for a, b, w in
                                  glide_pieces(here, target, sway, flight.sway_m(0.0)))
            else:
                carry = _straight(leg, carry, flight, sway)
            circled = 0.0
            legs.append(leg)
            course = bearing
        circle = p.command in LOITERS or p.command == NAV_RETURN_TO_LAUNCH
        if circle:
            item = items[p.seq]
            radius = _radius(item.param2 if p.command == NAV_LOITER_TO_ALT else item.param3, flight)
            if p.command == NAV_RETURN_TO_LAUNCH:
                radius = flight.loiter_radius_m
            if radius < flight.min_turn_radius_m:
                raise InputError(
                    f"item {p.wire_seq} {command_name(p.command)}: a circle of {radius:g} m is "
                    f"tighter than the plane turns ({flight.min_turn_radius_m:.0f} m at "
                    f"ROLL_LIMIT_DEG {flight.roll_limit_deg:g} and "
                    f"{flight.ground_speed_m_s:.1f} m/s)", field="param3")
            # it enters the circle as low as it arrived and then holds (or climbs or sinks
            # to) the item's altitude, the lag gone
            alt = min(here[2] - carry if bearing is None else target[2] - carry, target[2])
            ring = PlaneLeg(LegKind.LOITER, p.wire_seq, p.wire_seq, target, target)
            ring.pieces.extend(ring_pieces(target, radius, alt, flight))
            legs.append(ring)
            course, circled, carry = None, radius, 0.0  # it leaves the circle's edge
        here, last_seq = target, p.wire_seq
        at_waypoint = p.command == NAV_WAYPOINT
    return legs


def _point(p: TrackPoint) -> Point:
    return (p.lat_deg, p.lon_deg, p.alt_amsl_m)


def _ground(terrain: Terrain, p: Point) -> float:
    ground = terrain.height_at(p[0], p[1])
    return p[2] if math.isnan(ground) else float(ground)


def plane_legs(mission: Mission, terrain: Terrain, flight: PlaneFlight
               ) -> tuple[LegReport, ...]:
    """One report per leg of ``plane_path``: its lowest clearance over all its swaths, exact,
    numbered by wire seq; () with no leg."""
    from gcs_planner.terrain.clearance import segment_clearance
    from gcs_planner.terrain.clearance.swath import swath_clearance

    legs = plane_path(mission, terrain, flight)
    if not legs:
        return ()
    pieces = [(i, piece) for i, leg in enumerate(legs) for piece in leg.pieces]
    owner = np.array([i for i, _ in pieces])
    a = np.array([piece[0] for _, piece in pieces])
    b = np.array([piece[1] for _, piece in pieces])
    swath = swath_clearance(a, b, terrain, half_width_m=np.array([p[2] for _, p in pieces]),
                            extend_m=np.array([p[3] for _, p in pieces]))
    nominal = segment_clearance(np.array([leg.start for leg in legs]),
                                np.array([leg.end for leg in legs]), terrain)
    return tuple(_report(i, leg, owner, swath, nominal) for i, leg in enumerate(legs))


def _report(i: int, leg: PlaneLeg, owner: NDArray[np.intp], swath, nominal) -> LegReport:
    mine = np.flatnonzero(owner == i)
    low = np.where(np.isnan(swath.min_clearance_m[mine]), np.inf, swath.min_clearance_m[mine])
    k = int(mine[int(np.argmin(low))])
    unknown = bool(np.any(swath.unknown[mine])) or not np.isfinite(low.min())
    horizontal = float(nominal.horizontal_m[i])
    lat, lon = float(swath.min_lat[k]), float(swath.min_lon[k])
    fraction = _fraction(leg, lat, lon)
    climb = float(climb_angles_deg(np.array([leg.end[2] - leg.start[2]]),
                                   np.array([horizontal]))[0])
    if leg.kind is LegKind.LOITER:
        climb = 0.0
    return LegReport(i, leg.kind, leg.from_seq, leg.to_seq, float(nominal.length_m[i]),
                     horizontal, float(swath.min_clearance_m[k]), lat, lon, fraction,
                     float(swath.ground_m[k]), float(nominal.max_agl_m[i]), leg.start[2],
                     leg.end[2], unknown, leg.turn_deg, climb)


def _fraction(leg: PlaneLeg, lat: float, lon: float) -> float:
    """How far along the leg (0..1, horizontally) the point ``lat``, ``lon`` lies."""
    e, n = local_enu(leg.start, leg.end)
    pe, pn = local_enu(leg.start, (lat, lon, 0.0))
    length2 = e * e + n * n
    if length2 < 1e-6 or not math.isfinite(pe):
        return 0.0
    return float(min(1.0, max(0.0, (pe * e + pn * n) / length2)))


def route_count(legs: Sequence[LegReport]) -> int:
    """How many of ``legs`` are route legs (turn and climb limits apply)."""
    return sum(leg.kind is LegKind.ROUTE for leg in legs)
