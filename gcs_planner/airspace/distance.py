"""The exact horizontal and vertical verdict of straight legs against airspace zones.

Why exact, not sampled: a leg is a straight segment of the local frame (``airspace.geometry``),
so its distance to a circle is a point-to-segment distance and to a polygon a
segment-to-segment one; how deep a leg reaches into a polygon (or out of a keep-in one) is
the largest value along it of the distance to the edge, the lower envelope of convex
distances to each edge line and vertex, so it peaks at a piece end or where two of those
squared distances (quadratics in the leg fraction) are equal: every such root is tried. The
part of a leg within the margin is cut where a squared distance equals ``margin_m`` squared,
and its altitude is linear in the leg fraction, so a pass over a ceiling or under a floor is
checked at that part's ends.

The plane the legs are measured in (one local ENU tangent plane per airspace, chords within
``geometry.BOW_TOLERANCE_M``) is ``airspace.geometry``'s.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from gcs_planner.airspace.geometry import (
    Chords,
    FloatArray,
    Frame,
    IntArray,
    Shape,
    point_segment,
    roots,
    zone_shape,
)
from gcs_planner.airspace.model import Airspace, AltRef, Circle, Keep, Zone

__all__ = ["ZoneDistance", "leg_zone_distances", "airspace_fault"]


@dataclass(frozen=True, slots=True)
class ZoneDistance:
    """One leg against one zone.

    ``horizontal_m``: keep-out, the least horizontal distance from the leg to the zone, or
    when its track enters the zone minus the deepest it reaches inside (0 when it only touches
    the edge); keep-in, the least distance from the leg to the edge with the leg inside, minus
    the farthest it reaches outside otherwise. ``lat``/``lon``: that place on the leg.
    ``vertical_clear``: the leg comes within ``margin_m`` of a keep-out zone with a floor or
    ceiling and is above the ceiling or below the floor wherever it is that close (False for
    keep-in zones and for legs that never come that close). ``ok``: ``horizontal_m >=
    margin_m`` or ``vertical_clear``. ``keep`` and ``margin_m`` let ``airspace_fault`` word it.
    """

    zone: str
    leg: int
    horizontal_m: float
    lat: float
    lon: float
    vertical_clear: bool
    ok: bool
    keep: Keep = Keep.OUT
    margin_m: float = 0.0


def _first_per_group(values: FloatArray, group: IntArray, n: int) -> IntArray:
    """Index of the smallest of ``values`` within each group 0..n-1 (all non-empty)."""
    order = np.lexsort((values, group))
    return order[np.searchsorted(group[order], np.arange(n))]


def _nearest(ch: Chords, shape: Shape, legs: int) -> tuple[FloatArray, FloatArray]:
    """Per leg the least distance to the zone's edge (circle: to the centre) when the leg
    does not cross it, and the fraction t where it is."""
    p0, d = ch.p0, ch.d
    chord = np.arange(len(ch.v0))
    if shape.centre is not None:
        u, dist = point_segment(shape.centre, p0, d)
    else:
        cands = [(point_segment(p0[:, None], shape.e0[None], shape.ed[None])[1],
                  np.zeros((len(p0), 1))),
                 (point_segment((p0 + d)[:, None], shape.e0[None], shape.ed[None])[1],
                  np.ones((len(p0), 1)))]
        uv, dv = point_segment(shape.e0[None], p0[:, None], d[:, None])
        cands.append((dv, uv))
        dist_all = np.concatenate([np.broadcast_to(c[0], dv.shape) for c in cands], axis=1)
        u_all = np.concatenate([np.broadcast_to(c[1], dv.shape) for c in cands], axis=1)
        best = np.argmin(dist_all, axis=1)
        dist, u = dist_all[chord, best], u_all[chord, best]
    leg = ch.seg[ch.v0]
    pick = _first_per_group(dist, leg, legs)
    return dist[pick], ch.t_at(pick, u[pick])


def _deepest(ch: Chords, chords: IntArray, shape: Shape, inside: bool
             ) -> tuple[FloatArray, FloatArray]:
    """Per chord of ``chords`` the largest distance to a polygon's edge of its points inside
    (or outside) it, and its fraction u along the chord; 0 where no point is on that side."""
    p0, d = ch.p0[chords], ch.d[chords]
    q = shape.squares(p0, d)
    i, j = np.triu_indices(q.shape[1], 1)
    u = roots(q[:, i] - q[:, j], 0.0).reshape(len(chords), -1)
    u = np.concatenate([np.zeros((len(chords), 1)), np.ones((len(chords), 1)), u], axis=1)
    row, col = np.nonzero((u >= 0) & (u <= 1))    # NaN: no root
    u = u[row, col]
    pts = p0[row] + u[:, None] * d[row]
    f = shape._edge_distance(pts)
    assert shape.polygon is not None
    side = shapely.contains_xy(shape.polygon, pts[:, 0], pts[:, 1])
    f = np.where(side == inside, f, 0.0)
    order = np.lexsort((-f, row))               # per chord its largest first
    first = order[np.searchsorted(row[order], np.arange(len(chords)))]
    return f[first], u[first]


def _horizontal(ch: Chords, shape: Shape, keep: Keep, legs: int, lines: NDArray[np.object_]
                ) -> tuple[FloatArray, FloatArray]:
    """Per leg ``horizontal_m`` and the fraction t where it is (see ``ZoneDistance``)."""
    near, t = _nearest(ch, shape, legs)
    if shape.centre is not None:
        if keep is Keep.OUT:
            return near - shape.radius, t
        far = np.hypot(*(ch.xy - shape.centre).T)
        pick = _first_per_group(-far, ch.seg, legs)
        return shape.radius - far[pick], ch.t[pick]
    if keep is Keep.OUT:
        crossed = shapely.intersects(lines, shape.polygon)
    else:
        crossed = ~shapely.covers(shape.polygon, lines)
    h = np.where(crossed, 0.0, near)
    bad = np.flatnonzero(crossed)
    if len(bad):
        leg_of = ch.seg[ch.v0]
        chords = np.flatnonzero(np.isin(leg_of, bad)).astype(np.intp)
        depth, u = _deepest(ch, chords, shape, inside=keep is Keep.OUT)
        order = np.lexsort((-depth, leg_of[chords]))
        rows = order[np.searchsorted(leg_of[chords][order], bad)]
        pick = chords[rows]
        deep = depth[rows] > 0
        h[bad] = -depth[rows]
        t[bad] = np.where(deep, ch.t_at(pick, u[rows]), t[bad])
    return h, t


def _within_margin(ch: Chords, leg: int, shape: Shape, margin: float
                   ) -> list[tuple[float, float]]:
    """The leg's stretches (t0, t1) within ``margin`` of the closed zone, joined."""
    chords = np.flatnonzero(ch.seg[ch.v0] == leg).astype(np.intp)
    p0, d = ch.p0[chords], ch.d[chords]
    reach = (shape.radius + margin) ** 2 if shape.centre is not None else margin ** 2
    u = roots(shape.squares(p0, d), reach).reshape(len(chords), -1)
    u = np.clip(np.nan_to_num(u, nan=0.0), 0.0, 1.0)
    u = np.sort(np.concatenate([np.zeros((len(chords), 1)), np.ones((len(chords), 1)), u],
                               axis=1), axis=1)
    mid = (u[:, :-1] + u[:, 1:]) / 2
    pts = (p0[:, None] + mid[..., None] * d[:, None]).reshape(-1, 2)
    near = (shape.closed_distance(pts) <= margin).reshape(mid.shape) & (u[:, 1:] > u[:, :-1])
    spans: list[tuple[float, float]] = []
    for row, col in zip(*np.nonzero(near), strict=True):
        k = chords[row]
        lo, hi = (float(x) for x in ch.t_at(np.array([k, k]), u[row, [col, col + 1]]))
        if spans and lo <= spans[-1][1] + 1e-12:
            spans[-1] = (spans[-1][0], max(spans[-1][1], hi))
        else:
            spans.append((lo, hi))
    return spans


def _clear(spans: list[tuple[float, float]], a: FloatArray, b: FloatArray, zone: Zone,
           ground: Callable[[float, float], float] | None) -> bool:
    """True if on every stretch the leg is above the ceiling or below the floor at both ends
    (its altitude is linear along the leg: exact for AMSL limits)."""
    if not spans:
        return False
    for span in spans:
        over = under = True
        for t in span:
            lat, lon, alt = (float(x) for x in a + t * (b - a))
            base = 0.0
            if zone.alt_ref is AltRef.AGL:
                assert ground is not None
                base = float(ground(lat, lon))
            over &= zone.ceiling_m is not None and alt > base + zone.ceiling_m
            under &= zone.floor_m is not None and alt < base + zone.floor_m
        if not (over or under):
            return False
    return True


def _check_legs(points_a: ArrayLike, points_b: ArrayLike) -> tuple[FloatArray, FloatArray]:
    a = np.asarray(points_a, dtype=np.float64)
    b = np.asarray(points_b, dtype=np.float64)
    if a.size == 0 and b.size == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    if a.ndim != 2 or a.shape[1] != 3 or a.shape != b.shape:
        raise ValueError(f"points_a and points_b must be (L, 3) (lat, lon, alt), got "
                         f"{a.shape} and {b.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("points must be finite")
    if np.any(np.abs(a[:, 0]) > 90) or np.any(np.abs(b[:, 0]) > 90):
        raise ValueError("latitudes must lie in -90..90 degrees")
    if np.any(np.abs(b[:, 1] - a[:, 1]) > 180):
        raise ValueError("legs must not cross the antimeridian (longitude jump > 180 degrees)")
    return a, b


def _reference(zones: tuple[Zone, ...]) -> tuple[float, float]:
    """The frame's origin: the mean of the circles' centres and the polygons' vertices."""
    pts: list[tuple[float, float]] = []
    for z in zones:
        pts.extend([(z.shape.lat, z.shape.lon)] if isinstance(z.shape, Circle)
                   else z.shape.vertices)
    ll = np.asarray(pts, dtype=np.float64)
    return float(ll[:, 0].mean()), float(ll[:, 1].mean())


def leg_zone_distances(points_a: ArrayLike, points_b: ArrayLike, airspace: Airspace, *,
                       ground: Callable[[float, float], float] | None = None
                       ) -> tuple[ZoneDistance, ...]:
    """Every leg ``a[i] -> b[i]`` ((L, 3) lat deg, lon deg, alt AMSL m) against every zone,
    leg by leg and in the airspace's zone order within a leg.

    ``ground(lat, lon)`` is the ground's AMSL height, needed for zones whose floor or ceiling
    is ``agl``: there the leg is compared with ground + limit at the two ends of each stretch
    within the margin only (points fixed by the geometry, not by the DEM), so this is exact
    for AMSL limits and for AGL ones over ground that is flat (or linear) along the stretch,
    not over a ridge or a dip between its ends.

    Raises ``ValueError`` for malformed legs, a zone that is not a proper circle or simple
    polygon, or an ``agl`` keep-out limit without ``ground``.
    """
    a, b = _check_legs(points_a, points_b)
    zones, margin = airspace.zones, float(airspace.margin_m)
    if not zones or not len(a):
        return ()
    if ground is None and any(z.keep is Keep.OUT and z.vertical and z.alt_ref is AltRef.AGL
                              for z in zones):
        raise ValueError("a zone's floor or ceiling is agl: ground(lat, lon) is needed")
    frame = Frame(*_reference(zones))
    ch = frame.chords(a[:, :2], b[:, :2])
    lines = shapely.linestrings(ch.xy, indices=ch.seg)
    legs = len(a)
    rows: list[list[ZoneDistance]] = [[] for _ in range(legs)]
    for zone in zones:
        shape = zone_shape(zone, frame)
        h, t = _horizontal(ch, shape, zone.keep, legs, lines)
        h = h + 0.0
        lat = a[:, 0] + t * (b[:, 0] - a[:, 0])
        lon = a[:, 1] + t * (b[:, 1] - a[:, 1])
        for i in range(legs):
            close = bool(h[i] < margin)
            clear = (close and zone.keep is Keep.OUT and zone.vertical
                     and _clear(_within_margin(ch, i, shape, margin), a[i], b[i], zone,
                                ground))
            rows[i].append(ZoneDistance(zone.name, i, float(h[i]), float(lat[i]),
                                        float(lon[i]), clear, not close or clear, zone.keep,
                                        margin))
    return tuple(d for row in rows for d in row)


def airspace_fault(distances: Iterable[ZoneDistance]) -> str | None:
    """The first distance that is not ``ok``, in one line; None if every one is."""
    for d in distances:
        if d.ok:
            continue
        h, margin = d.horizontal_m, f"margin {d.margin_m:g} m"
        if d.keep is Keep.IN:
            if h < 0:
                return (f"leg {d.leg} leaves keep-in zone {d.zone!r} ({-h:.1f} m outside its "
                        f"edge; {margin})")
            return (f"leg {d.leg} passes {h:.1f} m inside the edge of keep-in zone "
                    f"{d.zone!r} ({margin})")
        if h < 0:
            return (f"leg {d.leg} enters keep-out zone {d.zone!r} ({-h:.1f} m inside its "
                    f"edge; {margin})")
        return f"leg {d.leg} passes {h:.1f} m from keep-out zone {d.zone!r} ({margin})"
    return None
