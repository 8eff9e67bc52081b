"""Before a plane's mission is sent: judged again with the vehicle's own parameters and the
heading it points at, so that a plane configured otherwise than its defaults, or lined up
elsewhere, is refused before anything reaches it (issue 22 point 1).

The plan was proven with the firmware's parameter defaults (AIRSPEED_CRUISE, TECS_CLMB_MAX,
TECS_SINK_MAX, WP_LOITER_RAD, RTL_ALTITUDE) and a takeoff heading. Here they are read from
the vehicle (PARAM_REQUEST_READ by name; VFR_HUD for the heading), the flown path is proven
again with them (``mission.plane_track``) and judged against the request's limits with the
vehicle's climb limit; a mission with DO_LAND_START also needs RTL_AUTOLAND set (ArduPlane
refuses to arm without it: "PreArm: DO_LAND_START set and RTL_AUTOLAND disabled").
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from typing import TYPE_CHECKING

from gcs_planner.errors import GcsPlannerError, InputError
from gcs_planner.mission.legs import judge
from gcs_planner.mission.plane_track import plane_legs
from gcs_planner.planning.limits import LimitOrigin, ParamValue, VehicleParams
from gcs_planner.vehicles.flight_limits import PlaneFlight

if TYPE_CHECKING:
    from gcs_planner.app.result import PlanResult
    from gcs_planner.link import VehicleLink

__all__ = ["PLANE_PARAMS", "HEADING_TOLERANCE_DEG", "check_plane", "vehicle_flight",
           "judge_on_vehicle"]

PLANE_PARAMS = {"AIRSPEED_CRUISE": "m/s", "TECS_CLMB_MAX": "m/s", "TECS_SINK_MAX": "m/s",
                "WP_LOITER_RAD": "m", "RTL_ALTITUDE": "m", "ROLL_LIMIT_DEG": "deg",
                "ALT_SLOPE_MIN": "m"}
OLD_NAMES = {"ALT_SLOPE_MIN": "GLIDE_SLOPE_MIN"}
"""What ArduPlane called a parameter before 4.7, read when the vehicle lacks the new name."""
HEADING_TOLERANCE_DEG = 10.0
"""How far the plane may point from the plan's takeoff heading before its climb-out is
judged along where it points instead."""
_DO_LAND_START = 189
_VFR_HUD = 74


def vehicle_flight(values: dict[str, float]) -> PlaneFlight:
    """How the plane flies with its parameters ``values`` (``PLANE_PARAMS``)."""
    return PlaneFlight(values["AIRSPEED_CRUISE"], values["TECS_CLMB_MAX"],
                       values["TECS_SINK_MAX"], abs(values["WP_LOITER_RAD"]),
                       values["RTL_ALTITUDE"], values["ROLL_LIMIT_DEG"],
                       values["ALT_SLOPE_MIN"])


def judge_on_vehicle(result: PlanResult, values: dict[str, float],
                     heading_deg: float | None) -> str | None:
    """Why the plan cannot be flown by the vehicle with parameters ``values`` pointing at
    ``heading_deg`` (None: as planned), or None when it can."""
    from gcs_planner.app.plane_survey import pattern_turns_cleared

    flight = vehicle_flight(values)
    mission = result.mission
    planned = mission.takeoff_heading_deg
    if heading_deg is not None and planned is not None and _apart(heading_deg, planned) > \
            HEADING_TOLERANCE_DEG:
        mission = dataclasses.replace(mission, takeoff_heading_deg=heading_deg)
    params = tuple(ParamValue(name, float(values[name]), PLANE_PARAMS[name])
                   for name in ("TECS_CLMB_MAX", "AIRSPEED_CRUISE"))
    limits = result.request.limits
    if flight.climb_deg < limits.max_climb_deg:
        others = tuple(o for o in limits.origins if o.limit != "max_climb_deg")
        limits = dataclasses.replace(limits, max_climb_deg=flight.climb_deg, origins=(
            *others, LimitOrigin("max_climb_deg", VehicleParams("plane", params))))
    assert result.terrain is not None
    try:
        legs = pattern_turns_cleared(plane_legs(mission, result.terrain, flight),
                                     result.complex_items)
        verdict = judge(legs, limits)
    except InputError as err:  # a circle tighter than it turns
        return f"with the vehicle's parameters: {err.message}"
    if verdict.feasible:
        return None
    shown = ", ".join(f"{name} {values[name]:g}" for name in PLANE_PARAMS)
    where = "" if mission is result.mission else (
        f" pointing at {heading_deg:.0f} deg (the plan's takeoff heading is {planned:.0f} "
        "deg: line it up)")
    return f"with the vehicle's parameters ({shown}){where}: {verdict.reason}"


def _read(link: VehicleLink, name: str) -> float:
    """``name``'s value, or its name before 4.7's (``OLD_NAMES``) when the vehicle lacks it."""
    from gcs_planner.link.param_ops import get_param

    try:
        return float(get_param(link, name).value)
    except InputError:
        if name not in OLD_NAMES:
            raise
        return float(get_param(link, OLD_NAMES[name]).value)


def _apart(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def _heading(link: VehicleLink) -> float | None:
    """VFR_HUD's heading (degrees), asked for once (MAV_CMD_REQUEST_MESSAGE)."""
    with link.subscribe("VFR_HUD") as inbox:
        with contextlib.suppress(GcsPlannerError):  # unanswered: listen for a streamed one
            link.command(512, float(_VFR_HUD))
        msg = link.next_message(inbox, 3.0)
    return None if msg is None else float(msg.heading) % 360.0


def check_plane(link: VehicleLink, result: PlanResult) -> None:
    """Read the plane's parameters and heading and judge the plan with them; InputError
    (nothing sent) naming the leg, the limit and the parameters when it cannot be flown."""
    names = [*PLANE_PARAMS]
    if any(item.command == _DO_LAND_START for item in result.mission.items):
        names.append("RTL_AUTOLAND")
    values = {name: _read(link, name) for name in names}
    if values.get("RTL_AUTOLAND") == 0:
        raise InputError("the mission lands through DO_LAND_START and the vehicle's "
                         "RTL_AUTOLAND is 0, so ArduPlane will not arm: set RTL_AUTOLAND "
                         "(e.g. 'param set RTL_AUTOLAND 2'); nothing was sent")
    heading = _heading(link)
    if heading is not None and not math.isfinite(heading):
        heading = None
    why = judge_on_vehicle(result, values, heading)
    if why is not None:
        raise InputError(f"{why}; nothing was sent")
