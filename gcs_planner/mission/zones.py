"""Every flown leg of a mission against the request's zones (``airspace.distance``): the legs
``mission_legs`` reports, in its order, so that a zone distance's ``leg`` is a leg report's
``index``. A plane's legs are where ``mission.plane_track`` flies them: each piece of a leg
lengthened by its extension at both ends, its distance less the piece's half width (how far
the plane swings wide of it), the leg's distance its nearest piece's."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from gcs_planner.airspace.distance import ZoneDistance, leg_zone_distances
from gcs_planner.airspace.model import Airspace
from gcs_planner.mission.model import Mission
from gcs_planner.mission.track import flight_legs, flight_track, plane_flight, track_array
from gcs_planner.terrain.dem import Terrain
from gcs_planner.vehicles.flight_limits import PlaneFlight

__all__ = ["mission_zone_distances"]


def mission_zone_distances(mission: Mission, terrain: Terrain, airspace: Airspace
                           ) -> tuple[ZoneDistance, ...]:
    """Each flown leg's distance to each zone; () without zones or legs."""
    if not airspace.zones:
        return ()
    flight = plane_flight(mission)
    if flight is not None:
        return _plane_distances(mission, terrain, airspace, flight)
    track = flight_track(mission, terrain)
    if len(track) < 2:
        return ()
    points = track_array(track)
    index = {id(p): i for i, p in enumerate(track)}
    ends = np.array([(index[id(leg.start)], index[id(leg.end)])
                     for leg in flight_legs(mission, track)])
    if len(ends) == 0:
        return ()
    a, b = points[ends[:, 0]], points[ends[:, 1]]
    return leg_zone_distances(a, b, airspace, ground=terrain.height_at)


def _plane_distances(mission: Mission, terrain: Terrain, airspace: Airspace,
                     flight: PlaneFlight) -> tuple[ZoneDistance, ...]:
    from gcs_planner.mission.plane_track import local_enu, moved, plane_path

    legs = plane_path(mission, terrain, flight)
    owner, a, b, half = [], [], [], []
    for i, leg in enumerate(legs):
        for p, q, width, extend in leg.pieces:
            east, north = local_enu(p, q)
            length = math.hypot(east, north)
            if length > 0.0 and extend > 0.0:  # lengthened along its own line
                ue, un = east / length, north / length
                p = moved(p, -extend * ue, -extend * un, p[2])
                q = moved(q, extend * ue, extend * un, q[2])
            owner.append(i)
            a.append(p)
            b.append(q)
            half.append(width)
    if not a:
        return ()
    pieces = leg_zone_distances(np.array(a), np.array(b), airspace, ground=terrain.height_at)
    best: dict[tuple[str, int], ZoneDistance] = {}
    for d in pieces:
        swung = d.horizontal_m - half[d.leg]
        key = (d.zone, owner[d.leg])
        if key not in best or swung < best[key].horizontal_m:
            best[key] = replace(d, leg=owner[d.leg], horizontal_m=swung,
                                ok=swung >= d.margin_m or d.vertical_clear)
    return tuple(sorted(best.values(), key=lambda d: (d.leg, _order(airspace, d.zone))))


def _order(airspace: Airspace, name: str) -> int:
    return next(i for i, z in enumerate(airspace.zones) if z.name == name)
