"""Legs against zones, checked against brute force: every leg sampled at 1 m steps (linear
in lat/lon/alt), each sample's distance to a circle's centre or to a polygon's edges in the
test's own ENU plane at the circle's centre or the polygon's first vertex (own
point-to-segment and ray-casting code; within 0.1 mm of the geodesic a few km out, checked
with ``vincenty.vdist`` one point at a time: pymap3d 3.2's vectorized vdist drifts by ~2 m
over arrays of ~1000 points). A 1 m step leaves the sampled least distance (deepest reach) at
most 0.5 m above (below) the true one, so the exact value lies in [brute - 0.5, brute]."""

from __future__ import annotations

import math

import numpy as np
import pymap3d
import pytest
from pymap3d.vincenty import vdist

from gcs_planner.airspace.distance import ZoneDistance, airspace_fault, leg_zone_distances
from gcs_planner.airspace.geometry import Frame
from gcs_planner.airspace.model import Airspace, AltRef, Circle, Keep, Polygon, Zone

LAT0, LON0 = 45.0, 7.0
M_LAT = 111_132.0  # metres per degree of latitude near 45 deg (only to place test shapes)
M_LON = 78_847.0   # metres per degree of longitude there
TOL = 0.05  # frame and chord error allowed on top of the sampling's 0.5 m


def ll(east_m: float, north_m: float) -> tuple[float, float]:
    """A place roughly ``east_m``/``north_m`` from (LAT0, LON0) (exact values come from the
    brute force, never from this)."""
    return LAT0 + north_m / M_LAT, LON0 + east_m / M_LON


def leg(e0: float, n0: float, e1: float, n1: float, alt0: float = 100.0,
        alt1: float | None = None) -> tuple[list[float], list[float]]:
    return ([*ll(e0, n0), alt0], [*ll(e1, n1), alt0 if alt1 is None else alt1])


def samples(a: list[float], b: list[float], step_m: float = 1.0) -> np.ndarray:
    length = float(vdist(a[0], a[1], b[0], b[1])[0])
    t = np.linspace(0.0, 1.0, max(int(math.ceil(length / step_m)) + 1, 2))
    pa, pb = np.asarray(a), np.asarray(b)
    return pa + t[:, None] * (pb - pa)


def own_xy(lat: np.ndarray, lon: np.ndarray, origin: tuple[float, float]) -> np.ndarray:
    e, n, _ = pymap3d.geodetic2enu(lat, lon, 0.0, origin[0], origin[1], 0.0)
    return np.stack([np.asarray(e), np.asarray(n)], axis=-1)


def point_segment(q: np.ndarray, p: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Distance from points q (K, 2) to the segment p -> r."""
    d = r - p
    u = np.clip(((q - p) @ d) / (d @ d), 0.0, 1.0)
    return np.hypot(*(p + u[:, None] * d - q).T)


def inside(q: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """Ray casting: points q (K, 2) inside the polygon ``ring`` (N, 2)."""
    result = np.zeros(len(q), dtype=bool)
    for p, r in zip(ring, np.roll(ring, -1, axis=0), strict=True):
        crosses = (p[1] > q[:, 1]) != (r[1] > q[:, 1])
        x = p[0] + (q[:, 1] - p[1]) * (r[0] - p[0]) / np.where(r[1] != p[1], r[1] - p[1], 1)
        result ^= crosses & (q[:, 0] < x)
    return result


def signed(zone: Zone, pts: np.ndarray) -> np.ndarray:
    """Per sample: distance to the zone's edge, negative inside (brute-force truth)."""
    if isinstance(zone.shape, Circle):
        c = zone.shape
        return np.hypot(*own_xy(pts[:, 0], pts[:, 1], (c.lat, c.lon)).T) - c.radius_m
    verts = np.asarray(zone.shape.vertices)
    origin = (float(verts[0, 0]), float(verts[0, 1]))
    ring, q = own_xy(verts[:, 0], verts[:, 1], origin), own_xy(pts[:, 0], pts[:, 1], origin)
    edge = np.min([point_segment(q, p, r) for p, r in
                   zip(ring, np.roll(ring, -1, axis=0), strict=True)], axis=0)
    return np.where(inside(q, ring), -edge, edge)


def brute(zone: Zone, a: list[float], b: list[float]) -> tuple[float, np.ndarray]:
    """The sampled ``horizontal_m`` and the sample where it is."""
    pts = samples(a, b)
    s = signed(zone, pts)
    if zone.keep is Keep.IN:
        s = -s
    k = int(np.argmin(s))   # below 0: how far the leg reaches across the edge
    return float(s[k]), pts[k]


def check(zone: Zone, a: list[float], b: list[float], margin: float = 25.0) -> ZoneDistance:
    (d,) = leg_zone_distances([a], [b], Airspace((zone,), margin))
    value, at = brute(zone, a, b)
    assert value - 0.5 - TOL <= d.horizontal_m <= value + TOL, (d, value)
    assert d.ok is (d.horizontal_m >= margin or d.vertical_clear)
    return d


def metres_between(d: ZoneDistance, at: np.ndarray) -> float:
    return float(vdist(d.lat, d.lon, at[0], at[1])[0])


CIRCLE = Zone("airfield", Keep.OUT, Circle(LAT0, LON0, 200.0))
# an L: 1000 x 1000 m with the north-east 600 x 600 m cut out (the notch)
L_VERTS = (ll(0, 0), ll(1000, 0), ll(1000, 400), ll(400, 400), ll(400, 1000), ll(0, 1000))
L_ZONE = Zone("hangars", Keep.OUT, Polygon(L_VERTS))


@pytest.mark.parametrize(("north", "expect"), [(350.0, 150.0), (200.0, 0.0), (120.0, -80.0),
                                               (0.0, -200.0)])
def test_circle_missed_touched_crossed(north: float, expect: float) -> None:
    a, b = leg(-800, north, 700, north)
    d = check(CIRCLE, a, b)
    assert d.horizontal_m == pytest.approx(expect, abs=1.0)
    # own point-to-segment in the test's own plane at the centre, on 10 m chords of the leg
    # (one chord of the whole leg would sit 4 cm off its constant latitude): exact to 1 cm
    fine = samples(a, b, 10.0)
    xy = own_xy(fine[:, 0], fine[:, 1], (LAT0, LON0))
    own = min(float(point_segment(np.zeros((1, 2)), p, r)[0])
              for p, r in zip(xy[:-1], xy[1:], strict=True)) - 200.0
    assert d.horizontal_m == pytest.approx(own, abs=0.02)
    assert d.ok is (d.horizontal_m >= 25.0) and not d.vertical_clear
    if north != 200.0:  # a unique nearest (deepest) place: at the leg's point nearest the centre
        assert metres_between(d, np.array(ll(0, north))) < 2.0


def test_circle_leg_ending_inside_and_a_vertical_leg() -> None:
    check(CIRCLE, *leg(-500, 30, -50, 10))
    d = check(CIRCLE, *leg(60, 0, 60, 0, 50.0, 300.0))   # a climb over one place
    assert d.horizontal_m == pytest.approx(-140.0, abs=1.0)


@pytest.mark.parametrize("coords", [
    (700, 700, 900, 800),      # in the notch, clear of both arms
    (500, 500, 900, 450),      # in the notch, 50 m over the south arm's top at its east end
    (300, 500, 500, 300),      # cuts the notch's corner
    (200, -300, 200, 1300),    # across the whole west arm lengthwise: 200 m deep (x = 200)
    (-200, 700, 1200, 700),    # across the west arm's 400 m width and on over the notch
    (1100, -100, 1100, 1100),  # east of everything
])
def test_l_polygon_legs_in_and_around_its_notch(coords: tuple[float, ...]) -> None:
    a, b = leg(*coords)
    d = check(L_ZONE, a, b)
    value, at = brute(L_ZONE, a, b)
    if coords == (200, -300, 200, 1300):
        assert d.horizontal_m == pytest.approx(-200.0, abs=1.5)
    if coords == (-200, 700, 1200, 700):
        assert d.horizontal_m == pytest.approx(-200.0, abs=1.5)   # the arm's middle
        assert metres_between(d, at) < 2.0


def test_random_legs_match_brute_force() -> None:
    rng = np.random.default_rng(23)
    keep_in = Zone("site", Keep.IN, Polygon(L_VERTS))
    for _ in range(40):
        e0, n0 = rng.uniform(-400, 1400, 2)
        ang, length = rng.uniform(0, 2 * np.pi), rng.uniform(20, 1200)
        a, b = leg(e0, n0, e0 + length * np.cos(ang), n0 + length * np.sin(ang))
        for zone in (CIRCLE, L_ZONE, keep_in):
            check(zone, a, b)


def test_ceiling_passed_over_and_floor_passed_under() -> None:
    tower = Zone("tower", Keep.OUT, CIRCLE.shape, ceiling_m=120.0)
    high = Zone("high", Keep.OUT, Polygon(L_VERTS), floor_m=300.0)
    space = Airspace((tower, high), 25.0)
    a, b = [*ll(-800, 50), 150.0], [*ll(1200, 300), 200.0]
    over, under = leg_zone_distances([a], [b], space)
    assert over.horizontal_m < 0 and over.vertical_clear and over.ok
    assert under.horizontal_m < 0 and under.vertical_clear and under.ok
    assert airspace_fault((over, under)) is None
    a[2] = b[2] = 100.0    # under the tower's ceiling, under the floor
    over, under = leg_zone_distances([a], [b], space)
    assert not over.ok and not over.vertical_clear and under.ok and under.vertical_clear
    a[2] = b[2] = 350.0    # over the tower, into the other (no ceiling)
    over, under = leg_zone_distances([a], [b], space)
    assert over.ok and not under.ok and not under.vertical_clear
    assert airspace_fault((over, under)) == (
        f"leg 0 enters keep-out zone 'high' ({-under.horizontal_m:.1f} m inside its edge; "
        "margin 25 m)")


def descending(cross_east_m: float) -> tuple[list[float], list[float]]:
    """An east-west leg through the tower's centre whose altitude drops through 120 m where
    it is ``cross_east_m`` east of the centre (in the test's own plane)."""
    a, b = leg(-1000, 0, 1000, 0)
    xa, xb = own_xy(np.array([a[0], b[0]]), np.array([a[1], b[1]]), (LAT0, LON0))[:, 0]
    t = (cross_east_m - xa) / (xb - xa)
    a[2], b[2] = 120.0 + 100.0 * t, 120.0 - 100.0 * (1 - t)
    return a, b


@pytest.mark.parametrize(("cross", "clear"), [(228.0, True), (222.0, False), (400.0, True),
                                              (-230.0, False)])
def test_a_leg_descending_into_the_ceiling_within_the_margin_is_refused(
        cross: float, clear: bool) -> None:
    """The margin region reaches 225 m from the centre: the leg must be above 120 m until
    it leaves it (crossing 120 m at 222 m east: still inside the region, refused)."""
    tower = Zone("tower", Keep.OUT, CIRCLE.shape, ceiling_m=120.0)
    a, b = descending(cross)
    (d,) = leg_zone_distances([a], [b], Airspace((tower,), 25.0))
    pts = samples(a, b)
    near = signed(tower, pts) <= 25.0
    assert bool(np.all(pts[near, 2] > 120.0)) is clear   # the brute-force truth
    assert d.vertical_clear is clear and d.ok is clear


def test_polygon_ceiling_descent_within_the_notch_margin() -> None:
    roof = Zone("roof", Keep.OUT, Polygon(L_VERTS), ceiling_m=60.0)
    space = Airspace((roof,), 30.0)
    # over the notch 50 m above the south arm's top: within 30 m? no, 50 m: always clear
    (far,) = leg_zone_distances([[*ll(500, 450), 10.0]], [[*ll(900, 450), 10.0]], space)
    assert far.ok and not far.vertical_clear and far.horizontal_m == pytest.approx(50, abs=1)
    # 20 m over it, descending from 100 m to 40 m: below the roof at its east end
    a, b = [*ll(500, 420), 100.0], [*ll(900, 420), 40.0]
    (d,) = leg_zone_distances([a], [b], space)
    assert not d.ok and not d.vertical_clear
    b[2] = 61.0
    (d,) = leg_zone_distances([a], [b], space)
    assert d.ok and d.vertical_clear and d.horizontal_m == pytest.approx(20, abs=1)


def test_agl_limits_use_the_ground_at_the_stretch_ends() -> None:
    tower = Zone("mast", Keep.OUT, CIRCLE.shape, ceiling_m=100.0, alt_ref=AltRef.AGL)
    space = Airspace((tower,), 25.0)
    a, b = leg(-800, 0, 800, 0, 620.0)
    with pytest.raises(ValueError, match="ground"):
        leg_zone_distances([a], [b], space)
    (d,) = leg_zone_distances([a], [b], space, ground=lambda lat, lon: 500.0)
    assert d.vertical_clear and d.ok
    (d,) = leg_zone_distances([a], [b], space, ground=lambda lat, lon: 530.0)
    assert not d.vertical_clear and not d.ok


def test_keep_in_circle_and_polygon() -> None:
    site = Zone("site", Keep.IN, Circle(LAT0, LON0, 1000.0))
    d = check(site, *leg(-500, 0, 600, 300))
    assert d.ok and d.horizontal_m == pytest.approx(1000 - math.hypot(600, 300), abs=2)
    d = check(site, *leg(-500, 0, 1300, 0))
    assert not d.ok and d.horizontal_m == pytest.approx(-300, abs=2)
    assert airspace_fault([d]) == ("leg 0 leaves keep-in zone 'site' "
                                   f"({-d.horizontal_m:.1f} m outside its edge; margin 25 m)")
    l_site = Zone("yard", Keep.IN, Polygon(L_VERTS))
    d = check(l_site, *leg(100, 100, 300, 900))
    assert d.ok
    d = check(l_site, *leg(200, 900, 900, 200))    # across the notch: leaves it
    assert d.horizontal_m < -100 and not d.ok


def test_frame_error_over_10_km() -> None:
    """Distances in the airspace's plane against vincenty for points 10 km from its origin
    (measured: under 1 cm; the docstring says so)."""
    frame = Frame(LAT0, LON0)
    worst = 0.0
    for bearing in range(0, 360, 45):
        c, s = math.cos(math.radians(bearing)), math.sin(math.radians(bearing))
        p = ll(10_000 * s, 10_000 * c)
        for run in (100.0, 1000.0, 10_000.0):
            q = ll(10_000 * s + run * c, 10_000 * c - run * s)
            for u, v in ((p, q), ((LAT0, LON0), p)):
                xy = frame.xy(np.array([u[0], v[0]]), np.array([u[1], v[1]]))
                plane = float(np.hypot(*(xy[1] - xy[0])))
                worst = max(worst, abs(plane - float(vdist(u[0], u[1], v[0], v[1])[0])))
    assert worst < 0.01


def test_zones_10_km_from_the_frame_origin_and_a_bowed_10_km_leg() -> None:
    west = Zone("west", Keep.OUT, Circle(*ll(-10_000, 0), 50.0))
    east = Zone("east", Keep.OUT, Circle(*ll(10_000, 0), 50.0))
    a, b = leg(-14_000, -4_000, -6_000, 4_100)   # 11 km at 45 deg past the west circle
    c, d = leg(5_000, 4_000, 15_000, -6_000)
    out = leg_zone_distances([a, c], [b, d], Airspace((west, east), 25.0))
    for dist, zone, (p, q) in ((out[0], west, (a, b)), (out[3], east, (c, d))):
        pts = samples(p, q, 0.25)
        own = signed(zone, pts)
        k = int(np.argmin(own))
        assert isinstance(zone.shape, Circle)
        geodesic = float(vdist(zone.shape.lat, zone.shape.lon, pts[k, 0], pts[k, 1])[0])
        assert geodesic - zone.shape.radius_m == pytest.approx(own[k], abs=1e-3)
        assert dist.horizontal_m == pytest.approx(own[k], abs=0.02)
        assert dist.horizontal_m < own[k] + 3e-3


def test_airspace_fault_words_the_first_broken_zone() -> None:
    def zd(h: float, keep: Keep = Keep.OUT, ok: bool = False, leg: int = 3) -> ZoneDistance:
        return ZoneDistance("airfield", leg, h, LAT0, LON0, False, ok, keep, 25.0)

    assert airspace_fault([zd(40.0, ok=True)]) is None
    assert airspace_fault([zd(40.0, ok=True), zd(-120.44), zd(12.3, leg=4)]) == (
        "leg 3 enters keep-out zone 'airfield' (120.4 m inside its edge; margin 25 m)")
    assert airspace_fault([zd(12.3)]) == (
        "leg 3 passes 12.3 m from keep-out zone 'airfield' (margin 25 m)")
    assert airspace_fault([zd(-5.0, Keep.IN, leg=5)]) == (
        "leg 5 leaves keep-in zone 'airfield' (5.0 m outside its edge; margin 25 m)")
    assert airspace_fault([zd(7.0, Keep.IN, leg=5)]) == (
        "leg 5 passes 7.0 m inside the edge of keep-in zone 'airfield' (margin 25 m)")


def test_order_empty_inputs_and_refusals() -> None:
    a, b = leg(-800, 350, 700, 350)
    space = Airspace((CIRCLE, L_ZONE), 25.0)
    out = leg_zone_distances([a, b], [b, a], space)
    assert [(d.leg, d.zone) for d in out] == [(0, "airfield"), (0, "hangars"),
                                              (1, "airfield"), (1, "hangars")]
    assert leg_zone_distances([a], [b], Airspace()) == ()
    assert leg_zone_distances(np.zeros((0, 3)), np.zeros((0, 3)), space) == ()
    with pytest.raises(ValueError, match="shape|\\(L, 3\\)"):
        leg_zone_distances([a[:2]], [b[:2]], space)
    with pytest.raises(ValueError, match="latitude"):
        leg_zone_distances([[91.0, 7.0, 0.0]], [b], space)
    bow_tie = Zone("x", Keep.OUT, Polygon((ll(0, 0), ll(100, 100), ll(100, 0), ll(0, 100))))
    with pytest.raises(ValueError, match="simple"):
        leg_zone_distances([a], [b], Airspace((bow_tie,)))
