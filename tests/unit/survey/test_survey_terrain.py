"""Surveys over real, steep DEMs, each claim checked by an independent method written here:
the height band by brute-force bilinear sampling of every leg every 0.5 m (our own bilinear
on the tile's posts), the coverage by testing a 10 m grid of points of the polygon against
every photo's rectangle (vector geometry, not shapely), spacing and photo count against
QGroundControl's own counting for the same lines."""

from __future__ import annotations

import math

import numpy as np
import pymap3d
import pytest

from gcs_planner.survey.plan import SurveyPlan, plan_survey
from gcs_planner.survey.spec import parse_survey
from gcs_planner.terrain.dem import Dem
from gcs_planner.terrain.io import load_dem
from tests.shared_data import terrain_sample

CAMERA = {"sensor_w_mm": 13.2, "sensor_h_mm": 8.8, "focal_mm": 8.8, "image_w_px": 5472,
          "image_h_px": 3648}
# (tile, polygon): Mount Washington's summit cone and ravines; the Alps above Nice; a
# concave L on the Presidentials' north slope
CASES = [
    ("N44W072.hgt", [[44.266, -71.312], [44.266, -71.298], [44.275, -71.296],
                     [44.276, -71.310]]),
    ("N43E006.hgt", [[43.80, 6.60], [43.80, 6.612], [43.808, 6.614], [43.809, 6.602]]),
    ("N44W072.hgt", [[44.30, -71.30], [44.30, -71.285], [44.304, -71.285], [44.304, -71.294],
                     [44.310, -71.294], [44.310, -71.30]]),
]


def bilinear(dem: Dem, lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
    r = (dem.lat0 - lat) / dem.dlat
    c = (lon - dem.lon0) / dem.dlon
    r0, c0 = np.floor(r).astype(int), np.floor(c).astype(int)
    fr, fc = r - r0, c - c0
    h = dem.heights
    return ((1 - fr) * (1 - fc) * h[r0, c0] + (1 - fr) * fc * h[r0, c0 + 1]
            + fr * (1 - fc) * h[r0 + 1, c0] + fr * fc * h[r0 + 1, c0 + 1])


def sampled_agl(plan: SurveyPlan, dem: Dem) -> np.ndarray:
    p = plan.path.points
    out = []
    for a, b in zip(p[:-1], p[1:], strict=True):
        e, n, _ = pymap3d.geodetic2enu(b[0], b[1], 0, a[0], a[1], 0)
        t = np.linspace(0.0, 1.0, max(2, int(math.hypot(e, n) / 0.5) + 1))
        lat, lon, alt = (a[i] + t * (b[i] - a[i]) for i in range(3))
        out.append(alt - bilinear(dem, lat, lon))
    return np.concatenate(out)


def covered(plan: SurveyPlan, spec_camera: dict[str, float]) -> tuple[int, int]:
    """(grid points of the polygon, those inside no photo) on a 10 m grid."""
    poly = np.asarray(plan.area.exterior.coords)[:-1]
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    gx, gy = np.meshgrid(np.arange(lo[0], hi[0], 10.0), np.arange(lo[1], hi[1], 10.0))
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    inside = np.zeros(len(pts), bool)  # even-odd ray casting
    for (x1, y1), (x2, y2) in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        crosses = (y1 > pts[:, 1]) != (y2 > pts[:, 1])
        x_at = x1 + (pts[:, 1] - y1) * (x2 - x1) / np.where(y2 == y1, 1.0, y2 - y1)
        inside ^= crosses & (pts[:, 0] < x_at)
    pts = pts[inside]
    hit = np.zeros(len(pts), bool)
    ph = plan.photos
    for (x, y), agl, u in zip(ph.xy, ph.agl_m, ph.direction, strict=True):
        across = spec_camera["sensor_w_mm"] * agl / spec_camera["focal_mm"]
        along = across * spec_camera["image_h_px"] / spec_camera["image_w_px"]
        d = pts - (x, y)
        hit |= (np.abs(d @ u) <= along / 2) & (np.abs(d @ np.array([u[1], -u[0]])) <= across / 2)
    return len(pts), int(np.count_nonzero(~hit))


@pytest.mark.parametrize(("tile", "polygon"), CASES)
def test_survey_over_steep_ground_is_held_and_covers(tile: str, polygon: list[list[float]]
                                                     ) -> None:
    dem = load_dem(terrain_sample(tile))
    assert isinstance(dem, Dem)
    spec = parse_survey({"polygon": polygon, "agl_m": 80, "camera": CAMERA,
                         "agl_tolerance_m": 5})
    plan = plan_survey(spec, dem, clearance_m=30)
    # the exact proof says every leg is in the band ...
    assert plan.path.clearance.min_clearance_m.min() >= 75.0
    assert plan.path.clearance.max_agl_m.max() <= 85.0
    # ... and brute force agrees (0.5 m steps can only find less extreme values)
    agl = sampled_agl(plan, dem)
    assert agl.min() >= 75.0 - 1e-6 and agl.max() <= 85.0 + 1e-6
    assert agl.min() <= plan.path.clearance.min_clearance_m.min() + 0.5
    # steep ground needs waypoints between the line ends
    assert len(plan.path.points) > 4 * len(plan.lines)
    # coverage: shapely's union and the independent grid test agree there is no hole
    assert plan.coverage.uncovered_m2 == pytest.approx(0.0, abs=0.01)
    total, missed = covered(plan, CAMERA)
    assert total > 1000 and missed == 0
    assert plan.coverage.least_side_overlap_pct > 55.0
    assert plan.coverage.least_front_overlap_pct > 70.0


def qgc_counts(plan: SurveyPlan) -> tuple[int, int]:
    """QGC's transect count and camera shots for the same polygon, spacing and angle: its
    transects (SurveyComplexItem::_rebuildTransectsPhase1) are the lines through the
    rotated polygon every ``spacing`` from the bounding box's centre minus half its size
    (plus 2000 m), each shooting ceil(length / trigger) photos."""
    from gcs_planner.survey.lines import rotate
    assert plan.angle_deg is not None
    poly = rotate(np.asarray(plan.area.exterior.coords), plan.angle_deg)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    centre = (lo + hi) / 2
    half = (max(hi - lo) + 2000.0) / 2
    x = centre[0] - half
    transects = shots = 0
    edges = list(zip(poly[:-1], poly[1:], strict=True))
    while x < centre[0] + half:
        ys = [y1 + (x - x1) * (y2 - y1) / (x2 - x1) for (x1, y1), (x2, y2) in edges
              if (x1 - x) * (x2 - x) < 0]
        if len(ys) >= 2:
            transects += 1
            shots += math.ceil((max(ys) - min(ys)) / plan.trigger_m)
        x += plan.spacing_m
    return transects, shots


@pytest.mark.parametrize(("tile", "polygon"), CASES)
def test_spacing_and_photo_count_within_5_percent_of_qgc(tile: str, polygon: list[list[float]]
                                                         ) -> None:
    dem = load_dem(terrain_sample(tile))
    assert isinstance(dem, Dem)
    plan = plan_survey(parse_survey({"polygon": polygon, "agl_m": 80, "camera": CAMERA}), dem)
    assert plan.spacing_m == pytest.approx(13.2 * 80 / 8.8 * 0.35)
    transects, shots = qgc_counts(plan)
    assert abs(len(plan.lines) - transects) <= max(1, 0.05 * transects)
    assert plan.photo_count == pytest.approx(shots, rel=0.05)


def test_corridor_with_a_bend_is_held_and_covered() -> None:
    dem = load_dem(terrain_sample("N43E006.hgt"))
    assert isinstance(dem, Dem)
    road = [[43.80, 6.60], [43.806, 6.606], [43.806, 6.616]]
    spec = parse_survey({"corridor": road, "width_m": 150, "agl_m": 70, "camera": CAMERA,
                         "agl_tolerance_m": 4})
    plan = plan_survey(spec, dem, clearance_m=30)
    assert plan.angle_deg is None
    assert len(plan.lines) == math.ceil(150 / plan.spacing_m)
    assert plan.path.clearance.min_clearance_m.min() >= 66.0
    assert plan.path.clearance.max_agl_m.max() <= 74.0
    agl = sampled_agl(plan, dem)
    assert agl.min() >= 66.0 - 1e-6 and agl.max() <= 74.0 + 1e-6
    # the corridor is 150 m wide about the road: about its length times its width
    length = sum(math.dist(pymap3d.geodetic2enu(*a, 0, *b, 0)[:2], (0, 0))
                 for a, b in zip(road[:-1], road[1:], strict=True))
    assert plan.area.area == pytest.approx(length * 150, rel=0.05)
    total, missed = covered(plan, CAMERA)
    assert total > 500 and missed == 0
    assert plan.coverage.uncovered_m2 == pytest.approx(0.0, abs=0.01)
    # the camera turns with the line at the bend: north-east, then east
    bearings = np.degrees(np.arctan2(plan.photos.direction[:, 0], plan.photos.direction[:, 1]))
    first = plan.photos.line == 0
    assert {round(b) for b in bearings[first]} >= {round(bearings[first][0]), 90}
