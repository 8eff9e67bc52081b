"""Plan a survey over our DEM: lines at the camera's spacing, held at a height above the
ground on every leg (``follow``), the photos they take, and the proof that those photos
cover the area (``coverage``).

If the photos leave part of the area uncovered (an overlap so small that the images taken
lower, within the tolerance, no longer meet), the lines and photos are spaced for the
lowest height the band allows and planned again; what is reported is what was proven.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymap3d
import shapely
from numpy.typing import NDArray

from gcs_planner.errors import InputError
from gcs_planner.survey.corridor import corridor_area, corridor_lines
from gcs_planner.survey.coverage import Coverage, Photos, coverage
from gcs_planner.survey.follow import CannotFollow, FollowedPath, follow_terrain
from gcs_planner.survey.lines import TAIL, Line, best_angle, survey_lines
from gcs_planner.survey.plane_pattern import PlanePattern, plane_order
from gcs_planner.survey.spec import SurveySpec
from gcs_planner.terrain.dem import Terrain

__all__ = ["SurveyPlan", "plan_survey", "Origin"]

FloatArray = NDArray[np.float64]
_UNCOVERED_M2 = 0.01  # shapely's rounding on a km2 area; more is a real hole
TRIGGER_CHECK_HZ = 50.0
"""AP_Camera checks the distance from the last photo 50 times a second, so each photo fires
up to ``speed / 50`` m late (measured on ArduCopter SITL: 12.52-12.72 m for 12.5 m at
10 m/s). The photos are proven where they fall when every one fires that late (the widest
gaps), and the camera stays on long enough for the last of them."""


@dataclass(frozen=True, slots=True)
class Origin:
    """The survey's tangent plane (ENU at a vertex of its area, h = 0)."""

    lat: float
    lon: float

    def xy(self, latlon: FloatArray) -> FloatArray:
        e, n, _ = pymap3d.geodetic2enu(latlon[:, 0], latlon[:, 1], 0.0, self.lat, self.lon, 0.0)
        return np.column_stack([e, n]).astype(np.float64)

    def latlon(self, xy: FloatArray) -> FloatArray:
        lat, lon, _ = pymap3d.enu2geodetic(xy[:, 0], xy[:, 1], 0.0, self.lat, self.lon, 0.0)
        return np.column_stack([lat, lon]).astype(np.float64)


@dataclass(frozen=True, slots=True)
class SurveyPlan:
    """A proven survey: the lines flown (ENU), the held path (``path.points``: lat, lon,
    alt AMSL as stored), for each line the indices of its camera-on and camera-off
    waypoints in that path, every photo, and the coverage proof."""

    spec: SurveySpec
    origin: Origin
    area: shapely.Polygon
    agl_m: float
    spacing_m: float
    trigger_m: float
    angle_deg: float | None  # None: a corridor (its lines follow the polyline)
    lines: tuple[Line, ...]
    path: FollowedPath
    camera_on: NDArray[np.intp]
    camera_off: NDArray[np.intp]
    photos: Photos
    coverage: Coverage
    cross_track_m: float = 0.0
    """How far off its place each photo may be taken, as the coverage is proven (a plane's
    cross-track error; 0 for a copter)."""
    flown_agl_m: tuple[float, float] | None = None
    """A plane's least and most height above our DEM on the lines as modelled
    (``vehicles.plane_altitude``); None for a copter, which flies the held path."""

    @property
    def photo_count(self) -> int:
        return int(self.photos.xy.shape[0])


def _course(lines: list[Line], trigger_m: float, late_m: float, turnaround_m: float,
            runup_m: float = 0.0) -> tuple[FloatArray, list[int], list[int]]:
    """ENU vertices flown in order, and where each line's camera goes on (its first photo)
    and off: ``TAIL`` of a trigger distance past its last photo, plus as far as the photos
    can drift when each fires ``late_m`` late; the turn ``turnaround_m`` beyond that. With
    ``runup_m``, the first line is entered from that much further back along it."""
    pts: list[tuple[float, float]] = []
    if runup_m > 0:
        a, b = np.asarray(lines[0].in_at), np.asarray(lines[0].start)
        back = a - runup_m * (b - a) / max(float(np.hypot(*(b - a))), 1e-9)
        pts.append((float(back[0]), float(back[1])))
    on, off = [], []
    for line in lines:
        pts.append(line.in_at)
        on.append(len(pts))
        pts.extend(line.path)
        last, toward = np.asarray(line.end), np.asarray(line.out_at)
        u = (toward - last) / np.hypot(*(toward - last))
        tail = last + (TAIL * trigger_m + (line.photos - 1) * late_m) * u
        out = tail + turnaround_m * u
        pts.append((float(tail[0]), float(tail[1])))
        off.append(len(pts) - 1)
        pts.append((float(out[0]), float(out[1])))
    return np.array(pts, dtype=np.float64), on, off


def _photos(lines: list[Line], trigger_m: float, path: FollowedPath, origin: Origin,
            terrain: Terrain, on: NDArray[np.intp], off: NDArray[np.intp]) -> Photos:
    xy_all, agl_all, line_of, dirs = [], [], [], []
    flown_xy = origin.xy(path.points[:, :2])
    for k, line in enumerate(lines):
        seg = flown_xy[on[k]:off[k] + 1]
        alt = path.points[on[k]:off[k] + 1, 2]
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(seg, axis=0).T))])
        d = np.minimum(np.arange(line.photos) * trigger_m, along[-1])  # late: drifted
        xy = np.column_stack([np.interp(d, along, seg[:, 0]), np.interp(d, along, seg[:, 1])])
        ground = terrain.height(*origin.latlon(xy).T)
        xy_all.append(xy)
        agl_all.append(np.interp(d, along, alt) - ground)
        line_of.append(np.full(line.photos, k, dtype=np.intp))
        leg = np.clip(np.searchsorted(along, d, side="right") - 1, 0, len(seg) - 2)
        u = seg[leg + 1] - seg[leg]
        dirs.append(u / np.hypot(u[:, 0], u[:, 1])[:, None])
    return Photos(np.concatenate(xy_all), np.concatenate(agl_all), np.concatenate(line_of),
                  np.concatenate(dirs).astype(np.float64))


def _area(spec: SurveySpec, origin: Origin) -> tuple[shapely.Polygon, shapely.LineString | None]:
    if spec.polygon:
        area = shapely.Polygon(origin.xy(np.array(spec.polygon)))
        if not area.is_valid or area.area <= 0:
            where = ""
            if not area.is_valid:  # shapely names the place in our metres: say it in degrees
                spot = _crossing(area)
                lat, lon = origin.latlon(spot[:1])[0] if len(spot) else (math.nan, math.nan)
                where = f" near {lat:.6f}, {lon:.6f}" if math.isfinite(lat) else ""
            raise InputError(f"the polygon crosses itself{where} (or has no area)",
                             field="survey.polygon")
        return area, None
    centre = shapely.LineString(origin.xy(np.array(spec.corridor)))
    if not centre.is_simple or centre.length <= 0:
        raise InputError("the corridor's polyline crosses itself (or has no length)",
                         field="survey.corridor")
    assert spec.width_m is not None
    return corridor_area(centre, spec.width_m), centre


def _crossing(area: shapely.Polygon) -> FloatArray:
    """Where ``area``'s ring meets itself (shapely's reason names it), ENU metres."""
    reason = shapely.is_valid_reason(area)
    inside = reason[reason.find("[") + 1:reason.find("]")].split()
    try:
        return np.array([[float(inside[0]), float(inside[1])]])
    except (IndexError, ValueError):
        return np.empty((0, 2))


def _lines(spec: SurveySpec, area: shapely.Polygon, centre: shapely.LineString | None,
           spacing: float, trigger: float, turnaround_m: float
           ) -> tuple[list[Line], float | None]:
    if centre is not None:
        assert spec.width_m is not None
        return corridor_lines(centre, spec.width_m, spacing, trigger, turnaround_m), None
    angle = best_angle(area, spacing) if spec.angle_deg is None else spec.angle_deg
    # an end photo covers half an image's length beyond it (at the lowest height flown);
    # half of that is used, half left as margin for the trigger's latency and position error
    lowest = spec.height_m() - spec.agl_tolerance_m
    reach = spec.camera.footprint_m(lowest)[1] / 4.0
    return survey_lines(area, angle, spacing, trigger, turnaround_m, reach), angle


def entry_orders(lines: list[Line]) -> list[list[Line]]:
    """The four ways to fly the same lines: from either end line, each way along it."""
    back = lines[::-1]
    return [lines, [ln.reversed() for ln in lines], back, [ln.reversed() for ln in back]]


def plan_survey(spec: SurveySpec, terrain: Terrain, *, clearance_m: float = 0.0,
                start: tuple[float, float] | None = None,
                finish: tuple[float, float] | None = None,
                speed_m_s: float = 10.0, pattern: PlanePattern | None = None
                ) -> SurveyPlan:
    """The survey held ``spec.height_m()`` +- ``agl_tolerance_m`` above ``terrain``,
    entered at the corner that makes start -> survey -> finish shortest (lat, lon; None:
    the survey's own length), flown at ``speed_m_s`` over the ground (how late a photo may
    fire); a plane's ``pattern`` orders the lines for its turns and lengthens their
    lead-ins (``survey.plane_pattern``)."""
    agl = spec.height_m()
    tol = spec.agl_tolerance_m
    if agl - tol < clearance_m:
        raise InputError(f"the survey may fly as low as {agl - tol:g} m above the ground "
                         f"({agl:g} - {tol:g}), below the clearance of {clearance_m:g} m",
                         field="survey.agl_m" if spec.agl_m is not None else "survey.gsd_cm")
    first = spec.polygon[0] if spec.polygon else spec.corridor[0]
    origin = Origin(*first)
    area, centre = _area(spec, origin)
    band = tol if pattern is None else tol - pattern.alt_error_m
    if band <= 0:
        assert pattern is not None
        raise InputError(f"a plane holds its height above the ground to within "
                         f"{pattern.alt_error_m:g} m: agl_tolerance_m must be larger",
                         field="survey.agl_tolerance_m")
    scale = 1.0
    turnaround = spec.turnaround_m if pattern is None else max(spec.turnaround_m,
                                                               pattern.lead_m)
    for _ in range(2):
        spacing = spec.overlaps.spacing_m(spec.camera, agl) * scale
        trigger = spec.overlaps.trigger_m(spec.camera, agl) * scale
        if spacing <= 0 or trigger <= 0:
            raise InputError("overlaps of 100 % leave no distance between photos",
                             field="survey.side_overlap_pct")
        lines, angle = _lines(spec, area, centre, spacing, trigger, turnaround)
        if pattern is not None:
            lines = plane_order(lines, pattern.gap_m)
        lines = _best_order(lines, origin, start, finish)
        late = speed_m_s / TRIGGER_CHECK_HZ
        course, on, off = _course(lines, trigger, late, turnaround,
                                  0.0 if pattern is None else pattern.runup_m)
        try:
            path = follow_terrain(origin.latlon(course), terrain, agl, band)
        except CannotFollow as err:
            raise InputError(str(err), field="survey.agl_tolerance_m") from None
        on_i = np.array([int(np.flatnonzero(path.source == i)[0]) for i in on], dtype=np.intp)
        off_i = np.array([int(np.flatnonzero(path.source == i)[0]) for i in off], dtype=np.intp)
        photos = _photos(lines, trigger + late, path, origin, terrain, on_i, off_i)
        covered = coverage(area, photos, spec.camera) if pattern is None else coverage(
            area, photos, spec.camera, pattern.cross_track_m, agl - tol)
        if covered.uncovered_m2 <= _UNCOVERED_M2:
            break
        scale = (agl - tol) / agl  # space for the lowest images the band allows
    return SurveyPlan(spec, origin, area, agl, spacing, trigger, angle, tuple(lines), path,
                      on_i, off_i, photos, covered,
                      cross_track_m=0.0 if pattern is None else pattern.cross_track_m)


def _best_order(lines: list[Line], origin: Origin, start: tuple[float, float] | None,
                finish: tuple[float, float] | None) -> list[Line]:
    if start is None and finish is None:
        return lines
    ends = [p for p in (start, finish) if p is not None]
    xy = origin.xy(np.array(ends, dtype=np.float64))
    s = xy[0] if start is not None else None
    f = xy[-1] if finish is not None else None

    def cost(order: list[Line]) -> float:
        total = 0.0
        if s is not None:
            total += math.dist(s, order[0].in_at)
        if f is not None:
            total += math.dist(order[-1].out_at, f)
        return total

    return min(entry_orders(lines), key=cost)
