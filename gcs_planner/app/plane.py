"""A plane's plan: its route begins at the top of a clear climb-out and ends over the goal at
an altitude its climb and sink limits can reach (``mission.plane_start``); its mission takes
off along that heading, circles up or down where it must, and is launched from the request's
start."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from gcs_planner.errors import InputError
from gcs_planner.geo import ceil_cm
from gcs_planner.mission import Home, Mission, build_mission
from gcs_planner.mission.builder import Finish
from gcs_planner.mission.legs import Verdict, judge, planned_legs
from gcs_planner.mission.plane_landing import plane_approach
from gcs_planner.mission.plane_start import PlaneEnds, plane_ends
from gcs_planner.mission.track import mission_legs
from gcs_planner.planning.planner import RoutePlan
from gcs_planner.planning.route import AltRef, Endpoint, RouteRequest
from gcs_planner.request import MissionRequest
from gcs_planner.terrain.dem import Terrain, local_radii_m
from gcs_planner.terrain.terrain_follow import served_terrain, vehicle_height
from gcs_planner.vehicles.flight_limits import plane_limits
from gcs_planner.vehicles.lookup import profile_for

__all__ = ["plane_route", "plane_mission", "lifted_for_swaths", "CONE_BAND_M", "PLANE_MARGIN_M"]

CONE_BAND_M = 200.0
"""How far beside the line start-goal the cones of ``plane_ends`` look."""
PLANE_MARGIN_M = 20.0
"""What the planner adds to the clearance for a plane: the terrain beside its line (its
turns swing wide) and its climb lag are proven on the flown path, not planned for."""


def _ground(terrain: Terrain, point: Endpoint, key: str) -> float:
    ground = terrain.height_at(point.lat, point.lon)
    if ground != ground:
        raise InputError("no ground height there (DEM void or outside)", field=key)
    return float(ground)


def _amsl(terrain: Terrain, point: Endpoint, key: str) -> float:
    ground = _ground(terrain, point, key)
    return point.alt_m + (ground if point.alt_ref is AltRef.AGL else 0.0)


ZONE_TURN_DEG = 90.0
"""The turn whose swing the planner adds to a plane's zone margin (the verdict then judges
every leg's own swing, ``mission.zones``)."""


def vehicle_ground(terrain: Terrain, home: tuple[float, float], at: tuple[float, float]
                   ) -> float:
    """The ground at ``at`` as the vehicle's terrain database puts it once we serve it
    (``TERRAIN_SPACING`` 100 m), relative to its home at our ground there
    (``AP_Terrain::height_above_terrain``): what ArduPlane flares by, and the ground SITL
    flies over (``mission.plane_landing``)."""
    vehicle = served_terrain(terrain)
    lat = np.array([at[0], home[0]])
    own = vehicle_height(vehicle, lat, np.array([at[1], home[1]]))
    home_alt = ceil_cm(float(terrain.height_at(*home)))
    return float(own[0] - own[1]) + home_alt


def plane_route(request: MissionRequest, route: RouteRequest, terrain: Terrain
                ) -> tuple[RouteRequest, PlaneEnds]:
    """``route`` re-ended for a plane: from the top of its climb-out (at the altitude it
    climbs to first) to the goal at the altitude it can arrive at; InputError (one line)
    when no climb-out is clear."""
    start, goal = request.start, request.goal
    if not isinstance(start, Endpoint) or not isinstance(goal, Endpoint):
        raise InputError("a plane is planned on a DEM, not on the paper's maps",
                         field="mission.vehicle")
    flight = plane_limits(profile_for(request.mission.firmware,
                                      request.mission.vehicle_type)).flight
    ground = _ground(terrain, start, "route.start")
    takeoff = _amsl(terrain, start, "route.start") - ground
    end = (goal.lat, goal.lon, _amsl(terrain, goal, "route.goal"))
    approach = None
    if request.mission.finish is Finish.LAND:  # the route ends where the glide begins
        rn, re = local_radii_m(start.lat)
        arriving = math.degrees(math.atan2(math.radians(goal.lon - start.lon) * re,
                                           math.radians(goal.lat - start.lat) * rn))
        approach = plane_approach(terrain, (goal.lat, goal.lon), flight,
                                  required_m=request.limits.required_m,
                                  arriving_deg=arriving % 360.0,
                                  aim_m=vehicle_ground(terrain, (start.lat, start.lon),
                                                       (goal.lat, goal.lon)))
        end = (*approach.circle, approach.start[2])
    ends = plane_ends(terrain, (start.lat, start.lon, ground), takeoff, end, flight,
                      required_m=request.limits.required_m,
                      climb_deg=request.limits.max_climb_deg, pad_m=CONE_BAND_M,
                      margin_m=PLANE_MARGIN_M + 5.0, heading_deg=start.heading_deg)
    ends = dataclasses.replace(ends, approach=approach)
    top = Endpoint(ends.top[0], ends.top[1], ends.start_alt_m, AltRef.AMSL)
    arrive = Endpoint(end[0], end[1], ends.goal_alt_m, AltRef.AMSL)
    airspace = route.airspace
    if airspace is not None:  # it swings wide of its legs in turns: the planner keeps more
        airspace = dataclasses.replace(airspace,
                                       margin_m=airspace.margin_m + flight.sway_m(ZONE_TURN_DEG))
    return dataclasses.replace(route, start=top, goal=arrive, airspace=airspace,
                               margin_m=max(route.margin_m, PLANE_MARGIN_M)), ends


def plane_mission(path: object, terrain: Terrain, request: MissionRequest,
                  ends: PlaneEnds) -> Mission:
    """The plane's mission for the planned ``path`` (lat, lon, alt rows from the top of the
    climb-out to the goal), launched from the request's start."""
    start, goal = request.start, request.goal
    assert isinstance(start, Endpoint) and isinstance(goal, Endpoint)
    home = Home.from_deg(start.lat, start.lon, ceil_cm(_ground(terrain, start, "route.start")))
    options = dataclasses.replace(request.mission, takeoff_alt_m=ends.takeoff_m)
    return build_mission(path, home, options, terrain=terrain,  # type: ignore[arg-type]
                         takeoff_heading_deg=ends.heading_deg,
                         # an RTL flies home from where it arrives: no circle down first
                         finish_alt_amsl=None if options.finish is Finish.RTL
                         else ends.finish_alt_m,
                         landing=None if ends.approach is None else (
                             ends.approach.start[:2], ends.approach.touchdown))


LIFT_ROUNDS = 4
LIFT_STEP_M = 1.0


def lifted_for_swaths(plan: RoutePlan, terrain: Terrain, request: MissionRequest,
                      ends: PlaneEnds) -> tuple[RoutePlan, Verdict, Mission, Verdict]:
    """The plane's plan and its verdict, its mission and the verdict on what it flies
    (``mission_legs``, with the planned legs' turns). A plan that fails is repaired by
    raising it, when that makes it safe (else the optimizer's own plan and its refusal
    stand, which name its steepest leg): nodes the optimizer left too steep apart (its
    climb limit is a penalty) go up into the limit, a plane climbing first in circles over
    its start; then where a flown swath proves lower than required (the planner sees the
    ground under its line, but a plane swings wide of it, by a circle's radius leaving one)
    the nodes at both ends of the path segment nearest each low point go up by the deficit
    and a step, a few rounds."""
    from gcs_planner.planning.planner import raise_nodes

    first = _judged(plan, terrain, request, ends)
    if _safe(first):
        return first
    plan = raise_nodes(plan, np.zeros(len(plan.geodetic)), terrain)
    for _ in range(LIFT_ROUNDS + 1):
        judged = _judged(plan, terrain, request, ends)
        if _safe(judged):
            return judged
        required = request.limits.required_m
        low = [leg for leg in judged[3].legs if not (leg.terminal or leg.jump)
               and leg.min_clearance_m < required]
        up = np.zeros(len(plan.geodetic))
        for leg in low:
            j = _nearest_segment(plan.geodetic, leg.min_lat, leg.min_lon)
            need = required - leg.min_clearance_m + LIFT_STEP_M
            up[j] = max(up[j], need)
            up[j + 1] = max(up[j + 1], need)
        plan = raise_nodes(plan, up, terrain)
    return first


def _judged(plan: RoutePlan, terrain: Terrain, request: MissionRequest, ends: PlaneEnds
            ) -> tuple[RoutePlan, Verdict, Mission, Verdict]:
    route = judge(planned_legs(plan), request.limits)
    mission = plane_mission(plan.geodetic, terrain, request, ends)
    return plan, route, mission, judge(mission_legs(mission, terrain, route_legs=route.legs),
                                       request.limits)


def _safe(judged: tuple[RoutePlan, Verdict, Mission, Verdict]) -> bool:
    return judged[1].fault is None and judged[3].fault is None


def _nearest_segment(path: object, lat: float, lon: float) -> int:
    """Index j of the path segment j -> j+1 nearest (``lat``, ``lon``), in a flat frame."""
    rows = np.asarray(path, dtype=np.float64)
    rn, re = local_radii_m(lat)
    x = np.radians(rows[:, 1] - lon) * re
    y = np.radians(rows[:, 0] - lat) * rn
    dx, dy = np.diff(x), np.diff(y)
    span = np.maximum(dx * dx + dy * dy, 1e-12)
    t = np.clip(-(x[:-1] * dx + y[:-1] * dy) / span, 0.0, 1.0)
    return int(np.argmin(np.hypot(x[:-1] + t * dx, y[:-1] + t * dy)))
