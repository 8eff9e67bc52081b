"""The plane ``airspace.distance`` measures in: one local ENU tangent plane per airspace, legs
and polygon edges cut into chords of it, zones as shapes in it, and the distances and
squared-distance quadratics of chords to those shapes.

The frame: WGS84, ``pymap3d.geodetic2enu`` at h = 0, at the mean of the zones' centres and
vertices. Against ``pymap3d.vincenty.vdist`` its distances are off by under 1 cm (measured
4.1 mm for points 10 km from the origin, the tangent plane's D^3 / 6R^2;
tests/unit/airspace/test_distance.py). A leg runs linearly in (lat, lon, alt) with its fraction
t (as ``terrain.clearance`` treats legs), which in the plane bows off the chord (~2 m for a
10 km leg at 45 deg): legs and polygon edges are cut into chords each within
``BOW_TOLERANCE_M`` of their lat/lon-linear path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymap3d
import shapely
from numpy.typing import ArrayLike, NDArray

from gcs_planner.airspace.model import Circle, Zone

__all__ = ["BOW_TOLERANCE_M", "Chords", "Frame", "Shape", "zone_shape", "point_segment",
           "roots", "FloatArray", "IntArray"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

BOW_TOLERANCE_M = 0.001
"""Largest distance of a chord of the plane from the lat/lon-linear path it stands for."""
_MAX_CHORDS = 4096


@dataclass(frozen=True, slots=True)
class Chords:
    """Lat/lon-linear segments cut into plane chords: vertices ``xy`` (V, 2) with their
    segment fraction ``t`` and segment ``seg``; chord k joins vertices ``v0[k]`` and
    ``v0[k] + 1``."""

    xy: FloatArray
    t: FloatArray
    seg: IntArray
    v0: IntArray

    @property
    def p0(self) -> FloatArray:
        return self.xy[self.v0]

    @property
    def d(self) -> FloatArray:
        return self.xy[self.v0 + 1] - self.xy[self.v0]

    def t_at(self, chord: IntArray | FloatArray, u: FloatArray) -> FloatArray:
        """The segment fraction of the point ``u`` along ``chord``."""
        k = self.v0[np.asarray(chord, dtype=np.intp)]
        return np.asarray(self.t[k] + u * (self.t[k + 1] - self.t[k]), dtype=np.float64)


class Frame:
    """The airspace's ENU tangent plane at (lat0, lon0), h = 0."""

    def __init__(self, lat0: float, lon0: float) -> None:
        self.lat0, self.lon0 = lat0, lon0

    def xy(self, lat: ArrayLike, lon: ArrayLike) -> FloatArray:
        e, n, _ = pymap3d.geodetic2enu(lat, lon, 0.0, self.lat0, self.lon0, 0.0)
        return np.stack([np.asarray(e, np.float64), np.asarray(n, np.float64)], axis=-1)

    def chords(self, a: FloatArray, b: FloatArray) -> Chords:
        """Segments ``a[i] -> b[i]`` ((S, 2) lat, lon) cut into chords within tolerance."""
        mid = self.xy((a[:, 0] + b[:, 0]) / 2, (a[:, 1] + b[:, 1]) / 2)
        pa, pb = self.xy(a[:, 0], a[:, 1]), self.xy(b[:, 0], b[:, 1])
        bow = np.hypot(*(mid - (pa + pb) / 2).T)
        n = np.clip(np.ceil(np.sqrt(bow / BOW_TOLERANCE_M)), 1, _MAX_CHORDS).astype(np.intp)
        seg = np.repeat(np.arange(len(a), dtype=np.intp), n + 1)
        first = np.concatenate(([0], np.cumsum(n + 1)[:-1]))
        t = (np.arange(len(seg)) - first[seg]) / n[seg]
        lat = a[seg, 0] + t * (b[seg, 0] - a[seg, 0])
        lon = a[seg, 1] + t * (b[seg, 1] - a[seg, 1])
        v0 = np.flatnonzero(seg[:-1] == seg[1:]).astype(np.intp)
        return Chords(self.xy(lat, lon), t, seg, v0)


def point_segment(q: FloatArray, p0: FloatArray, d: FloatArray
                  ) -> tuple[FloatArray, FloatArray]:
    """Fraction along, and distance to, the nearest point of segments ``p0 + u d`` from
    points ``q`` (broadcast, last axis xy)."""
    dd = np.sum(d * d, axis=-1)
    u = np.sum((q - p0) * d, axis=-1) / np.where(dd > 0, dd, 1.0)
    u = np.clip(np.where(dd > 0, u, 0.0), 0.0, 1.0)
    r = p0 + u[..., None] * d - q
    return u, np.hypot(r[..., 0], r[..., 1])


def roots(q: FloatArray, level: float) -> FloatArray:
    """(..., 2) the roots of ``q[..., 0] u^2 + q[..., 1] u + q[..., 2] = level`` (NaN: none)."""
    a, b, c = q[..., 0], q[..., 1], q[..., 2] - level
    scale = np.maximum(np.maximum(np.abs(a), np.abs(b)), np.abs(c))
    flat = np.abs(a) <= 1e-12 * scale
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = b * b - 4 * a * c
        s = np.sqrt(np.where(disc >= 0, disc, np.nan))
        lin = np.where(np.abs(b) > 1e-12 * scale, -c / b, np.nan)
        r1 = np.where(flat, lin, (-b - s) / (2 * a))
        r2 = np.where(flat, lin, (-b + s) / (2 * a))
    return np.stack([r1, r2], axis=-1)


def _squares(p0: FloatArray, d: FloatArray, e0: FloatArray, ed: FloatArray) -> FloatArray:
    """(P, 2N, 3) the squared distances from chord points ``p0 + u d`` (P chords) to each edge
    line and each vertex of a ring (edges ``e0 + s ed``), as quadratics in u."""
    length = np.hypot(ed[:, 0], ed[:, 1])
    normal = np.stack([-ed[:, 1], ed[:, 0]], axis=-1) / length[:, None]
    al = np.sum((p0[:, None] - e0[None]) * normal[None], axis=-1)
    be = d @ normal.T
    line = np.stack([be * be, 2 * al * be, al * al], axis=-1)
    w = p0[:, None] - e0[None]
    dd = np.broadcast_to(np.sum(d * d, -1)[:, None], w.shape[:2])
    vertex = np.stack([dd, 2 * np.sum(w * d[:, None], -1), np.sum(w * w, -1)], axis=-1)
    return np.concatenate([line, vertex], axis=1)


@dataclass(frozen=True, slots=True)
class Shape:
    """A zone in the plane: a circle (centre, radius) or a ring of edges and its polygon."""

    centre: FloatArray | None
    radius: float
    e0: FloatArray
    ed: FloatArray
    polygon: shapely.Polygon | None

    def closed_distance(self, q: FloatArray) -> FloatArray:
        """Distance of points (K, 2) to the closed zone (0 inside)."""
        if self.centre is not None:
            return np.maximum(np.hypot(*(q - self.centre).T) - self.radius, 0.0)
        assert self.polygon is not None
        return np.where(shapely.contains_xy(self.polygon, q[:, 0], q[:, 1]), 0.0,
                        self._edge_distance(q))

    def _edge_distance(self, q: FloatArray) -> FloatArray:
        """Distance of points (K, 2) to the ring's edges (in blocks of bounded memory)."""
        step = max(1, 2 ** 20 // max(len(self.e0), 1))
        return np.concatenate([np.min(point_segment(q[k:k + step, None], self.e0[None],
                                                     self.ed[None])[1], axis=1)
                               for k in range(0, len(q), step)] or [np.zeros(0)])

    def squares(self, p0: FloatArray, d: FloatArray) -> FloatArray:
        if self.centre is not None:
            w = p0 - self.centre
            return np.stack([np.sum(d * d, -1), 2 * np.sum(w * d, -1), np.sum(w * w, -1)],
                            axis=-1)[:, None]
        return _squares(p0, d, self.e0, self.ed)


def zone_shape(zone: Zone, frame: Frame) -> Shape:
    """``zone`` in ``frame``; ValueError for a circle without a radius or a polygon that is not
    simple."""
    if isinstance(zone.shape, Circle):
        if not zone.shape.radius_m > 0:
            raise ValueError(f"zone {zone.name!r}: radius_m must be > 0")
        centre = frame.xy(zone.shape.lat, zone.shape.lon)
        empty = np.zeros((0, 2))
        return Shape(centre, float(zone.shape.radius_m), empty, empty, None)
    v = np.asarray(zone.shape.vertices, dtype=np.float64)
    ring = frame.chords(v, np.roll(v, -1, axis=0))
    keep = np.ones(len(ring.seg), dtype=bool)
    keep[np.flatnonzero(np.diff(ring.seg))] = False   # each edge's last = next edge's first
    keep[-1] = False
    xy = ring.xy[keep]
    polygon = shapely.Polygon(xy)
    if len(v) < 3 or not polygon.is_valid or not polygon.area > 0:
        raise ValueError(f"zone {zone.name!r}: the polygon must be simple with >= 3 vertices")
    return Shape(None, 0.0, xy, np.roll(xy, -1, axis=0) - xy, polygon)
