"""The photos a survey takes and the ground they cover, proven with shapely.

Each photo is taken where ArduPilot's distance trigger fires: at the line's camera-on point
and every ``trigger_m`` after it. Its footprint is the image's rectangle on the ground at the
photo's own height above our DEM (the flown altitude there minus the bilinear ground under
it), turned along the line. The union of all footprints must cover the polygon: the
uncovered area (0 m2 when proven) and the least front and side overlap actually achieved are
reported, with the ground sample distance each photo gets.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from gcs_planner.survey.camera import Camera

__all__ = ["Photos", "Coverage", "footprints", "coverage"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Photos:
    """Every photo: ENU position (P, 2) metres, height above the DEM (P,), the index of its
    line (P,), and the unit direction (P, 2) of the leg it is taken on (a corridor's line
    turns at its bends, and the camera with it)."""

    xy: FloatArray
    agl_m: FloatArray
    line: NDArray[np.intp]
    direction: FloatArray


@dataclass(frozen=True, slots=True)
class Coverage:
    """What the photos cover: area of the polygon left uncovered (m2), least overlaps
    achieved (percent, NaN with fewer than two photos on a line / fewer than two lines), GSD
    of the photos (cm/px)."""

    polygon_m2: float
    uncovered_m2: float
    least_front_overlap_pct: float
    least_side_overlap_pct: float
    gsd_min_cm: float
    gsd_median_cm: float
    gsd_max_cm: float


def footprints(photos: Photos, camera: Camera, margin_m: float = 0.0) -> list[shapely.Polygon]:
    """Each photo's image rectangle on the ground (ENU metres), ``margin_m`` less on every
    side: what it covers wherever within ``margin_m`` of its planned place it is taken."""
    out = []
    for (x, y), agl, (ux, uy) in zip(photos.xy, photos.agl_m, photos.direction, strict=True):
        across, along = (max(d - 2.0 * margin_m, 0.0) for d in camera.footprint_m(float(agl)))
        vx, vy = uy, -ux  # to the right of the track
        corners = [(x + sa * along / 2 * ux + sc * across / 2 * vx,
                    y + sa * along / 2 * uy + sc * across / 2 * vy)
                   for sa, sc in ((1, 1), (1, -1), (-1, -1), (-1, 1))]
        out.append(shapely.Polygon(corners))
    return out


def _least_front(photos: Photos, camera: Camera) -> float:
    best = np.inf
    for k in np.unique(photos.line):
        idx = np.flatnonzero(photos.line == k)
        if idx.size < 2:
            continue
        along = np.array([camera.footprint_m(float(a))[1] for a in photos.agl_m[idx]])
        gap = np.hypot(*np.diff(photos.xy[idx], axis=0).T)
        pair = np.minimum(along[1:], along[:-1])
        best = min(best, float(np.min(((along[1:] + along[:-1]) / 2 - gap) / pair)))
    return float("nan") if best == np.inf else 100.0 * best


def _least_side(photos: Photos, camera: Camera) -> float:
    lines = np.unique(photos.line)
    if lines.size < 2:
        return float("nan")
    widths, centres = [], []
    for k in lines:
        idx = photos.line == k
        widths.append(min(camera.footprint_m(float(a))[0] for a in photos.agl_m[idx]))
        centres.append(photos.xy[idx].mean(axis=0))
    u = photos.direction[0]
    normal = np.array([u[1], -u[0]])
    across = np.array([float(np.dot(c, normal)) for c in centres])
    order = np.argsort(across)  # side by side, whatever order they are flown in
    best = np.inf
    for i, j in zip(order[:-1], order[1:], strict=True):
        pair = min(widths[i], widths[j])
        best = min(best, ((widths[i] + widths[j]) / 2 - (across[j] - across[i])) / pair)
    return 100.0 * float(best)


def coverage(polygon: shapely.Polygon, photos: Photos, camera: Camera,
             margin_m: float = 0.0, lowest_m: float | None = None) -> Coverage:
    """The proof that ``photos`` cover ``polygon`` (ENU metres), each taken anywhere within
    ``margin_m`` of its place (a plane's cross-track error) and, with ``lowest_m``, as low
    as that above the DEM (a plane flies its height less exactly than it is held), and
    what they achieve at their planned heights."""
    low = photos if lowest_m is None else dataclasses.replace(
        photos, agl_m=np.minimum(photos.agl_m, lowest_m))
    union = shapely.union_all(footprints(low, camera, margin_m))
    gsd = np.array([camera.gsd_cm(float(a)) for a in photos.agl_m])
    left = polygon.difference(union).area
    return Coverage(
        polygon_m2=float(polygon.area), uncovered_m2=float(left),
        least_front_overlap_pct=_least_front(photos, camera),
        least_side_overlap_pct=_least_side(photos, camera),
        gsd_min_cm=float(gsd.min()), gsd_median_cm=float(np.median(gsd)),
        gsd_max_cm=float(gsd.max()))
