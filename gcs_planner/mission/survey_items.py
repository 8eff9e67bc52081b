"""A survey's camera in the mission: DO_SET_CAM_TRIGG_DIST on after each line's camera-on
waypoint, off (distance 0) after its camera-off waypoint, as QGroundControl's survey writes
them for ArduPilot (PX4 runs them too), or the camera protocol's IMAGE_START_CAPTURE /
IMAGE_STOP_CAPTURE for a vehicle whose profile says so; and the survey as QGC's
``ComplexItem`` for a ``.plan``.

ArduPilot starts the DO items that follow a waypoint when it reaches that waypoint
(``AP_Mission::advance_current_nav_cmd``), so the camera fires at the line's start (param3
1: one photo at once) and then every ``trigger_m`` of horizontal distance flown
(``AP_Camera``), until the item that sets the distance to 0 at the line's end.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from gcs_planner.mission.commands import (
    FRAME_MISSION,
    NAV_LOITER_TO_ALT,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
)
from gcs_planner.mission.complex_items import ITEMS_KEY, TRANSECT_KEY, ComplexItem
from gcs_planner.mission.items import MissionItem
from gcs_planner.mission.model import Mission
from gcs_planner.survey.plan import SurveyPlan

__all__ = ["DO_SET_CAM_TRIGG_DIST", "IMAGE_START_CAPTURE", "IMAGE_STOP_CAPTURE",
           "CAMERA_COMMANDS", "with_camera", "node_items", "survey_complex_item"]

DO_SET_CAM_TRIGG_DIST = 206
IMAGE_START_CAPTURE, IMAGE_STOP_CAPTURE = 2000, 2001
CAMERA_COMMANDS = frozenset({DO_SET_CAM_TRIGG_DIST, IMAGE_START_CAPTURE, IMAGE_STOP_CAPTURE})


def node_items(mission: Mission, nodes: int, *, plane: bool = False) -> list[int]:
    """The index of the item of each of the ``nodes`` path nodes the mission was built from
    (``mission.builder`` writes one NAV_WAYPOINT per node, in order). A plane's first node
    is the top of its climb-out, reached by NAV_TAKEOFF (or the climbing circle after it),
    and its landing adds the approach waypoint after the last node."""
    waypoints = [k for k, item in enumerate(mission.items) if item.command == NAV_WAYPOINT]
    if plane:
        first = max(k for k, item in enumerate(mission.items[:waypoints[0]])
                    if item.command in (NAV_TAKEOFF, NAV_LOITER_TO_ALT))
        waypoints = [first, *waypoints[:nodes - 1]]
    if len(waypoints) != nodes:
        raise ValueError(f"the mission has {len(waypoints)} waypoints for {nodes} nodes")
    return waypoints


def _camera_item(seq: int, trigger_m: float, on: bool, capture_s: float | None
                 ) -> MissionItem:
    if capture_s is None:  # DO_SET_CAM_TRIGG_DIST: param1 metres (0: off), param3 1: one now
        return MissionItem(seq=seq, frame=FRAME_MISSION, command=DO_SET_CAM_TRIGG_DIST,
                           param1=trigger_m if on else 0.0, param3=1.0 if on else 0.0)
    if on:  # IMAGE_START_CAPTURE: param2 the interval (s), param3 0: until stopped
        return MissionItem(seq=seq, frame=FRAME_MISSION, command=IMAGE_START_CAPTURE,
                           param2=capture_s)
    return MissionItem(seq=seq, frame=FRAME_MISSION, command=IMAGE_STOP_CAPTURE)


def with_camera(mission: Mission, node_item: Sequence[int], on: Sequence[int],
                off: Sequence[int], trigger_m: float, *, capture_s: float | None = None
                ) -> Mission:
    """``mission`` with the camera switched on after the waypoints of nodes ``on`` and off
    after those of ``off`` (node indices; ``node_item`` maps a node to its item): by
    distance, or with ``capture_s`` by the camera protocol's interval (a vehicle profile's
    ``survey_camera`` "capture": the trigger distance over the survey's speed)."""
    after = {node_item[node]: True for node in on} | {node_item[node]: False for node in off}
    items: list[MissionItem] = []
    for index, item in enumerate(mission.items):
        items.append(dataclasses.replace(item, seq=len(items)))
        if index in after:
            items.append(_camera_item(len(items), trigger_m, after[index], capture_s))
    return dataclasses.replace(mission, items=tuple(items))


def _camera_calc(plan: SurveyPlan) -> dict[str, Any]:
    """QGC's ``CameraCalc::save`` of a custom camera at the survey's height."""
    cam, overlaps = plan.spec.camera, plan.spec.overlaps
    return {"version": 1, "CameraName": "Custom Camera", "AdjustedFootprintSide": plan.spacing_m,
            "AdjustedFootprintFrontal": plan.trigger_m, "DistanceToSurface": plan.agl_m,
            "DistanceToSurfaceRelative": True, "SensorWidth": cam.sensor_w_mm,
            "SensorHeight": cam.sensor_h_mm, "ImageWidth": cam.image_w_px,
            "ImageHeight": cam.image_h_px, "FocalLength": cam.focal_mm,
            "Landscape": cam.landscape, "FixedOrientation": False, "MinTriggerInterval": 0,
            "ValueSetIsDistance": plan.spec.agl_m is not None,
            "ImageDensity": cam.gsd_cm(plan.agl_m), "FrontalOverlap": overlaps.front_pct,
            "SideOverlap": overlaps.side_pct}


def survey_complex_item(plan: SurveyPlan, first: int, count: int) -> ComplexItem:
    """The survey as QGC saves a ``SurveyComplexItem`` (``complexItemType`` "survey", its
    polygon, camera, angle, turnaround) or a ``CorridorScanComplexItem`` (its polyline and
    width) holding ``count`` mission items from ``first`` (its ``Items``, written by
    ``mission.plan`` from ours): QGC opens it as an editable survey and flies those items
    until it is edited. QGC's own terrain following is off: our items hold the height."""
    ends = [plan.origin.latlon(np.array([line.start, line.end])) for line in plan.lines]
    visual = [[float(lat), float(lon)] for pair in ends for lat, lon in pair]
    transect = {"version": 2, "CameraCalc": _camera_calc(plan),
                "CameraTriggerInTurnAround": False, "HoverAndCapture": False,
                "Refly90Degrees": False, "TurnAroundDistance": plan.spec.turnaround_m,
                "FollowTerrain": False, "VisualTransectPoints": visual, "CameraShots":
                plan.photo_count, ITEMS_KEY: []}
    raw: dict[str, Any] = {"type": "ComplexItem", TRANSECT_KEY: transect}
    if plan.spec.corridor:
        raw.update(complexItemType="CorridorScan", version=3, CorridorWidth=plan.spec.width_m,
                   EntryPoint=0, polyline=[list(v) for v in plan.spec.corridor])
        kind = "CorridorScan"
    else:
        raw.update(complexItemType="survey", version=5, angle=plan.angle_deg,
                   entryLocation=0, flyAlternateTransects=False, splitConcavePolygons=False,
                   polygon=[list(v) for v in plan.spec.polygon])
        kind = "survey"
    return ComplexItem(kind, first, count, raw)
