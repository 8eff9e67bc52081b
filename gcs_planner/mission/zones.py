"""Every flown leg of a mission against the request's zones (``airspace.distance``): the legs
``mission_legs`` reports, in its order, so that a zone distance's ``leg`` is a leg report's
``index`` (a plane's legs as ``mission.plane_track`` flies them, from their nominal ends)."""

from __future__ import annotations

import numpy as np

from gcs_planner.airspace.distance import ZoneDistance, leg_zone_distances
from gcs_planner.airspace.model import Airspace
from gcs_planner.mission.model import Mission
from gcs_planner.mission.track import flight_legs, flight_track, plane_flight, track_array
from gcs_planner.terrain.dem import Terrain

__all__ = ["mission_zone_distances"]


def mission_zone_distances(mission: Mission, terrain: Terrain, airspace: Airspace
                           ) -> tuple[ZoneDistance, ...]:
    """Each flown leg's distance to each zone; () without zones or legs."""
    if not airspace.zones:
        return ()
    flight = plane_flight(mission)
    if flight is not None:
        from gcs_planner.mission.plane_track import plane_path

        legs = plane_path(mission, terrain, flight)
        a = np.array([leg.start for leg in legs], dtype=np.float64).reshape(-1, 3)
        b = np.array([leg.end for leg in legs], dtype=np.float64).reshape(-1, 3)
    else:
        track = flight_track(mission, terrain)
        if len(track) < 2:
            return ()
        points = track_array(track)
        index = {id(p): i for i, p in enumerate(track)}
        ends = np.array([(index[id(leg.start)], index[id(leg.end)])
                         for leg in flight_legs(mission, track)])
        a, b = points[ends[:, 0]], points[ends[:, 1]]
    if len(a) == 0:
        return ()
    return leg_zone_distances(a, b, airspace, ground=terrain.height_at)
