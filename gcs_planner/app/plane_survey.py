"""A plane's survey: the lines in an order its turns can fly, entered from a long straight
run (``survey.plane_pattern``), joined to a climb-out from the takeoff and to a landing
approach, an RTL or a circle at the goal, all as a plane's routes are (``app.plane``).

The takeoff side is a plane route from the start to the survey's entry (its heading and
climb-out chosen for that way); the goal side is the plane route of the request itself
(its landing approach or its circle at the goal), planned from the survey's exit. The
mission is judged on the path the plane flies (``mission.plane_track``): the survey's own
legs at the swath of their U-turns, and their turns are the pattern's, not the planner's
turn limit (which the transit legs keep).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pymap3d
from numpy.typing import NDArray

from gcs_planner.app.plane import lifted_for_swaths, plane_mission, plane_route
from gcs_planner.app.result import FloatArray
from gcs_planner.errors import InputError
from gcs_planner.mission.builder import Finish
from gcs_planner.mission.complex_items import ComplexItem
from gcs_planner.mission.legs import LegKind, LegReport
from gcs_planner.mission.model import Mission
from gcs_planner.planning.planner import RoutePlan, plan_route
from gcs_planner.planning.report import turn_angles_deg
from gcs_planner.planning.route import AltRef, Endpoint
from gcs_planner.progress import ProgressFn
from gcs_planner.request import MissionRequest
from gcs_planner.survey.plan import SurveyPlan, plan_survey
from gcs_planner.survey.plane_pattern import pattern_for
from gcs_planner.survey.spec import SurveySpec
from gcs_planner.terrain.dem import Terrain
from gcs_planner.vehicles.flight_limits import PlaneFlight, plane_limits, tas_factor
from gcs_planner.vehicles.lookup import profile_for
from gcs_planner.vehicles.plane_altitude import (
    TECS_TIME_CONSTANT_S,
    commanded_altitudes,
    flown_altitudes,
)

__all__ = ["PlaneSurvey", "plan_plane_survey", "PLANE_LEAD_M", "PLANE_CROSS_TRACK_M",
           "pattern_turns_cleared"]

PLANE_LEAD_M = 150.0
"""The straight run before a line's first photo and after its last (a start; measured on
ArduPlane SITL, ``docs/surveys.md``)."""
PLANE_CROSS_TRACK_M = 20.0
"""How far off its line the plane may fly while its camera is on: ArduPlane SITL flew the
lines after 150 m lead-ins within 13.5 m of them, and its photos within 13.8 m; more at a
corridor's bends (``_largest_bend_deg``)."""
PLANE_ALT_ERROR_M = 3.0
"""How far from its modelled height the plane may fly (``vehicles.plane_altitude``: the
model met every altitude ArduPlane SITL flew on the lines within 2.7 m)."""
RESAMPLE_M = 50.0
"""The most between a plane's survey waypoints: half its lag, so each command moves it."""
FLOWN_STEP_M = 1.0
SOLVE_STEP_M = 5.0
CLIMB_MARGIN = 0.95
"""Of the climb limit, for the survey's own legs (their ends are stored in cm and degE7)."""
STEP_MARGIN_M = 1.0
"""Below ALT_SLOPE_MIN, for every survey leg: it stays targeted at once, as modelled."""
OFF_LINE_WEIGHT = 0.1
"""How much the held height counts off the lines (turnarounds, run-ups) against the
height above the ground on them."""


@dataclass(frozen=True, slots=True)
class PlaneSurvey:
    """The survey (with the height the plane is modelled to fly on its lines,
    ``SurveyPlan.flown_agl_m``), the whole path flown (top of the climb-out .. goal), its
    mission, the index in the path of the survey's first waypoint and how many it has, the
    survey's camera-on and camera-off waypoints (indices from its first), the transit plans
    and how the plane flies."""

    survey: SurveyPlan
    path: FloatArray
    mission: Mission
    offset: int
    nodes: int
    camera_on: NDArray[np.intp]
    camera_off: NDArray[np.intp]
    plans: tuple[RoutePlan, ...]
    flight: PlaneFlight


def _largest_bend_deg(spec: SurveySpec) -> float:
    """A corridor's sharpest bend (0 for a polygon's straight lines): the plane swings wide
    of its lines there (``PlaneFlight.sway_m``; ArduPlane SITL flew 18 m off its lines
    at a corridor's 53 deg bends)."""
    if not spec.corridor or len(spec.corridor) < 3:
        return 0.0
    lat0, lon0 = spec.corridor[0]
    e, n, _ = pymap3d.geodetic2enu([p[0] for p in spec.corridor], [p[1] for p in spec.corridor],
                                   0.0, lat0, lon0, 0.0)
    return float(turn_angles_deg(np.column_stack([e, n])).max())


def _endpoint(point: FloatArray) -> Endpoint:
    return Endpoint(float(point[0]), float(point[1]), float(point[2]), AltRef.AMSL)


def plan_plane_survey(request: MissionRequest, terrain: Terrain, name: str,
                      progress: ProgressFn | None) -> PlaneSurvey:
    """Plan ``request``'s survey for its plane (module docstring)."""
    from gcs_planner.app.plan import route_request

    assert request.survey is not None
    start = request.start
    if not isinstance(start, Endpoint):
        raise InputError("a plane's survey needs [route] start: where it takes off and "
                         "climbs out from", path=request.source, field="route.start")
    goal = request.goal if isinstance(request.goal, Endpoint) else start
    flight = plane_limits(profile_for(request.mission.firmware,
                                      request.mission.vehicle_type)).flight
    ground = terrain.height_at(*(request.survey.polygon or request.survey.corridor)[0])
    speed = flight.airspeed_m_s * tas_factor(float(ground) + request.survey.height_m())
    cross_track = max(PLANE_CROSS_TRACK_M, flight.sway_m(_largest_bend_deg(request.survey)))
    pattern = pattern_for(flight.loiter_radius_m, PLANE_LEAD_M, cross_track,
                          PLANE_ALT_ERROR_M)
    survey = plan_survey(request.survey, terrain, clearance_m=request.required_clearance_m,
                         start=(start.lat, start.lon), finish=(goal.lat, goal.lon),
                         speed_m_s=flight.ground_speed_m_s, pattern=pattern)
    lag_m = TECS_TIME_CONSTANT_S * speed
    climb_deg = min(flight.climb_deg, request.limits.max_climb_deg) * CLIMB_MARGIN
    commanded = _commanded(survey, terrain, lag_m, climb_deg,
                           flight.alt_slope_min_m - STEP_MARGIN_M)
    band = request.survey.agl_tolerance_m - PLANE_ALT_ERROR_M
    flown_agl = _flown_band(survey, commanded, terrain, lag_m, flight.alt_slope_min_m,
                            band, climb_deg)
    waypoints = commanded.points
    rng = np.random.default_rng(request.planner.seed)

    entry = _endpoint(waypoints[0])
    to_entry = dataclasses.replace(request, goal=entry, mission=dataclasses.replace(
        request.mission, finish=Finish.LOITER))
    asked_in, ends_in = plane_route(to_entry, route_request(to_entry, terrain, name), terrain)
    # the route arrives at the entry's own altitude: the cones there count ground the
    # survey's held line flies over, and the exact verdict on the flown path decides
    plan_in = plan_route(dataclasses.replace(asked_in, goal=entry), rng=rng,
                         progress=progress)
    plan_in, _, _, _ = lifted_for_swaths(plan_in, terrain, to_entry, ends_in)

    to_goal = dataclasses.replace(request, goal=goal)
    asked_out, ends_out = plane_route(to_goal, route_request(to_goal, terrain, name), terrain)
    plan_out = plan_route(dataclasses.replace(asked_out, start=_endpoint(waypoints[-1])), rng=rng,
                          progress=progress)

    path = np.concatenate([plan_in.geodetic, waypoints[1:], plan_out.geodetic[1:]])
    ends = dataclasses.replace(ends_in, goal_alt_m=ends_out.goal_alt_m,
                               finish_alt_m=ends_out.finish_alt_m, approach=ends_out.approach)
    mission = plane_mission(path, terrain, to_goal, ends)
    survey = dataclasses.replace(survey, flown_agl_m=flown_agl)
    return PlaneSurvey(survey, path, mission, len(plan_in.geodetic) - 1, len(waypoints),
                       commanded.index[survey.camera_on], commanded.index[survey.camera_off],
                       (plan_in, plan_out), flight)


@dataclass(frozen=True, slots=True)
class _Commanded:
    """The survey's waypoints for a plane: (N, 3) lat, lon, commanded alt AMSL (the
    first at its held height: the transit arrives there); ``along`` their distance along
    the course (m); ``index[i]`` the waypoint the held path's vertex i became."""

    points: FloatArray
    along: FloatArray
    index: NDArray[np.intp]


def _commanded(survey: SurveyPlan, terrain: Terrain, lag_m: float, climb_deg: float,
               step_m: float) -> _Commanded:
    """Waypoints along the survey's course (its own vertices, and between them every
    ``RESAMPLE_M`` at most: shorter legs would ask the plane for steps it cannot follow),
    their altitudes solved (``commanded_altitudes``) for the plane to fly ``agl_m`` above
    our DEM on the lines and the held height off them, despite its lag; the held path's
    other vertices are not waypoints (the flown height is judged against the ground every
    metre instead, ``_flown_band``). No leg climbs or sinks steeper than ``climb_deg`` or
    by ``step_m`` or more."""
    held = survey.path.points
    xy = survey.origin.xy(held[:, :2])
    along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    keep = np.flatnonzero(survey.path.source >= 0)
    s_new: list[float] = []
    index = np.full(len(held), -1, dtype=np.intp)
    for i, j in zip(keep[:-1], keep[1:], strict=True):
        index[i] = len(s_new)
        n = max(1, math.ceil((along[j] - along[i]) / RESAMPLE_M))
        s_new.extend(np.linspace(along[i], along[j], n, endpoint=False).tolist())
    index[keep[-1]] = len(s_new)
    s_at = np.array([*s_new, along[keep[-1]]])
    rows = np.column_stack([np.interp(s_at, along, held[:, k]) for k in range(3)])
    rows[index[keep]] = held[keep]  # the course's own vertices exactly
    s = np.arange(0.0, along[-1], SOLVE_STEP_M)
    aim = np.interp(s, along, held[:, 2])
    weight = np.full(len(s), OFF_LINE_WEIGHT)
    for on, off in zip(survey.camera_on, survey.camera_off, strict=True):
        line = (s >= along[on]) & (s <= along[off])
        lat = np.interp(s[line], along, held[:, 0])
        lon = np.interp(s[line], along, held[:, 1])
        aim[line] = np.asarray(terrain.height(lat, lon), dtype=np.float64) + survey.agl_m
        weight[line] = 1.0
    legs = np.diff(s_at)
    most = np.minimum(legs * math.tan(math.radians(climb_deg)), step_m)
    rows[:, 2] = commanded_altitudes(s_at, s, aim, weight, lag_m, max_step_m=most)
    return _Commanded(rows, s_at, index)


def _flown_band(survey: SurveyPlan, commanded: _Commanded, terrain: Terrain, lag_m: float,
                slope_min_m: float, band_m: float, climb_deg: float) -> tuple[float, float]:
    """The least and most height above our DEM the plane is modelled to fly at, every
    metre, while its camera is on; InputError naming where when that leaves ``agl_m`` +-
    ``band_m``."""
    along, points = commanded.along, commanded.points
    lines = [np.arange(along[commanded.index[on]], along[commanded.index[off]], FLOWN_STEP_M)
             for on, off in zip(survey.camera_on, survey.camera_off, strict=True)]
    s = np.concatenate(lines)  # every line at once: one pass over the waypoints
    lat_all, lon_all = (np.interp(s, along, points[:, k]) for k in (0, 1))
    agl_all = flown_altitudes(along, points[:, 2], lag_m, s, slope_min_m=slope_min_m) \
        - np.asarray(terrain.height(lat_all, lon_all), dtype=np.float64)
    lo, hi = math.inf, -math.inf
    ends = np.cumsum([len(line) for line in lines])
    for lat, lon, agl in zip(*(np.split(a, ends[:-1]) for a in (lat_all, lon_all, agl_all)),
                             strict=True):
        worst = int(np.argmax(np.abs(agl - survey.agl_m)))
        if abs(agl[worst] - survey.agl_m) > band_m:
            raise InputError(
                f"near {lat[worst]:.6f}, {lon[worst]:.6f} the plane would fly "
                f"{agl[worst]:.1f} m above the ground (its height lags its commands by "
                f"{lag_m:.0f} m of flight, and they climb {climb_deg:.1f} deg at most), "
                f"outside {survey.agl_m:g} +- {band_m:g} m "
                f"(agl_tolerance_m less the {PLANE_ALT_ERROR_M:g} m it may err by): widen "
                "the tolerance or survey gentler ground", field="survey.agl_tolerance_m")
        lo, hi = min(lo, float(agl.min())), max(hi, float(agl.max()))
    return lo, hi


def pattern_turns_cleared(legs: tuple[LegReport, ...], patterns: Sequence[ComplexItem]
                          ) -> tuple[LegReport, ...]:
    """``legs`` with the turns of the route legs that start inside a survey pattern (its
    items, wire seq = item seq + 1) set to 0: they are the pattern's U-turns and its turns
    onto the first line and off the last, flown at the swath their swing is proven over,
    not turns the planner's limit is for (the transit legs keep theirs)."""
    spans = [(p.first + 1, p.first + p.count) for p in patterns]
    return tuple(dataclasses.replace(leg, turn_deg=0.0)
                 if leg.kind is LegKind.ROUTE and leg.from_seq is not None
                 and any(lo <= leg.from_seq <= hi for lo, hi in spans) else leg
                 for leg in legs)
