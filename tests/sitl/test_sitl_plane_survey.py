"""A plane's survey flown on ArduPlane SITL by ``fly`` (issue 29 point 5: planes, whose
turnarounds respect the turn radius).

Two polygons (gentle ground and a slope) and a bent corridor near the default tile's flat
shelf, 100 m above our DEM. The plane takes off from the shelf and lands back on it.
``plan`` orders the lines so that consecutive lines are at least two loiter radii apart
(where the area is wide enough), and enters each one 150 m before its first photo
(``survey.plane_pattern``). A second connection (SITL's SERIAL1) hears what the vehicle
says it did:

- CAMERA_FEEDBACK numbers the planned photos within 5 %, and none is taken off the lines;
- no "SIM Hit ground" before the landing;
- positions between each line's camera-on and camera-off waypoints stay within
  ``agl_tolerance_m`` of ``agl_m`` over our DEM, as ``plan`` promised (a plane flies the
  altitudes it is commanded, AMSL, so SITL's own ground does not enter: no tracking
  allowance as for copters), and within the survey's ``cross_track_m`` of the line, the error
  the coverage proof allows each photo.

Booted from a folder of its own whose ``plane.parm`` adds the servo camera, as the copter's
survey test does (``survey_flight.camera_sitl_dir``).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from survey_flight import (
    PLANE_AGL_M,
    PLANE_AREAS,
    SurveyRecorder,
    along_across,
    assert_photos,
    camera_lines,
    camera_sitl_dir,
    line_paths,
    on_line_positions,
    plane_survey_request,
    report,
)

from gcs_planner.app import PlannerService
from gcs_planner.link import VehicleLink
from gcs_planner.link.param_ops import get_param, set_param
from gcs_planner.testing import arduplane, recording, sitl_home

pytestmark = pytest.mark.sitl

SPEEDUP = 10.0


@pytest.mark.parametrize("area", sorted(PLANE_AREAS))
def test_a_plane_survey_flown_on_sitl_takes_the_planned_photos_on_its_lines(
        area: str, sitl_dir: Path, tmp_path: Path) -> None:
    service = PlannerService()
    shape, tolerance = PLANE_AREAS[area]
    result = service.plan(plane_survey_request(shape, tolerance))
    assert result.feasible, result.reason
    survey, mission = result.survey, result.mission
    assert survey is not None and mission.home is not None
    planned = survey.photo_count
    lines = camera_lines(result)
    assert len(lines) == len(survey.lines)
    dem = result.terrain
    assert dem is not None

    folder = camera_sitl_dir(sitl_dir, tmp_path / "sitl", "arduplane", "plane.parm")
    with arduplane(sitl_home(mission.home, mission.takeoff_heading_deg), SPEEDUP,
                   sitl_dir=folder) as sitl:
        with VehicleLink.open(sitl.connection) as link:
            link.wait_vehicle(5.0)
            assert get_param(link, "CAM1_TYPE").value == 1
            set_param(link, "RTL_AUTOLAND", 2)  # the operator's: DO_LAND_START needs it
        with recording(sitl.monitor, SurveyRecorder) as recorder:
            flown = service.fly(result, sitl.connection, timeout_s=15.0)
        track, heard = recorder.track, recorder.photos()

    assert flown.upload is not None and flown.upload.verified
    photos = sorted({p.img_idx: p for p in heard}.values(), key=lambda p: p.img_idx)
    report(result, survey, recorder, photos, lines, track)
    landing = next((i for i, t in enumerate(recorder.texts) if t.endswith(" Land")),
                   len(recorder.texts))
    hits = [t for t in recorder.texts[:landing] if "Hit ground" in t]
    assert not hits, recorder.texts

    assert_photos(photos, survey, planned)
    for (wp_on, wp_off), path in zip(lines, line_paths(survey), strict=True):
        on_line = on_line_positions(track, wp_on, wp_off, dem, PLANE_AGL_M, tolerance)
        _, off = along_across(survey.origin.xy(on_line[:, :2]), path)
        assert off.max() <= survey.cross_track_m, (wp_on, wp_off, float(off.max()))
    assert flown.flight is not None and flown.flight.landed
