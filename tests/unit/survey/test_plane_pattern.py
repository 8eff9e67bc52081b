"""A plane's survey pattern: the order of its lines keeps its turns at least two loiter
radii wide while it can, every line is flown once and each the other way from the last;
footprints shrunk by the plane's cross-track error still prove what they cover."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from gcs_planner.survey.camera import Camera
from gcs_planner.survey.coverage import Photos, coverage, footprints
from gcs_planner.survey.lines import Line
from gcs_planner.survey.plane_pattern import lateral_offsets, plane_order


def side_by_side(count: int, spacing: float, length: float = 400.0) -> list[Line]:
    """``count`` north-going lines ``spacing`` apart eastwards, as survey_lines gives them
    (alternating directions)."""
    lines = []
    for k in range(count):
        x = k * spacing
        line = Line(((x, 0.0), (x, length)), (x, -150.0), (x, length + 150.0), 17)
        lines.append(line if k % 2 == 0 else line.reversed())
    return lines


@pytest.mark.parametrize(("count", "spacing", "gap"), [(12, 30.0, 160.0), (9, 55.0, 160.0),
                                                       (7, 25.0, 100.0), (3, 100.0, 160.0)])
def test_each_turn_is_as_wide_as_the_gap_unless_no_line_left_is(count: int, spacing: float,
                                                                gap: float) -> None:
    lines = side_by_side(count, spacing)
    order = plane_order(lines, gap)
    xs = [line.start[0] for line in order]
    assert sorted(xs) == pytest.approx([k * spacing for k in range(count)])
    for k, (a, b) in enumerate(zip(order[:-1], order[1:], strict=True)):
        up_a = a.end[1] > a.start[1]
        assert up_a != (b.end[1] > b.start[1]), f"turn {k} is not a U-turn"
        if abs(b.start[0] - a.start[0]) < gap - 1e-6:
            unflown = set(xs[k + 1:])
            assert all(abs(x - a.start[0]) < gap for x in unflown), (k, xs)


def test_wide_lines_are_flown_side_by_side() -> None:
    lines = side_by_side(6, 200.0)
    order = plane_order(lines, 160.0)
    assert [line.start[0] for line in order] == pytest.approx([0, 200, 400, 600, 800, 1000])


def test_lateral_offsets_are_across_the_first_line() -> None:
    angle = np.radians(30.0)
    u, across = np.array([np.sin(angle), np.cos(angle)]), np.array([np.cos(angle), -np.sin(angle)])
    lines = [Line((tuple(k * 40.0 * across), tuple(k * 40.0 * across + 300 * u)),
                  (0.0, 0.0), (0.0, 0.0), 5) for k in range(4)]
    assert np.abs(lateral_offsets(lines)) == pytest.approx([0, 40, 80, 120])


def test_a_margin_shrinks_each_footprint_on_every_side() -> None:
    camera = Camera(13.2, 8.8, 8.8, 5472, 3648)
    across, along = camera.footprint_m(100.0)
    photos = Photos(np.array([[0.0, 0.0]]), np.array([100.0]), np.array([0]),
                    np.array([[0.0, 1.0]]))
    full, = footprints(photos, camera)
    shrunk, = footprints(photos, camera, 15.0)
    assert full.area == pytest.approx(across * along)
    assert shrunk.area == pytest.approx((across - 30.0) * (along - 30.0))
    assert shrunk.buffer(15.0, join_style="mitre").symmetric_difference(full).area < 1e-6
    # a square just inside the full footprint is covered, not once it is shrunk
    square = shapely.box(-across / 2 + 1, -along / 2 + 1, across / 2 - 1, along / 2 - 1)
    assert coverage(square, photos, camera).uncovered_m2 == pytest.approx(0.0)
    left = coverage(square, photos, camera, 15.0).uncovered_m2
    assert left == pytest.approx(square.area - (across - 30.0) * (along - 30.0))


def test_photos_that_may_fly_lower_are_proven_with_their_smaller_footprints() -> None:
    camera = Camera(13.2, 8.8, 8.8, 5472, 3648)
    photos = Photos(np.array([[0.0, 0.0]]), np.array([100.0]), np.array([0]),
                    np.array([[0.0, 1.0]]))
    across, along = camera.footprint_m(100.0)
    square = shapely.box(-across / 2 + 1, -along / 2 + 1, across / 2 - 1, along / 2 - 1)
    low_across, low_along = camera.footprint_m(93.0)
    proven = coverage(square, photos, camera, lowest_m=93.0)
    assert proven.uncovered_m2 == pytest.approx(square.area - low_across * low_along)
    assert proven.gsd_min_cm == pytest.approx(camera.gsd_cm(100.0))  # as planned
    assert coverage(square, photos, camera, lowest_m=120.0).uncovered_m2 == pytest.approx(0.0)
