"""The visibility-graph shortest path against geometry with exact answers, worked out here by
hand: a circle across the line (two tangents and the arc), a square and a diamond (around
their rounded corners), a keep-in zone with a notch, a wall of zones with gaps too narrow for
the margin; the straight line when nothing is in the way; refusals. Zones are placed in the
route frame of start -> goal (the frame the path is measured in) and given to the code as
lat/lon. The polygons' path may exceed the exact length by ``length_error()`` of it, never
fall short (micrometres for the frame's round trip)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.airspace.model import Airspace, Circle, Keep, Polygon, Zone
from gcs_planner.airspace.visibility import inflated_zone, length_error, shortest_path
from gcs_planner.errors import InputError
from gcs_planner.geo import RouteFrame, route_to_geodetic

START = (45.0, 7.0)
GOAL = (45.012, 7.055)
FRAME = RouteFrame.from_endpoints(*START, *GOAL)
L = FRAME.length_m  # ~4.5 km
MARGIN = 25.0
ROUND_TRIP_M = 1e-4


def ll(x: float, y: float) -> tuple[float, float]:
    lat, lon, _ = route_to_geodetic(x, y, 0.0, FRAME)
    return float(lat), float(lon)


def circle(name: str, x: float, y: float, radius: float, keep: Keep = Keep.OUT) -> Zone:
    return Zone(name, keep, Circle(*ll(x, y), radius))


def polygon(name: str, xy: list[tuple[float, float]], keep: Keep = Keep.OUT) -> Zone:
    return Zone(name, keep, Polygon(tuple(ll(x, y) for x, y in xy)))


def around(s: tuple[float, float], c: tuple[float, float], g: tuple[float, float],
           r: float, *, far: bool = False) -> float:
    """Shortest length from s to g round a disk (centre c, radius r): the two tangents plus
    the arc between the tangent points. At c the angle s-c-g is the one holding the segment
    s-g (the near side) or the rest of the turn (``far``: the path passes c on the side away
    from the segment); the tangent points stand acos(r / |sc|), acos(r / |gc|) into it."""
    sc, gc = math.dist(s, c), math.dist(g, c)
    a = (s[0] - c[0], s[1] - c[1])
    b = (g[0] - c[0], g[1] - c[1])
    angle = math.acos((a[0] * b[0] + a[1] * b[1]) / (sc * gc))
    if far:
        angle = 2.0 * math.pi - angle
    wrap = angle - math.acos(r / sc) - math.acos(r / gc)
    assert wrap > 0
    return math.sqrt(sc * sc - r * r) + math.sqrt(gc * gc - r * r) + r * wrap


def two_corners(corner: tuple[float, float], width: float, r: float) -> float:
    """Shortest length from (0, 0) to (L, 0) past two rounded corners (radius r, at
    ``corner`` and its mirror across x = L / 2, ``width`` apart) and the straight edge
    between them: by symmetry twice the tangent and the arc (the arc turns the heading
    from the tangent's back to the x axis), plus the edge."""
    d = math.hypot(*corner)
    heading = math.atan2(abs(corner[1]), corner[0]) + math.asin(r / d)
    return 2.0 * (math.sqrt(d * d - r * r) + r * heading) + width


def point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = b - a
    t = float(np.clip(np.dot(p - a, d) / np.dot(d, d), 0.0, 1.0))
    return float(np.hypot(*(a + t * d - p)))


def least_to_point(path_xy: np.ndarray, p: tuple[float, float]) -> float:
    q = np.asarray(p)
    return min(point_segment(q, a, b) for a, b in zip(path_xy[:-1], path_xy[1:], strict=True))


def assert_near_exact(length: float, exact: float) -> None:
    assert exact - ROUND_TRIP_M <= length <= exact * (1.0 + length_error()) + ROUND_TRIP_M


def test_without_zones_the_path_is_the_straight_line():
    path = shortest_path(START, GOAL, Airspace((), MARGIN))
    assert path.straight
    assert path.length_m == pytest.approx(L, abs=1e-9)
    np.testing.assert_allclose(path.lat_lon, [START, GOAL], atol=1e-9)


def test_zones_beside_the_line_leave_the_straight_line():
    zones = (circle("north", L / 2, 400.0, 300.0), circle("south", L / 3, -330.0, 300.0),
             polygon("box", [(L / 4, -600.0), (L / 2, -600.0), (L / 2, -40.0),
                             (L / 4, -40.0)]))
    path = shortest_path(START, GOAL, Airspace(zones, MARGIN))
    assert path.straight
    assert path.length_m == pytest.approx(L, abs=1e-9)


def test_touching_a_zone_edge_is_allowed():
    # margin 0 and a square whose lower edge lies on the line (to the frame's round trip)
    box = polygon("box", [(L / 3, 0.0), (2 * L / 3, 0.0), (2 * L / 3, 500.0), (L / 3, 500.0)])
    path = shortest_path(START, GOAL, Airspace((box,), 0.0))
    assert path.length_m == pytest.approx(L, abs=ROUND_TRIP_M)


@pytest.mark.parametrize("offset", [0.0, 120.0, -260.0])
def test_a_circle_across_the_line_costs_two_tangents_and_the_arc(offset):
    radius = 500.0
    centre = (0.45 * L, offset)
    path = shortest_path(START, GOAL, Airspace((circle("c", *centre, radius),), MARGIN))
    exact = around((0.0, 0.0), centre, (L, 0.0), radius + MARGIN)
    assert_near_exact(path.length_m, exact)
    assert length_error() < 0.0013  # 64 sides: 0.12 % at most
    # it goes round the side the centre leaves more room on (either when centred)
    side = np.sign(path.xy[1:-1, 1])
    assert len(set(side.tolist())) == 1
    if offset:
        assert side[0] == -np.sign(offset)
    assert least_to_point(path.xy, centre) >= radius + MARGIN - 1e-6
    np.testing.assert_allclose(path.lat_lon[[0, -1]], [START, GOAL], atol=1e-9)
    assert path.length_m == pytest.approx(
        float(np.sum(np.hypot(*np.diff(path.xy, axis=0).T))), rel=1e-12)


def test_a_square_is_passed_along_its_edge_round_both_corners():
    h = 300.0
    box = polygon("square", [(L / 2 - h, -2 * h), (L / 2 + h, -2 * h), (L / 2 + h, h),
                             (L / 2 - h, h)])
    path = shortest_path(START, GOAL, Airspace((box,), MARGIN))
    # over the top: round the corner (L/2 - h, h) with radius MARGIN, along the top edge
    assert_near_exact(path.length_m, two_corners((L / 2 - h, h), 2 * h, MARGIN))
    assert (path.xy[1:-1, 1] > h).all()


def test_a_diamond_is_passed_round_its_one_corner():
    q = 300.0
    diamond = polygon("diamond", [(L / 2 - q, 0.0), (L / 2, -1.5 * q), (L / 2 + q, 0.0),
                                  (L / 2, q)])
    path = shortest_path(START, GOAL, Airspace((diamond,), MARGIN))
    # a single arc of radius MARGIN about the top vertex
    assert_near_exact(path.length_m, around((0.0, 0.0), (L / 2, q), (L, 0.0), MARGIN, far=True))
    assert least_to_point(path.xy, (L / 2, q)) >= MARGIN - 1e-6


def test_a_wall_with_gaps_narrower_than_twice_the_margin_forces_the_long_way():
    # circles of 80 m, 200 m apart: 40 m gaps, closed by a 25 m margin
    wall = tuple(circle(f"w{k}", L / 2, y, 80.0) for k, y in
                 enumerate(np.arange(-1400.0, 1001.0, 200.0)))
    path = shortest_path(START, GOAL, Airspace(wall, MARGIN))
    # round the wall's shorter end: the circle at y = 1000
    exact = around((0.0, 0.0), (L / 2, 1000.0), (L, 0.0), 80.0 + MARGIN, far=True)
    assert_near_exact(path.length_m, exact)
    centres = [(L / 2, y) for y in np.arange(-1400.0, 1001.0, 200.0)]
    assert min(least_to_point(path.xy, c) for c in centres) >= 80.0 + MARGIN - 1e-6
    # without the margin the gap at y = 100 is open and the path goes straight through it
    through = shortest_path(START, GOAL, Airspace(wall, 0.0))
    assert through.length_m < L + 5.0 < exact


def test_a_keep_in_zone_with_a_notch_is_followed_round_the_notch():
    w, depth = 100.0, 150.0
    field = polygon("field", [(-300.0, -500.0), (L + 300.0, -500.0), (L + 300.0, 300.0),
                              (L / 2 + w, 300.0), (L / 2 + w, -depth), (L / 2 - w, -depth),
                              (L / 2 - w, 300.0), (-300.0, 300.0)], keep=Keep.IN)
    path = shortest_path(START, GOAL, Airspace((field,), MARGIN))
    # under the notch: round its corners (radius MARGIN about them) and along its floor
    assert_near_exact(path.length_m, two_corners((L / 2 - w, -depth), 2 * w, MARGIN))
    assert (path.xy[1:-1, 1] < -depth).all()


def test_a_keep_in_circle_around_both_ends_changes_nothing():
    park = circle("park", L / 2, 0.0, L, keep=Keep.IN)
    path = shortest_path(START, GOAL, Airspace((park,), MARGIN))
    assert path.straight


def test_a_ring_of_zones_around_the_goal_has_no_way_through():
    ring = tuple(circle(f"r{k}", L + 600.0 * math.cos(a), 600.0 * math.sin(a), 100.0)
                 for k, a in enumerate(np.linspace(0.0, 2 * math.pi, 24, endpoint=False)))
    with pytest.raises(InputError, match="no path from start to goal keeps 25 m"):
        shortest_path(START, GOAL, Airspace(ring, MARGIN))


def test_a_wall_across_the_keep_in_zone_has_no_way_through():
    field = polygon("field", [(-300.0, -500.0), (L + 300.0, -500.0), (L + 300.0, 500.0),
                              (-300.0, 500.0)], keep=Keep.IN)
    wall = polygon("wall", [(L / 2, -600.0), (L / 2 + 50.0, -600.0), (L / 2 + 50.0, 600.0),
                            (L / 2, 600.0)])
    with pytest.raises(InputError, match="inside the keep-in zone"):
        shortest_path(START, GOAL, Airspace((field, wall), MARGIN))


def test_a_start_within_the_margin_of_a_zone_is_refused_naming_it():
    near = circle("airfield", -110.0, 0.0, 100.0)  # the start is 10 m from its edge
    with pytest.raises(InputError, match="start is within 25 m of keep-out zone 'airfield'"):
        shortest_path(START, GOAL, Airspace((near,), MARGIN))


def test_a_goal_outside_the_keep_in_zone_is_refused_naming_it():
    park = circle("park", 0.0, 0.0, L / 2, keep=Keep.IN)
    with pytest.raises(InputError, match="goal is not 25 m inside keep-in zone 'park'"):
        shortest_path(START, GOAL, Airspace((park,), MARGIN))


def test_inflated_zones_hold_the_exact_ones():
    c = inflated_zone(circle("c", 1000.0, 200.0, 300.0), MARGIN, FRAME)
    # circumscribed: the edges' midpoints touch the circle of R + margin
    mids = (np.asarray(c.exterior.coords)[:-1] + np.asarray(c.exterior.coords)[1:]) / 2
    np.testing.assert_allclose(np.hypot(mids[:, 0] - 1000.0, mids[:, 1] - 200.0), 325.0,
                               atol=ROUND_TRIP_M)
    box = polygon("b", [(0.0, 0.0), (400.0, 0.0), (400.0, 400.0), (0.0, 400.0)])
    grown = inflated_zone(box, MARGIN, FRAME)
    ring = np.asarray(grown.exterior.coords)
    edges = [np.array(p) for p in [(0.0, 0.0), (400.0, 0.0), (400.0, 400.0), (0.0, 400.0)]]
    least = min(point_segment(q, a, b) for a, b in zip(edges, edges[1:] + edges[:1],
                                                       strict=True)
                for q in (ring[:-1] + ring[1:]) / 2)
    assert least >= MARGIN - ROUND_TRIP_M  # chords outside the rounded corners
    assert len(inflated_zone(circle("k", 0.0, 0.0, 20.0, Keep.IN), MARGIN, FRAME).exterior
               .coords) == 0  # a keep-in narrower than the margin leaves nothing


def segments_cross(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> bool:
    def side(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> float:
        return float((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))
    return side(a, b, c) * side(a, b, d) < 0 and side(c, d, a) * side(c, d, b) < 0


@pytest.mark.parametrize("seed", range(4))
def test_among_many_overlapping_zones_every_leg_keeps_the_margin(seed):
    rng = np.random.default_rng(seed)
    circles, boxes = [], []
    while len(circles) + len(boxes) < 40:
        x, y = rng.uniform(0.1, 0.9) * L, rng.uniform(-0.3, 0.3) * L
        r = rng.uniform(60.0, 200.0)
        if min(math.hypot(x, y), math.hypot(x - L, y)) < r * 1.5 + MARGIN + 50.0:
            continue
        if rng.random() < 0.5:
            circles.append((x, y, r))
        else:
            boxes.append([(x - r, y - r), (x + r, y - r), (x + r, y + r), (x - r, y + r)])
    zones = ([circle(f"c{k}", *c) for k, c in enumerate(circles)]
             + [polygon(f"b{k}", b) for k, b in enumerate(boxes)])
    path = shortest_path(START, GOAL, Airspace(tuple(zones), MARGIN))
    legs = list(zip(path.xy[:-1], path.xy[1:], strict=True))
    for x, y, r in circles:
        assert min(point_segment(np.array([x, y]), a, b) for a, b in legs) >= r + MARGIN - 1e-6
    for box in boxes:
        ring = [np.array(v) for v in box]
        edges = list(zip(ring, ring[1:] + ring[:1], strict=True))
        for a, b in legs:
            assert not any(segments_cross(a, b, c, d) for c, d in edges)
            least = min(min(point_segment(a, c, d), point_segment(b, c, d),
                            point_segment(c, a, b), point_segment(d, a, b)) for c, d in edges)
            assert least >= MARGIN - 1e-6
    assert path.length_m >= L
