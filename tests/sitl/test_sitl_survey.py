"""A survey flown on ArduCopter SITL by ``fly`` (issue 29, the SITL acceptance line).

A 250 x 150 m polygon on the default tile's valley slope (40 m of fall across it), 50 m
above our DEM, a camera giving five lines 31.5 m apart and a photo every 12.5 m: ``plan``
says 100 photos. The copter takes off beside the polygon; ``PlannerService.fly`` uploads and
flies the mission (our DEM served to its terrain requests). A second connection (SITL's
SERIAL1) hears what the vehicle says it did, independently of the link that flies it:

- CAMERA_FEEDBACK, sent by ``AP_Camera_Backend::log_picture`` for every photo when no
  feedback pin is set (CAM1_FEEDBAK_PIN -1, the default): the distinct ``img_idx`` must
  number the planned photos within 5 %;
- GLOBAL_POSITION_INT and MISSION_ITEM_REACHED: the positions between each line's camera-on
  waypoint and its camera-off waypoint must stay within ``agl_tolerance_m`` + 5 m of
  ``agl_m`` over our DEM's bilinear height (the 5 m: SITL's tracking, as
  ``TRACKING_TOLERANCE_M``).

The camera. ArduCopter only runs DO_SET_CAM_TRIGG_DIST (``AP_Mission::start_command_camera``
-> ``AP_Camera::set_trigger_distance``) when a camera backend exists, and
``AP_Camera::init`` creates backends once, at boot, from CAM1_TYPE (0, none, by default):
CAM1_TYPE 1 (servo) with SERVO9_FUNCTION 10 (camera trigger) is a servo-triggered camera,
``AP_Camera_Servo::trigger_pic`` pulses that output, and each photo is counted and reported.
Two things measured on this SITL decide how they are set:

- ``param set CAM1_TYPE 1`` and a reboot (MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN) does not
  survive: SITL's reboot ``execv``s its own arguments less a literal ``-w``
  (``HAL_SITL::run``), and the harness boots with ``--wipe``, so the reboot wipes it again
  (CAM1_TYPE 1 before the reboot, 0 after; booted with ``-w`` instead, it stays 1).
- A defaults file's ``CAM1_TYPE 1`` alone is undone at boot: ``AP_Camera::convert_params``
  runs while CAM1_TYPE is not saved (a default is not) and sets it from the pre-4.4
  parameters, to 1 only if a servo output has function 10, else to 0 (read back 0).

So the test boots SITL from a folder of its own whose ``copter.parm`` is the shared one
plus ``SERVO9_FUNCTION 10`` and ``CAM1_TYPE 1``, and reads the camera parameters the count
depends on back through our parameter path before flying.

Measured (ArduCopter SITL of May 2025, speedup 10, three runs; ``pytest -s`` prints them):
100 CAMERA_FEEDBACK of 100 planned, 20 on each line, none off the lines; the first photo of
each line within 0.1 m of the planned one, the intervals 12.58-12.61 m on average
(12.52-12.72 m) for 12.5 m planned (AP_Camera checks the distance at 50 Hz, so each
interval comes out up to 0.2 m long at 10 m/s), so the last photo falls 1.6-2.1 m past the
planned last point, inside the half trigger distance (6.25 m) the camera stays on; positions
on the lines 48.1-50.7 m above our DEM, within 0.1 m of the line; the turnaround waypoints
passed within 0.8-1.8 m; SITL's ground (its TERRAIN_REPORT over the polygon, a 100 m grid
filled from our DEM) 0.2-3.0 m below our DEM's bilinear height; at rest at home 0.1 m above
it. The test takes about 50 s of wall time.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from survey_flight import (
    CAMERA,
    CAMERA_PARAMS,
    SurveyRecorder,
    assert_photos,
    camera_lines,
    camera_sitl_dir,
    on_line_positions,
    report,
)

from gcs_planner.app import PlannerService
from gcs_planner.app.serialize.plan import plan_json
from gcs_planner.link import VehicleLink
from gcs_planner.link.param_ops import get_param
from gcs_planner.request import parse_request
from gcs_planner.testing import TRACKING_TOLERANCE_M, arducopter, recording

pytestmark = pytest.mark.sitl

SPEEDUP = 10.0
AGL_M, AGL_TOL_M = 50.0, 5.0
POLYGON = [[46.1175, -29.9330], [46.1175, -29.92976], [46.11885, -29.92976],
           [46.11885, -29.9330]]
"""250 m east-west by 150 m north-south on the default tile, the ground falling 40 m
northward (470 m AMSL at the south edge, 428 m at the north)."""
TAKEOFF = (46.1171, -29.9335)

def _request():
    return parse_request({
        "route": {"start": {"lat": TAKEOFF[0], "lon": TAKEOFF[1], "alt_m": 40,
                            "alt_ref": "agl"}},
        "constraints": {"clearance_m": 30.0},
        "planner": {"iterations": 150, "seed": 2},
        "mission": {"speed_m_s": 10, "takeoff_alt_m": 40, "finish": "land"},
        "survey": {"polygon": POLYGON, "agl_m": AGL_M, "agl_tolerance_m": AGL_TOL_M,
                   "side_overlap_pct": 58, "front_overlap_pct": 75, "camera": CAMERA}})


def test_a_survey_flown_on_sitl_takes_the_planned_photos_at_the_planned_height(
        sitl_dir: Path, tmp_path: Path) -> None:
    service = PlannerService()
    result = service.plan(_request())
    assert result.feasible, result.reason
    survey = result.survey
    assert survey is not None
    planned = plan_json(result)["survey"]["photos"]  # what ``plan --json`` reports
    assert planned == survey.photo_count and len(survey.lines) == 5
    lines = camera_lines(result)
    assert len(lines) == len(survey.lines)
    dem = result.terrain
    assert dem is not None and result.mission.home is not None

    folder = camera_sitl_dir(sitl_dir, tmp_path / "sitl")
    with arducopter(result.mission.home, SPEEDUP, sitl_dir=folder) as sitl:
        with VehicleLink.open(sitl.connection) as link:
            link.wait_vehicle(5.0)
            held = {name: get_param(link, name).value for name in CAMERA_PARAMS}
        assert held == pytest.approx(CAMERA_PARAMS), held
        with recording(sitl.monitor, SurveyRecorder) as recorder:
            flown = service.fly(result, sitl.connection, timeout_s=15.0)
        track, heard = recorder.track, recorder.photos()

    assert flown.upload is not None and flown.upload.verified
    assert flown.flight is not None and flown.flight.landed
    photos = sorted({p.img_idx: p for p in heard}.values(), key=lambda p: p.img_idx)
    report(result, survey, recorder, photos, lines, track)

    assert_photos(photos, survey, planned)
    for wp_on, wp_off in lines:  # the height, over our DEM
        on_line_positions(track, wp_on, wp_off, dem, AGL_M, AGL_TOL_M + TRACKING_TOLERANCE_M)
