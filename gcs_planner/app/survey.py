"""A survey request planned whole: the survey's lines held over the DEM
(``survey.plan_survey``), joined by CGSA transit legs from the takeoff to the survey's entry
and from its exit to the landing, entered at the corner that makes that shortest, the camera
switched on and off along each line, and the mission judged as written like every plan.

``[route] start`` is where the vehicle takes off (default: under the survey's entry) and
``goal`` where it lands or ends (default: back at the start; without a start, at the
survey's exit). A plane's survey is planned by ``app.plane_survey``: its lines ordered for
its turns, a climb-out and a landing approach as for its routes.
"""

from __future__ import annotations

import dataclasses
import time
from types import MappingProxyType

import numpy as np

from gcs_planner.app.result import FloatArray, PlanResult
from gcs_planner.mission import mission_warnings
from gcs_planner.mission.legs import judge
from gcs_planner.mission.model import Mission
from gcs_planner.mission.survey_items import node_items, survey_complex_item, with_camera
from gcs_planner.mission.track import mission_legs
from gcs_planner.planning.planner import RoutePlan, plan_route
from gcs_planner.planning.route import AltRef, Endpoint
from gcs_planner.progress import ProgressFn
from gcs_planner.request import MissionRequest
from gcs_planner.survey.plan import SurveyPlan, plan_survey
from gcs_planner.terrain.dem import Terrain, datum_warning
from gcs_planner.terrain.nodata import terrain_notes
from gcs_planner.vehicles.airframes import Airframe
from gcs_planner.vehicles.lookup import profile_for

__all__ = ["plan_survey_request"]


def _transit(request: MissionRequest, terrain: Terrain, name: str, start: Endpoint,
             goal: Endpoint, progress: ProgressFn | None) -> RoutePlan:
    from gcs_planner.app.plan import _copter, route_request

    leg = dataclasses.replace(request, start=start, goal=goal)
    plan = plan_route(route_request(leg, terrain, name),
                      rng=np.random.default_rng(request.planner.seed), progress=progress)
    plan, _, _ = _copter(plan, terrain, leg)
    return plan


def _at(point: FloatArray, agl_m: float) -> Endpoint:
    return Endpoint(float(point[0]), float(point[1]), agl_m, AltRef.AGL)


def plan_survey_request(request: MissionRequest, progress: ProgressFn | None = None
                        ) -> PlanResult:
    """Plan ``request`` (its ``survey`` set) into a proven, camera-triggering mission."""
    from gcs_planner.app.plan import request_terrain

    assert request.survey is not None
    started = time.perf_counter()
    terrain, name = request_terrain(request)
    plane = request.airframe is Airframe.PLANE
    if plane:
        from gcs_planner.app.plane_survey import plan_plane_survey

        flown = plan_plane_survey(request, terrain, name, progress)
        survey, path, mission, offset, plans = (flown.survey, flown.path, flown.mission,
                                                flown.offset, list(flown.plans))
        nodes, on, off = flown.nodes, flown.camera_on, flown.camera_off
        speed = flown.flight.ground_speed_m_s
    else:
        survey, path, mission, offset, plans = _copter_survey(request, terrain, name,
                                                              progress)
        nodes, on, off = len(survey.path.points), survey.camera_on, survey.camera_off
        speed = request.mission.cruise_speed_m_s
    profile = profile_for(request.mission.firmware, request.mission.vehicle_type)
    capture_s = survey.trigger_m / speed if profile.survey_camera == "capture" else None
    mission = with_camera(mission, node_items(mission, len(path), plane=plane),
                          (on + offset).tolist(), (off + offset).tolist(),
                          survey.trigger_m, capture_s=capture_s)
    items = node_items(mission, len(path), plane=plane)
    first, last = items[offset], items[offset + nodes - 1]
    pattern = survey_complex_item(survey, first, last - first + 1)
    mission = dataclasses.replace(mission, fence=request.airspace.zones)
    legs = mission_legs(mission, terrain)
    if plane:
        from gcs_planner.app.plane_survey import pattern_turns_cleared

        legs = pattern_turns_cleared(legs, (pattern,))
    written = judge(legs, request.limits)
    feasible, reason = _verdict(written.feasible, written.reason, survey)
    datum = datum_warning(terrain)  # type: ignore[arg-type]
    warnings = (*([datum] if datum else []), *terrain_notes(terrain),
                *mission_warnings(mission))
    cost = dict(plans[0].cost) if plans else {}
    history = plans[0].history if plans else np.zeros(0)
    timing = MappingProxyType({"plan": time.perf_counter() - started})
    return PlanResult(request, name, path, written, feasible, reason, cost, mission,
                      history, timing, warnings, terrain=terrain, survey=survey,
                      complex_items=(pattern,))


def _copter_survey(request: MissionRequest, terrain: Terrain, name: str,
                   progress: ProgressFn | None
                   ) -> tuple[SurveyPlan, FloatArray, Mission, int, list[RoutePlan]]:
    """A copter's survey: the held lines, transits from the start and to the goal, the
    mission, the path index of the survey's first waypoint, the transit plans."""
    from gcs_planner.app.plan import _mission

    start, goal = request.start, request.goal
    if goal is None:
        goal = start
    assert start is None or isinstance(start, Endpoint)
    assert goal is None or isinstance(goal, Endpoint)
    assert request.survey is not None
    survey = plan_survey(request.survey, terrain, clearance_m=request.required_clearance_m,
                         start=None if start is None else (start.lat, start.lon),
                         finish=None if goal is None else (goal.lat, goal.lon),
                         speed_m_s=request.mission.cruise_speed_m_s)
    held = survey.path.points
    parts: list[FloatArray] = []
    plans: list[RoutePlan] = []
    if start is not None:
        into = _transit(request, terrain, name, start, _at(held[0], survey.agl_m), progress)
        plans.append(into)
        parts.append(into.geodetic[:-1])  # its end is the survey's first waypoint
    offset = sum(len(p) for p in parts)
    parts.append(held)
    if goal is not None:
        out = _transit(request, terrain, name, _at(held[-1], survey.agl_m), goal, progress)
        plans.append(out)
        parts.append(out.geodetic[1:])
    path = np.concatenate(parts)
    return survey, path, _mission(path, terrain, request.mission), offset, plans


def _verdict(feasible: bool, reason: str, survey: SurveyPlan) -> tuple[bool, str]:
    left = survey.coverage.uncovered_m2
    if feasible and left > 0.01:
        return False, f"the photos leave {left:.1f} m2 of the survey area uncovered"
    return feasible, reason
