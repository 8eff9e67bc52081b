"""What the survey SITL tests share: a recorder of the camera's CAMERA_FEEDBACK, the
vehicle's own terrain (TERRAIN_REPORT) and its texts; a SITL folder with a servo camera;
where each line's camera goes on and off in a mission; which line each photo was taken on;
and the printed report of a flight against its plan."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from gcs_planner.app.result import PlanResult
from gcs_planner.link.mav import mavlink
from gcs_planner.mission.commands import NAV_WAYPOINT
from gcs_planner.mission.survey_items import DO_SET_CAM_TRIGG_DIST
from gcs_planner.request import MissionRequest, parse_request
from gcs_planner.survey.plan import SurveyPlan
from gcs_planner.terrain.dem import Terrain
from gcs_planner.testing import TrackRecorder
from gcs_planner.testing.track import FlownTrack

CAMERA = {"sensor_w_mm": 13.2, "sensor_h_mm": 8.8, "focal_mm": 8.8, "image_w_px": 5472,
          "image_h_px": 3648}
CAMERA_LINES = "SERVO9_FUNCTION 10\nCAM1_TYPE 1\n"
CAMERA_PARAMS = {"CAM1_TYPE": 1, "SERVO9_FUNCTION": 10, "CAM1_FEEDBAK_PIN": -1,
                 "CAM1_INTRVAL_MIN": 0.0, "CAM_AUTO_ONLY": 0, "CAM_MAX_ROLL": 0}
"""What the photo count depends on: a servo camera on output 9, no feedback pin (so a
feedback message per trigger), no least interval between photos, distance triggering in
every mode, no roll limit (a vehicle turning at a line's end would otherwise skip a
photo)."""
PHOTO_TOL = 0.05
"""CAMERA_FEEDBACK photos within 5 % of the planned count (issue 29)."""

PLANE_SHELF = (46.12, -29.775)
"""The default tile's flat shelf the plane landing test lands on: plane surveys take off
and land there."""
PLANE_AGL_M = 100.0
PLANE_AREAS: dict[str, tuple[dict[str, Any], float]] = {
    # north-east of the shelf, 770 x 440 m, the ground 481-501 m AMSL (2-3 %), +- 4 m
    # (plan refuses +- 3: it keeps 3 m for the error of its model of the plane's height)
    "gentle": ({"polygon": [[46.1215, -29.7700], [46.1215, -29.7600], [46.1255, -29.7600],
                            [46.1255, -29.7700]]}, 4.0),
    # south-east of it, 960 x 440 m up a slope of 7-9 % (476-590 m AMSL), +- 7 m (the
    # plane's height lags too much there for less: plan refuses +- 6)
    "slope": ({"polygon": [[46.1080, -29.7775], [46.1080, -29.7650], [46.1120, -29.7650],
                           [46.1120, -29.7775]]}, 7.0),
    # a bent corridor 200 m wide over the gentle ground: 4 lines within 160 m, so some
    # turns are tighter than the plane's circle and the lead-in must absorb them
    "corridor": ({"corridor": [[46.1215, -29.7700], [46.1240, -29.7650], [46.1225, -29.7580]],
                  "width_m": 200.0}, 5.0),
}
"""Plane survey areas near the shelf (the survey table's shape keys) and their
``agl_tolerance_m``."""


def plane_survey_request(area: dict[str, Any], tolerance_m: float, *, iterations: int = 150,
                         route: dict[str, Any] | None = None) -> MissionRequest:
    """A plane's survey of ``area`` at ``PLANE_AGL_M``, from the shelf (``route``: instead)
    with a landing back there."""
    shelf = {"lat": PLANE_SHELF[0], "lon": PLANE_SHELF[1], "alt_m": 40, "alt_ref": "agl"}
    return parse_request({
        "route": route if route is not None else {"start": shelf},
        "constraints": {"clearance_m": 30.0},
        "planner": {"iterations": iterations, "seed": 2},
        "mission": {"vehicle": "plane", "finish": "land", "takeoff_alt_m": 40},
        "survey": {**area, "agl_m": PLANE_AGL_M, "agl_tolerance_m": tolerance_m,
                   "side_overlap_pct": 65, "front_overlap_pct": 75, "camera": CAMERA}})



@dataclass(frozen=True, slots=True)
class Feedback:
    """One CAMERA_FEEDBACK: the vehicle's image index, where it says it took it, when."""

    img_idx: int
    lat_deg: float
    lon_deg: float
    alt_msl_m: float
    t_s: float


class SurveyRecorder(TrackRecorder):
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


def camera_sitl_dir(shared: Path, folder: Path, binary: str = "arducopter",
                    defaults: str = "copter.parm") -> Path:
    """A SITL folder of our own: the shared binary, its defaults plus the servo camera
    (``CAMERA_LINES``: see ``test_sitl_survey``'s docstring for why a defaults file)."""
    folder.mkdir()
    (folder / binary).symlink_to(shared / binary)
    text = (shared / defaults).read_text()
    (folder / defaults).write_text(text.rstrip("\n") + "\n" + CAMERA_LINES)
    return folder


def camera_lines(result: PlanResult) -> list[tuple[int, int]]:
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


def line_paths(survey: SurveyPlan) -> list[np.ndarray]:
    """Each line's photo polyline (a corridor's bends), first photo to last, ENU metres
    (in the order flown)."""
    return [np.asarray(line.path, dtype=np.float64) for line in survey.lines]


def path_length(path: np.ndarray) -> float:
    return float(np.hypot(*np.diff(path, axis=0).T).sum())


def along_across(xy: np.ndarray, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance along the polyline ``path`` from its start (its end segments extended:
    negative before it), and the unsigned distance off it, metres."""
    a, d = path[:-1], np.diff(path, axis=0)
    seg = np.hypot(*d.T)
    t = ((xy[:, None, :] - a[None]) * d[None]).sum(axis=2) / np.maximum(seg ** 2, 1e-9)
    lo, hi = np.zeros(len(seg)), np.ones(len(seg))
    lo[0], hi[-1] = -np.inf, np.inf
    t = np.clip(t, lo, hi)
    dist = np.hypot(*(xy[:, None, :] - (a[None] + t[..., None] * d[None])).transpose(2, 0, 1))
    j = np.argmin(dist, axis=1)
    rows = np.arange(len(xy))
    start = np.concatenate([[0.0], np.cumsum(seg)[:-1]])
    return start[j] + t[rows, j] * seg[j], dist[rows, j]


def commanded_alt(survey: SurveyPlan, k: int, pts: np.ndarray) -> np.ndarray:
    """The altitude the mission commands under each of ``pts`` (lat, lon rows) on line
    ``k`` (in flight order): the held path's line between its ends, interpolated at the
    point of its camera-on .. camera-off polyline nearest each."""
    held = survey.path.points[survey.camera_on[k]:survey.camera_off[k] + 1]
    a_xy = survey.origin.xy(held[:, :2])
    xy = survey.origin.xy(pts[:, :2])
    d = a_xy[1:] - a_xy[:-1]
    span = np.maximum((d * d).sum(axis=1), 1e-9)
    t = np.clip(((xy[:, None, :] - a_xy[None, :-1, :]) * d[None]).sum(axis=2) / span, 0, 1)
    near = a_xy[None, :-1, :] + t[..., None] * d[None]
    j = np.argmin(((xy[:, None, :] - near) ** 2).sum(axis=2), axis=1)
    tj = t[np.arange(len(xy)), j]
    return held[j, 2] + tj * (held[j + 1, 2] - held[j, 2])


def photo_lines(photos: list[Feedback], survey: SurveyPlan) -> np.ndarray:
    """The line each photo was taken on (nearest line, -1 when more than half a spacing
    from every line, more than a trigger distance before its first photo or more than half
    one past its camera-off waypoint: the camera stays on past the last planned photo for
    the trigger's drift, so one more photo may be taken there)."""
    if not photos:
        return np.zeros(0, dtype=np.intp)
    xy = survey.origin.xy(np.array([[p.lat_deg, p.lon_deg] for p in photos]))
    best = np.full(len(photos), -1, dtype=np.intp)
    best_off = np.full(len(photos), survey.spacing_m / 2.0)
    offs = survey.origin.xy(survey.path.points[survey.camera_off, :2])
    for k, path in enumerate(line_paths(survey)):
        along, off = along_across(xy, path)
        last = float(along_across(offs[k:k + 1], path)[0][0])
        inside = (along >= -survey.trigger_m) & (along <= last + survey.trigger_m / 2.0)
        better = inside & (off < best_off)
        best[better], best_off[better] = k, off[better]
    return best


def assert_photos(photos: list[Feedback], survey: SurveyPlan, planned: int) -> None:
    """The vehicle's own count of photos is the plan's within ``PHOTO_TOL``, and none was
    taken off the lines (in a transit or a turnaround, where the camera should be off)."""
    assert abs(len(photos) - planned) <= math.floor(PHOTO_TOL * planned), (len(photos), planned)
    stray = [p for p, n in zip(photos, photo_lines(photos, survey), strict=True) if n < 0]
    assert not stray, stray


def on_line_positions(track: FlownTrack, wp_on: int, wp_off: int, dem: Terrain,
                      agl_m: float, band_m: float) -> np.ndarray:
    """Every position heard while a line's camera was on (between its waypoints), each
    asserted ``agl_m`` +- ``band_m`` above our DEM."""
    on_line = track.between(wp_on, wp_off).as_array()
    assert len(on_line) > 10, (wp_on, wp_off, track.reached)
    agl = on_line[:, 2] - dem.height(on_line[:, 0], on_line[:, 1])
    worst = int(np.argmax(np.abs(agl - agl_m)))
    assert abs(agl[worst] - agl_m) <= band_m, (
        f"line wp {wp_on}->{wp_off}: {agl[worst]:.1f} m above our DEM at "
        f"{on_line[worst, 0]:.6f}, {on_line[worst, 1]:.6f} (allowed {agl_m:g} +- {band_m:g})")
    return on_line


def report(result: PlanResult, survey: SurveyPlan, recorder: SurveyRecorder,
            photos: list[Feedback], lines: list[tuple[int, int]], track: FlownTrack) -> None:
    """What the firmware did against the model, printed (``pytest -s``) for the record."""
    on_line = photo_lines(photos, survey)
    dem = result.terrain
    assert dem is not None
    print(f"\nplanned {survey.photo_count} photos on {len(survey.lines)} lines, trigger "
          f"{survey.trigger_m:.2f} m; CAMERA_FEEDBACK {len(photos)} distinct img_idx "
          f"{photos[0].img_idx if photos else '-'}..{photos[-1].img_idx if photos else '-'}, "
          f"{int(np.count_nonzero(on_line < 0))} off every line")
    for k, (path, (wp_on, wp_off)) in enumerate(zip(line_paths(survey), lines, strict=True)):
        mine = [p for p, n in zip(photos, on_line, strict=True) if n == k]
        planned = survey.lines[k].photos
        flown = track.between(wp_on, wp_off)
        pts = flown.as_array()
        text = f"line {k} (wp {wp_on}->{wp_off}): photos {len(mine)}/{planned}"
        if mine:
            xy = survey.origin.xy(np.array([[p.lat_deg, p.lon_deg] for p in mine]))
            along, off = along_across(xy, path)
            gaps = np.diff(along)
            text += (f", first {along[0]:+.1f} m, last {along[-1] - path_length(path):+.1f} m"
                     f" from the planned ends, spacing {gaps.mean():.2f} m "
                     f"({gaps.min():.2f}..{gaps.max():.2f})" if len(gaps) else "")
            shot = np.array([[p.lat_deg, p.lon_deg, p.alt_msl_m] for p in mine])
            photo_agl = shot[:, 2] - dem.height(shot[:, 0], shot[:, 1])
            text += (f", photo off-line max {off.max():.1f} m, photo AGL "
                     f"{photo_agl.min():.1f}..{photo_agl.max():.1f} m")
        if len(pts):
            agl = pts[:, 2] - dem.height(pts[:, 0], pts[:, 1])
            _, cross = along_across(survey.origin.xy(pts[:, :2]), path)
            over = pts[:, 2] - commanded_alt(survey, k, pts)
            text += (f"; track {len(pts)} pts AGL {agl.min():.1f}..{agl.max():.1f} m, "
                     f"flown - commanded {over.min():+.1f}..{over.max():+.1f} m, "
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


