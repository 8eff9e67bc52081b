"""A plane's climb-first cone sees the posts of a projected grid as it sees a lat/lon tile's:
a tower of posts beside the line makes the start climb to clear it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.mission.plane_start import _cone
from gcs_planner.terrain.projected import ProjectedDem

X0, Y0, STEP = 500_000.0, 5_000_000.0, 10.0  # UTM 33N, 10 m posts


def _grid(tower: tuple[int, int] | None) -> ProjectedDem:
    heights = np.zeros((401, 401))
    if tower is not None:
        heights[tower] = 500.0
    return ProjectedDem(heights, X0, Y0, STEP, STEP, "EPSG:32633")


@pytest.mark.parametrize("tower, expect_cone", [((200, 250), True), (None, False)])
def test_a_tower_beside_the_route_lifts_the_start_by_the_cone(tower, expect_cone):
    dem = _grid(tower)
    start = (*dem.post_lat_lon(200, 50), 0.0)
    goal = (*dem.post_lat_lon(200, 350), 0.0)
    start = (float(start[0]), float(start[1]), 0.0)
    goal = (float(goal[0]), float(goal[1]), 0.0)
    floor = _cone(dem, start, start, goal, 200.0, 30.0, 10.0)
    if not expect_cone:
        assert floor == pytest.approx(30.0, abs=1e-6)  # flat ground: the clearance over it
        return
    # the tower is 2000 m along the line from the start (200 posts): 500 + 30 - 2000 tan 10
    expected = 530.0 - 2000.0 * math.tan(math.radians(10.0))
    assert floor == pytest.approx(expected, abs=1.0)
