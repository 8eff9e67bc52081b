"""Issue 23's acceptance on routes the test draws itself: seeded routes on real DEMs (and the
default tile), each with a keep-out circle or an irregular polygon across its middle, are
planned around it; every leg of the written mission keeps the margin from the zone by the
test's own geometry (flat-earth metres about the zone, point-to-segment distances and a ray
cast, nothing of the code under test) and the clearance by the exact check."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.app import PlannerService
from gcs_planner.request import parse_request
from tests.shared_data import terrain_sample

MARGIN_M = 25.0
ROUTES_PER_DEM = 8
EARTH_M = 6_371_000.0
# tile name (None: the default tile) -> the box routes are drawn in (lat, lon, span deg)
DEMS = {
    "N44W072.hgt": (44.15, -71.85, 0.7),
    "N43E006.hgt": (43.15, 6.15, 0.7),
    "Copernicus_DSM_10_N45_00_E005_00_DEM.tif": (45.15, 5.15, 0.7),
    None: (46.05, -29.98, 0.12),
}


def _metres(lat, lon, lat0, lon0):
    """(east, north) metres of (lat, lon) about (lat0, lon0), flat earth with WGS84's
    radii of curvature at lat0 (within centimetres over a few km)."""
    a, e2 = 6378137.0, 6.69437999014e-3
    w = 1.0 - e2 * math.sin(math.radians(lat0)) ** 2
    north, east = a * (1.0 - e2) / w ** 1.5, a / math.sqrt(w)
    return (math.radians(lon - lon0) * east * math.cos(math.radians(lat0)),
            math.radians(lat - lat0) * north)


def _point_segment(p, a, b):
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    span = dx * dx + dy * dy
    t = 0.0 if span == 0 else max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / span))
    return math.hypot(p[0] - ax - t * dx, p[1] - ay - t * dy)


def _crosses(a, b, c, d):
    def side(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    return side(a, b, c) * side(a, b, d) < 0 and side(c, d, a) * side(c, d, b) < 0


def _inside(p, ring):
    hit = False
    for (x1, y1), (x2, y2) in zip(ring, ring[1:] + ring[:1], strict=True):
        if (y1 > p[1]) != (y2 > p[1]) and p[0] < x1 + (p[1] - y1) * (x2 - x1) / (y2 - y1):
            hit = not hit
    return hit


def _leg_distance(a, b, zone):
    """Least horizontal distance (metres) of the leg a-b (lat, lon) from the zone's edge,
    negative when the leg enters the zone (the test's own geometry)."""
    if "circle" in zone:
        c = zone["circle"]
        pa = _metres(*a, c["lat"], c["lon"])
        pb = _metres(*b, c["lat"], c["lon"])
        return _point_segment((0.0, 0.0), pa, pb) - c["radius_m"]
    lat0, lon0 = zone["polygon"][0]
    ring = [_metres(lat, lon, lat0, lon0) for lat, lon in zone["polygon"]]
    pa, pb = _metres(*a, lat0, lon0), _metres(*b, lat0, lon0)
    edges = list(zip(ring, ring[1:] + ring[:1], strict=True))
    if _inside(pa, ring) or _inside(pb, ring) or any(_crosses(pa, pb, c, d) for c, d in edges):
        return -1.0
    return min(min(_point_segment(pa, c, d), _point_segment(pb, c, d),
                   _point_segment(c, pa, pb), _point_segment(d, pa, pb)) for c, d in edges)


def _routes(box, rng):
    lat0, lon0, span = box
    out = []
    while len(out) < ROUTES_PER_DEM:
        a = (lat0 + rng.random() * span, lon0 + rng.random() * span)
        length, bearing = 3000.0 + 2500.0 * rng.random(), 2.0 * math.pi * rng.random()
        b = (a[0] + math.degrees(length * math.cos(bearing) / EARTH_M),
             a[1] + math.degrees(length * math.sin(bearing)
                                 / (EARTH_M * math.cos(math.radians(a[0])))))
        if lat0 - 0.1 < b[0] < lat0 + span + 0.1 and lon0 - 0.1 < b[1] < lon0 + span + 0.1:
            out.append((a, b, length))
    return out


def _zone(k, a, b, length, rng):
    """A circle (even k) or an irregular hexagon (odd k) over the route's middle, 10-20 % of
    its length in radius."""
    mid = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
    radius = length * (0.1 + 0.1 * rng.random())
    if k % 2 == 0:
        return {"name": "circle", "circle": {"lat": mid[0], "lon": mid[1], "radius_m": radius}}
    north = EARTH_M
    east = EARTH_M * math.cos(math.radians(mid[0]))
    vertices = []
    for i in range(6):
        t = 2.0 * math.pi * i / 6 + 0.5 * rng.random()
        r = radius * (0.6 + 0.6 * rng.random())
        vertices.append([mid[0] + math.degrees(r * math.cos(t) / north),
                         mid[1] + math.degrees(r * math.sin(t) / east)])
    return {"name": "hexagon", "polygon": vertices}


@pytest.mark.parametrize("tile", list(DEMS), ids=lambda t: t or "default")
def test_routes_are_planned_around_a_zone_across_their_middle(tile):
    rng = np.random.default_rng(23)
    service = PlannerService()
    planned, tried = 0, 0
    for k, (a, b, length) in enumerate(_routes(DEMS[tile], rng)):
        zone = _zone(k, a, b, length, rng)
        data = {"route": {"start": {"lat": a[0], "lon": a[1], "alt_m": 60},
                          "goal": {"lat": b[0], "lon": b[1], "alt_m": 60}},
                "planner": {"seed": k}, "zones": [zone], "airspace": {"margin_m": MARGIN_M}}
        if tile is not None:
            data["terrain"] = {"dem": str(terrain_sample(tile))}
        result = service.plan(parse_request(data))
        tried += 1
        if not result.feasible:
            continue
        planned += 1
        mission = result.mission
        points = [(mission.home.lat_deg, mission.home.lon_deg)]
        points += [(i.lat_deg, i.lon_deg) for i in mission.positional_items
                   if (i.x, i.y) != (0, 0)]  # 0, 0: "where the vehicle is" (the takeoff)
        least = min(_leg_distance(p, q, zone) for p, q in zip(points[:-1], points[1:], strict=True))
        assert least >= MARGIN_M - 0.5, (k, zone, least)
        # the straight line would have crossed it: the route went round
        assert _leg_distance(a, b, zone) < 0.0
        required = result.request.limits.required_m
        assert min(leg.min_clearance_m for leg in result.judged.legs) >= required
    assert planned >= math.ceil(0.95 * tried), (planned, tried)


def test_a_route_stays_inside_an_l_shaped_keep_in_zone_by_the_margin():
    # on the default tile: the straight line from the south-west arm to the north-east arm
    # leaves the L; the route turns its corner inside it
    start, goal = (46.062, -29.945), (46.098, -29.905)
    site = [[46.055, -29.955], [46.055, -29.925], [46.085, -29.925], [46.085, -29.895],
            [46.105, -29.895], [46.105, -29.935], [46.075, -29.935], [46.075, -29.955]]
    zone = {"name": "site", "keep": "in", "polygon": site}
    result = PlannerService().plan(parse_request({
        "route": {"start": {"lat": start[0], "lon": start[1], "alt_m": 60},
                  "goal": {"lat": goal[0], "lon": goal[1], "alt_m": 60}},
        "planner": {"seed": 1}, "airspace": {"margin_m": MARGIN_M}, "zones": [zone],
        # the goal lies below a 1400 m slope: a copter may dive into it steeper than 45 deg
        "constraints": {"max_climb_deg": 60}}))
    assert result.feasible, result.reason
    mission = result.mission
    points = [(mission.home.lat_deg, mission.home.lon_deg)]
    points += [(i.lat_deg, i.lon_deg) for i in mission.positional_items if (i.x, i.y) != (0, 0)]
    lat0, lon0 = site[0]
    ring = [_metres(lat, lon, lat0, lon0) for lat, lon in site]
    edges = list(zip(ring, ring[1:] + ring[:1], strict=True))
    assert _leg_distance(start, goal, {"polygon": site}) < 0.0  # the line leaves the L
    for p, q in zip(points[:-1], points[1:], strict=True):
        pa, pb = _metres(*p, lat0, lon0), _metres(*q, lat0, lon0)
        assert _inside(pa, ring) and _inside(pb, ring)
        assert not any(_crosses(pa, pb, c, d) for c, d in edges)
        least = min(min(_point_segment(pa, c, d), _point_segment(pb, c, d),
                        _point_segment(c, pa, pb), _point_segment(d, pa, pb))
                    for c, d in edges)
        assert least >= MARGIN_M - 0.5
