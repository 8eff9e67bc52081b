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

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely

from gcs_planner.app import PlannerService
from gcs_planner.app.result import PlanResult
from gcs_planner.app.serialize.plan import plan_json
from gcs_planner.link import VehicleLink
from gcs_planner.link.mav import mavlink
from gcs_planner.link.param_ops import get_param
from gcs_planner.mission.commands import NAV_WAYPOINT
from gcs_planner.mission.survey_items import DO_SET_CAM_TRIGG_DIST
from gcs_planner.request import parse_request
from gcs_planner.survey.plan import SurveyPlan
from gcs_planner.testing import TRACKING_TOLERANCE_M, TrackRecorder, arducopter, recording
from gcs_planner.testing.track import FlownTrack

pytestmark = pytest.mark.sitl

SPEEDUP = 10.0
PHOTO_TOL = 0.05
"""CAMERA_FEEDBACK photos within 5 % of the planned count (issue 29)."""
AGL_M, AGL_TOL_M = 50.0, 5.0
POLYGON = [[46.1175, -29.9330], [46.1175, -29.92976], [46.11885, -29.92976],
           [46.11885, -29.9330]]
"""250 m east-west by 150 m north-south on the default tile, the ground falling 40 m
northward (470 m AMSL at the south edge, 428 m at the north)."""
TAKEOFF = (46.1171, -29.9335)
CAMERA = {"sensor_w_mm": 13.2, "sensor_h_mm": 8.8, "focal_mm": 8.8, "image_w_px": 5472,
          "image_h_px": 3648}
CAMERA_LINES = "SERVO9_FUNCTION 10\nCAM1_TYPE 1\n"
CAMERA_PARAMS = {"CAM1_TYPE": 1, "SERVO9_FUNCTION": 10, "CAM1_FEEDBAK_PIN": -1,
                 "CAM1_INTRVAL_MIN": 0.0, "CAM_AUTO_ONLY": 0, "CAM_MAX_ROLL": 0}
"""What the photo count depends on: a servo camera on output 9, no feedback pin (so a
feedback message per trigger), no least interval between photos, distance triggering in
every mode, no roll limit (a copter turning at a line's end would otherwise skip a
photo)."""


@dataclass(frozen=True, slots=True)
class Feedback:
    """One CAMERA_FEEDBACK: the vehicle's image index, where it says it took it, when."""

    img_idx: int
    lat_deg: float
    lon_deg: float
    alt_msl_m: float
    t_s: float


class _SurveyRecorder(TrackRecorder):
    """The track, plus every CAMERA_FEEDBACK and STATUSTEXT heard, and TERRAIN_REPORT
    (the ground under the vehicle by its own terrain database: what SITL's ground is)."""

    def __init__(self, connection: str) -> None:
        super().__init__(connection, rate_hz=5)
        self.feedback: list[Feedback] = []
        self.texts: list[str] = []
        self.ground: list[tuple[float, float, float]] = []

    def on_message(self, msg: Any, now: float) -> None:
        asked = self.vehicle is not None
        super().on_message(msg, now)
        if not asked and self.vehicle is not None:  # TERRAIN_REPORT is in EXTRA3
            self.conn.mav.request_data_stream_send(*self.vehicle,
                                                   mavlink.MAV_DATA_STREAM_EXTRA3, 2, 1)
        kind = msg.get_type()
        if kind == "TERRAIN_REPORT" and msg.spacing > 0 and (msg.lat, msg.lon) != (0, 0):
            with self._lock:
                self.ground.append((msg.lat / 1e7, msg.lon / 1e7, float(msg.terrain_height)))
        elif kind == "CAMERA_FEEDBACK":
            with self._lock:
                self.feedback.append(Feedback(int(msg.img_idx), msg.lat / 1e7, msg.lng / 1e7,
                                              float(msg.alt_msl), now))
        elif kind == "STATUSTEXT":
            with self._lock:
                self.texts.append(str(msg.text))

    def photos(self) -> list[Feedback]:
        """Every CAMERA_FEEDBACK heard so far (a snapshot)."""
        with self._lock:
            return list(self.feedback)


def _request():
    return parse_request({
        "route": {"start": {"lat": TAKEOFF[0], "lon": TAKEOFF[1], "alt_m": 40,
                            "alt_ref": "agl"}},
        "constraints": {"clearance_m": 30.0},
        "planner": {"iterations": 150, "seed": 2},
        "mission": {"speed_m_s": 10, "takeoff_alt_m": 40, "finish": "land"},
        "survey": {"polygon": POLYGON, "agl_m": AGL_M, "agl_tolerance_m": AGL_TOL_M,
                   "side_overlap_pct": 58, "front_overlap_pct": 75, "camera": CAMERA}})


def _camera_sitl_dir(shared: Path, folder: Path) -> Path:
    """A SITL folder of our own: the shared binary, its defaults plus the servo camera."""
    folder.mkdir()
    (folder / "arducopter").symlink_to(shared / "arducopter")
    defaults = (shared / "copter.parm").read_text()
    (folder / "copter.parm").write_text(defaults.rstrip("\n") + "\n" + CAMERA_LINES)
    return folder


def _camera_lines(result: PlanResult) -> list[tuple[int, int]]:
    """(camera-on waypoint, camera-off waypoint) wire seqs of each line, in flight order:
    the waypoint each DO_SET_CAM_TRIGG_DIST follows (wire seq = item seq + 1, home is 0)."""
    on: list[int] = []
    off: list[int] = []
    last_wp = -1
    for item in result.mission.items:
        if item.command == NAV_WAYPOINT:
            last_wp = item.seq + 1
        elif item.command == DO_SET_CAM_TRIGG_DIST:
            (on if item.param1 > 0 else off).append(last_wp)
    assert len(on) == len(off) > 0
    return list(zip(on, off, strict=True))


def _line_xy(survey: SurveyPlan) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each line's first and last photo point, ENU metres (in the order flown)."""
    return [(np.asarray(line.start), np.asarray(line.end)) for line in survey.lines]


def _along_across(xy: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray,
                                                                          np.ndarray]:
    """Distance along a -> b from a, and the unsigned distance off that line, metres."""
    u = (b - a) / np.hypot(*(b - a))
    d = xy - a
    return d @ u, np.abs(d[:, 0] * u[1] - d[:, 1] * u[0])


def _photo_lines(photos: list[Feedback], survey: SurveyPlan) -> np.ndarray:
    """The line each photo was taken on (nearest line, -1 when more than half a spacing
    from every line or outside its ends by more than a trigger distance)."""
    if not photos:
        return np.zeros(0, dtype=np.intp)
    xy = survey.origin.xy(np.array([[p.lat_deg, p.lon_deg] for p in photos]))
    best = np.full(len(photos), -1, dtype=np.intp)
    best_off = np.full(len(photos), survey.spacing_m / 2.0)
    for k, (a, b) in enumerate(_line_xy(survey)):
        along, off = _along_across(xy, a, b)
        length = float(np.hypot(*(b - a)))
        inside = (along >= -survey.trigger_m) & (along <= length + survey.trigger_m)
        better = inside & (off < best_off)
        best[better], best_off[better] = k, off[better]
    return best


def _report(result: PlanResult, survey: SurveyPlan, recorder: _SurveyRecorder,
            photos: list[Feedback], lines: list[tuple[int, int]], track: FlownTrack) -> None:
    """What the firmware did against the model, printed (``pytest -s``) for the record."""
    on_line = _photo_lines(photos, survey)
    dem = result.terrain
    assert dem is not None
    print(f"\nplanned {survey.photo_count} photos on {len(survey.lines)} lines, trigger "
          f"{survey.trigger_m:.2f} m; CAMERA_FEEDBACK {len(photos)} distinct img_idx "
          f"{photos[0].img_idx if photos else '-'}..{photos[-1].img_idx if photos else '-'}, "
          f"{int(np.count_nonzero(on_line < 0))} off every line")
    for k, ((a, b), (wp_on, wp_off)) in enumerate(zip(_line_xy(survey), lines, strict=True)):
        mine = [p for p, n in zip(photos, on_line, strict=True) if n == k]
        planned = survey.lines[k].photos
        flown = track.between(wp_on, wp_off)
        pts = flown.as_array()
        text = f"line {k} (wp {wp_on}->{wp_off}): photos {len(mine)}/{planned}"
        if mine:
            xy = survey.origin.xy(np.array([[p.lat_deg, p.lon_deg] for p in mine]))
            along, off = _along_across(xy, a, b)
            gaps = np.diff(along)
            text += (f", first {along[0]:+.1f} m, last {along[-1] - np.hypot(*(b - a)):+.1f} m"
                     f" from the planned ends, spacing {gaps.mean():.2f} m "
                     f"({gaps.min():.2f}..{gaps.max():.2f})" if len(gaps) else "")
            shot = np.array([[p.lat_deg, p.lon_deg, p.alt_msl_m] for p in mine])
            photo_agl = shot[:, 2] - dem.height(shot[:, 0], shot[:, 1])
            text += (f", photo off-line max {off.max():.1f} m, photo AGL "
                     f"{photo_agl.min():.1f}..{photo_agl.max():.1f} m")
        if len(pts):
            agl = pts[:, 2] - dem.height(pts[:, 0], pts[:, 1])
            _, cross = _along_across(survey.origin.xy(pts[:, :2]), a, b)
            text += (f"; track {len(pts)} pts AGL {agl.min():.1f}..{agl.max():.1f} m, "
                     f"cross-track max {cross.max():.1f} m")
        print(text)
    home = result.mission.home
    assert home is not None
    rest = list(track.points[:5])
    if rest:
        print(f"at rest before takeoff: {rest[0].alt_amsl_m - home.alt_amsl_m:+.2f} m from "
              f"our DEM's home height {home.alt_amsl_m:.2f} m")
    turns = [np.asarray(p) for line in survey.lines for p in (line.in_at, line.out_at)]
    flown_xy = survey.origin.xy(track.as_array()[:, :2])
    missed = [float(np.hypot(*(flown_xy - t).T).min()) for t in turns]
    ground = np.array(recorder.ground).reshape(-1, 3)
    inside = [k for k, (la, lo) in enumerate(ground[:, :2])
              if survey.area.contains(shapely.Point(survey.origin.xy(np.array([[la, lo]]))[0]))]
    if inside:
        apart = ground[inside, 2] - dem.height(ground[inside, 0], ground[inside, 1])
        print(f"SITL's ground (TERRAIN_REPORT, {len(inside)} over the polygon) minus our DEM: "
              f"{apart.min():+.1f}..{apart.max():+.1f} m (mean {apart.mean():+.1f})")
    print(f"turnaround waypoints passed within {min(missed):.1f}..{max(missed):.1f} m; "
          f"'SetCamTrigDst' texts: {sum('SetCamTrigDst' in t for t in recorder.texts)}")


def test_a_survey_flown_on_sitl_takes_the_planned_photos_at_the_planned_height(
        sitl_dir: Path, tmp_path: Path) -> None:
    service = PlannerService()
    result = service.plan(_request())
    assert result.feasible, result.reason
    survey = result.survey
    assert survey is not None
    planned = plan_json(result)["survey"]["photos"]  # what ``plan --json`` reports
    assert planned == survey.photo_count and len(survey.lines) == 5
    lines = _camera_lines(result)
    assert len(lines) == len(survey.lines)
    dem = result.terrain
    assert dem is not None and result.mission.home is not None

    folder = _camera_sitl_dir(sitl_dir, tmp_path / "sitl")
    with arducopter(result.mission.home, SPEEDUP, sitl_dir=folder) as sitl:
        with VehicleLink.open(sitl.connection) as link:
            link.wait_vehicle(5.0)
            held = {name: get_param(link, name).value for name in CAMERA_PARAMS}
        assert held == pytest.approx(CAMERA_PARAMS), held
        with recording(sitl.monitor, _SurveyRecorder) as recorder:
            flown = service.fly(result, sitl.connection, timeout_s=15.0)
        track, heard = recorder.track, recorder.photos()

    assert flown.upload is not None and flown.upload.verified
    assert flown.flight is not None and flown.flight.landed
    photos = sorted({p.img_idx: p for p in heard}.values(), key=lambda p: p.img_idx)
    _report(result, survey, recorder, photos, lines, track)

    # the camera: the vehicle's own count of photos, against the plan's; and none taken
    # off the lines (in a transit or a turnaround, where the camera should be off)
    assert abs(len(photos) - planned) <= math.floor(PHOTO_TOL * planned), (len(photos), planned)
    stray = [p for p, n in zip(photos, _photo_lines(photos, survey), strict=True) if n < 0]
    assert not stray, stray

    # the height: every position heard while a line's camera was on, over our DEM
    band = AGL_TOL_M + TRACKING_TOLERANCE_M
    for wp_on, wp_off in lines:
        on_line = track.between(wp_on, wp_off).as_array()
        assert len(on_line) > 10, (wp_on, wp_off, track.reached)
        agl = on_line[:, 2] - dem.height(on_line[:, 0], on_line[:, 1])
        worst = int(np.argmax(np.abs(agl - AGL_M)))
        assert abs(agl[worst] - AGL_M) <= band, (
            f"line wp {wp_on}->{wp_off}: {agl[worst]:.1f} m above our DEM at "
            f"{on_line[worst, 0]:.6f}, {on_line[worst, 1]:.6f} (allowed {AGL_M:g} +- {band:g})")
