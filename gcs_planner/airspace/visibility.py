"""The shortest horizontal path from a start to a goal among airspace zones: a yardstick for
the planner's routes (issue 23: "near-shortest, measured against a visibility graph").

What it ignores, on purpose: the terrain (the planner's path is 3-D over the ground and may
bend for a ridge; this one is flat) and the zones' floors and ceilings (every zone fills its
whole column here, so no path goes over or under one). Compare horizontal lengths only.

How: in the route frame (``geo.RouteFrame``, the planner's own, origin at the start, +x
through the goal) every keep-out zone is inflated by the margin into a polygon that contains
the exact inflated zone, and the keep-in zone (if any) is shrunk by the margin into one the
exact shrunk zone contains, so any path found keeps at least the margin; the nodes are the
start, the goal and the polygon vertices where a shortest path can bend (convex toward the
free space, outside every other zone), the edges join mutually visible nodes (the segment
enters no zone's interior, touching an edge is allowed) and are tangent at their vertex
ends (a path through a vertex that is not tangent there can be shortened, so only those
edges are tried), and ``scipy.sparse.csgraph.dijkstra`` finds the shortest path.

Length error: a circle of radius R (inflated: R + margin) becomes the regular polygon of
``sides`` sides circumscribed about it; a polygon zone grows (or, keep-in, shrinks) by the
band of points within the margin of its edges, exact along the edges, with the margin's
discs about its vertices circumscribed by ``sides``-gons in the same way. The length of a
shortest path around a disk grows with the radius at the rate of the angle it wraps, so the
polygons' path is longer than the exact one by at most ``1 / cos(pi / sides) - 1`` (0.12 %
for 64 sides) of the length it runs round zones, never shorter. The path's legs are straight
in the plane; a mission leg runs linearly in lat/lon and bows off that chord (~2 cm over
1 km, ~0.5 m over 5 km), which changes its length by micrometres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.sparse import coo_array
from scipy.sparse.csgraph import dijkstra

from gcs_planner.airspace.model import Airspace, Circle, Keep, Zone
from gcs_planner.errors import InputError
from gcs_planner.geo import RouteFrame, geodetic_to_route, route_to_geodetic

__all__ = ["SIDES", "ShortestPath", "shortest_path", "inflated_zone", "length_error"]

FloatArray = NDArray[np.float64]
SIDES = 64
"""Sides of a circle's polygon (and of a full turn of a polygon zone's rounded corners)."""
_ROWS = 512  # node rows per block of the pairwise tangent test (bounded memory)


@dataclass(frozen=True, slots=True)
class ShortestPath:
    """The shortest path found.

    ``lat_lon``: (n, 2) degrees from start to goal, its bends on the inflated zones;
    ``xy``: (n, 2) the same in ``frame`` (route frame, metres); ``length_m``: its
    horizontal length in that frame; ``straight``: True when it is the direct line."""

    lat_lon: FloatArray
    xy: FloatArray
    length_m: float
    frame: RouteFrame

    @property
    def straight(self) -> bool:
        return len(self.xy) == 2


def length_error(sides: int = SIDES) -> float:
    """The largest relative excess of the polygons' path over the exact one, per metre it
    runs along zones (see the module docstring): ``1 / cos(pi / sides) - 1``."""
    return 1.0 / math.cos(math.pi / sides) - 1.0


def inflated_zone(zone: Zone, margin_m: float, frame: RouteFrame, *,
                  sides: int = SIDES) -> shapely.Polygon:
    """``zone`` in ``frame`` grown (keep-out) or shrunk (keep-in) by ``margin_m``, as a
    polygon on the safe side of the exact shape (module docstring); may be empty when a
    keep-in zone is narrower than twice the margin.

    Raises ``ValueError`` for ``sides`` < 8 or a margin < 0."""
    if sides < 8 or not margin_m >= 0:
        raise ValueError(f"need sides >= 8 and margin_m >= 0, got {sides}, {margin_m}")
    grow = 1.0 if zone.keep is Keep.OUT else -1.0
    if isinstance(zone.shape, Circle):
        c = zone.shape
        x, y, _ = geodetic_to_route(c.lat, c.lon, 0.0, frame)
        radius = c.radius_m + grow * margin_m
        if radius <= 0:
            return shapely.Polygon()
        if zone.keep is Keep.OUT:  # circumscribed: its edges touch the circle
            radius /= math.cos(math.pi / sides)
        a = 2.0 * math.pi * np.arange(sides) / sides
        return shapely.Polygon(np.column_stack([x + radius * np.cos(a),
                                                y + radius * np.sin(a)]))
    lat, lon = np.asarray(zone.shape.vertices, dtype=np.float64).T
    x, y, _ = geodetic_to_route(lat, lon, 0.0, frame)
    polygon = shapely.orient_polygons(shapely.Polygon(np.column_stack([x, y])))
    if margin_m == 0:
        return polygon
    band = _band(np.column_stack([x, y]), margin_m, sides)
    if zone.keep is Keep.OUT:  # filled: a hole of the grown shape is no way through
        return shapely.orient_polygons(shapely.Polygon(shapely.union(polygon, band).exterior))
    shrunk = shapely.difference(polygon, band)
    return shrunk if isinstance(shrunk, shapely.MultiPolygon) else shapely.orient_polygons(
        shrunk)


def _band(ring: FloatArray, margin_m: float, sides: int) -> shapely.Geometry:
    """The points within ``margin_m`` of the ring's edges, with its discs about the vertices
    circumscribed by ``sides``-gons: rectangles along the edges, polygons at the corners."""
    ends = np.roll(ring, -1, axis=0)
    edges = shapely.buffer(shapely.linestrings(np.stack([ring, ends], axis=1)), margin_m,
                           cap_style="flat")
    radius = margin_m / math.cos(math.pi / sides)
    a = 2.0 * math.pi * np.arange(sides) / sides
    corners = shapely.polygons(ring[:, None, :] + radius * np.stack([np.cos(a), np.sin(a)],
                                                                     axis=-1)[None])
    return shapely.union_all(np.concatenate([edges, corners]))


@dataclass(frozen=True, slots=True)
class _Obstacles:
    """The inflated keep-out polygons, the shrunk keep-in one (None: none), their names."""

    out: list[shapely.Polygon]
    names: list[str]
    keep_in: shapely.Geometry | None
    keep_in_name: str


def _obstacles(airspace: Airspace, frame: RouteFrame, sides: int) -> _Obstacles:
    out, names = [], []
    keep_in, keep_in_name = None, ""
    for zone in airspace.zones:
        shape = inflated_zone(zone, airspace.margin_m, frame, sides=sides)
        if zone.keep is Keep.OUT:
            out.append(shape)
            names.append(zone.name)
        else:
            keep_in, keep_in_name = shape, zone.name
    return _Obstacles(out, names, keep_in, keep_in_name)


def _check_ends(ends: FloatArray, obstacles: _Obstacles, margin_m: float) -> None:
    """Refuse a start or goal inside an inflated keep-out zone or outside the keep-in."""
    for k, key in enumerate(("start", "goal")):
        x, y = ends[k]
        for name, shape in zip(obstacles.names, obstacles.out, strict=True):
            if shapely.contains_xy(shape, x, y):
                raise InputError(f"{key} is within {margin_m:g} m of keep-out zone {name!r}",
                                 field=f"route.{key}")
        if obstacles.keep_in is not None and not shapely.intersects_xy(obstacles.keep_in,
                                                                         x, y):
            raise InputError(f"{key} is not {margin_m:g} m inside keep-in zone "
                             f"{obstacles.keep_in_name!r}", field=f"route.{key}")


def _rings(obstacles: _Obstacles) -> list[tuple[FloatArray, bool]]:
    """Each boundary ring's vertices (open, counter-clockwise) and whether the free space
    is outside it (keep-out) rather than inside (the keep-in's exterior)."""
    rings = [(np.asarray(shapely.orient_polygons(p).exterior.coords)[:-1], True)
             for p in obstacles.out if not p.is_empty]
    if obstacles.keep_in is not None:
        for part in shapely.get_parts(obstacles.keep_in):
            part = shapely.orient_polygons(part)
            rings.append((np.asarray(part.exterior.coords)[:-1], False))
            rings += [(np.asarray(h.coords)[:-1][::-1], True) for h in part.interiors]
    return rings


def _nodes(ends: FloatArray, obstacles: _Obstacles
           ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(N, 2) nodes (start, goal, then the vertices a shortest path can bend at) and each
    one's previous and next ring vertex (NaN for start and goal)."""
    pts, prev, nxt = [ends], [np.full((2, 2), np.nan)], [np.full((2, 2), np.nan)]
    for ring, outside in _rings(obstacles):
        p, q = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
        turn = _cross(ring - p, q - ring)  # > 0: a left (convex) turn of a CCW ring
        bend = turn > 0 if outside else turn < 0
        pts.append(ring[bend])
        prev.append(p[bend])
        nxt.append(q[bend])
    xy = np.concatenate(pts)
    free = np.ones(len(xy), dtype=bool)
    tree = shapely.STRtree(obstacles.out)
    hit = tree.query(shapely.points(xy[2:]), predicate="within")  # inside another zone
    free[2 + hit[0]] = False
    if obstacles.keep_in is not None:
        free[2:] &= shapely.intersects_xy(obstacles.keep_in, xy[2:, 0], xy[2:, 1])
    return xy[free], np.concatenate(prev)[free], np.concatenate(nxt)[free]


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.asarray(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0], dtype=np.float64)


def _tangent(xy: FloatArray, prev: FloatArray, nxt: FloatArray) -> NDArray[np.bool_]:
    """(N, N) True where the line from node i to node j leaves both of i's ring neighbours
    on one side (always for the start and goal): only such edges can be on a shortest
    path."""
    n = len(xy)
    out = np.ones((n, n), dtype=bool)
    for r0 in range(2, n, _ROWS):
        rows = slice(r0, min(n, r0 + _ROWS))
        d = xy[None, :, :] - xy[rows, None, :]
        a = _cross(d, (prev[rows] - xy[rows])[:, None, :])
        b = _cross(d, (nxt[rows] - xy[rows])[:, None, :])
        out[rows] = a * b >= 0.0
    np.fill_diagonal(out, False)
    return out


def _visible(lines: FloatArray, obstacles: _Obstacles) -> NDArray[np.bool_]:
    """(E,) True where the segment (E, 2, 2) enters no keep-out polygon's interior and stays
    in the keep-in one (its boundary counts as inside)."""
    segments = shapely.linestrings(lines)
    ok = np.ones(len(lines), dtype=bool)
    if obstacles.out:
        tree = shapely.STRtree(obstacles.out)
        seg, zone = tree.query(segments, predicate="intersects")
        polys = np.asarray(obstacles.out, dtype=object)[zone]
        blocked = shapely.relate_pattern(segments[seg], polys, "T********")
        ok[seg[blocked]] = False
    if obstacles.keep_in is not None:
        shapely.prepare(obstacles.keep_in)
        ok &= shapely.covers(obstacles.keep_in, segments)
    return ok


def shortest_path(start: tuple[float, float], goal: tuple[float, float],
                  airspace: Airspace, *, sides: int = SIDES) -> ShortestPath:
    """The shortest horizontal path from ``start`` to ``goal`` ((lat, lon) degrees) keeping
    ``airspace.margin_m`` from every keep-out zone and inside the keep-in zone.

    Parameters
    ----------
    start, goal : (lat, lon) degrees, at least 1 mm apart.
    airspace : the zones (floors and ceilings ignored: every zone fills its column) and
        the margin, metres.
    sides : sides of a circle's polygon (>= 8); the length error is ``length_error(sides)``.

    Returns
    -------
    ShortestPath
        The path and its length in the route frame of ``start`` -> ``goal``.

    Raises
    ------
    InputError
        If the start or goal lies within the margin of a keep-out zone (or not that far
        inside the keep-in zone), naming it, or no path keeps the margin.
    ValueError
        If start and goal coincide or ``sides`` < 8.
    """
    frame = RouteFrame.from_endpoints(start[0], start[1], goal[0], goal[1])
    obstacles = _obstacles(airspace, frame, sides)
    ends = np.array([[0.0, 0.0], [frame.length_m, 0.0]])
    _check_ends(ends, obstacles, airspace.margin_m)
    xy, prev, nxt = _nodes(ends, obstacles)
    mask = _tangent(xy, prev, nxt)
    i, j = np.nonzero(np.triu(mask & mask.T))
    keep = _visible(np.stack([xy[i], xy[j]], axis=1), obstacles)
    i, j = i[keep], j[keep]
    weight = np.hypot(*(xy[j] - xy[i]).T)
    graph = coo_array((weight, (i, j)), shape=(len(xy), len(xy))).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        raise InputError(f"no path from start to goal keeps {airspace.margin_m:g} m from the "
                         "keep-out zones" + (" inside the keep-in zone" if
                                             obstacles.keep_in is not None else ""),
                         field="zones")
    order = _walk(pred, 1)
    path = xy[order]
    lat, lon, _ = route_to_geodetic(path[:, 0], path[:, 1], 0.0, frame)
    return ShortestPath(np.column_stack([lat, lon]), path, float(dist[1]), frame)


def _walk(pred: NDArray[np.int32], goal: int) -> list[int]:
    """Node indices from 0 to ``goal`` along Dijkstra's predecessors."""
    order = [goal]
    while order[-1] != 0:
        order.append(int(pred[order[-1]]))
    return order[::-1]

