"""Where a plane lands: on flat ground it glides at GLIDE_DEG to the height it aims at; aiming
below our ground (the vehicle's terrain puts the ground lower there) it would meet our
ground earlier, so the flat touchdown it needs reaches that much further back."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs_planner.errors import InputError
from gcs_planner.mission.plane_landing import (
    GLIDE_DEG,
    LEAD_RADII,
    ROLLOUT_BEFORE_M,
    plane_approach,
)
from gcs_planner.terrain.dem import Dem, flat_distance_m, local_radii_m
from gcs_planner.vehicles.flight_limits import PlaneFlight

FLIGHT = PlaneFlight(airspeed_m_s=22.0, climb_m_s=5.0, sink_m_s=5.0, loiter_radius_m=80.0,
                     rtl_alt_m=100.0)
LAT0, LON0, STEP = 0.05, 0.0, 0.0001  # north-west post; about 11 m
SITE = (0.025, 0.025)
NORTH_M, _ = local_radii_m(0.025)


def _dem(step_south_m: float | None) -> Dem:
    """Flat ground at 100 m; with ``step_south_m``, ground 20 m higher from that far south
    of the site on (a bank across a landing from the south)."""
    heights = np.full((501, 501), 100.0)
    if step_south_m is not None:
        lat = SITE[0] - math.degrees(step_south_m / NORTH_M)
        heights[round((LAT0 - lat) / STEP):, :] = 120.0
    return Dem(heights, LAT0, LON0, STEP, STEP)


def _heading_north(approach) -> float:
    return approach.heading_deg % 360.0


def test_on_flat_ground_it_glides_at_the_glide_angle_to_our_ground():
    approach = plane_approach(_dem(None), SITE, FLIGHT, required_m=30.0, arriving_deg=0.0)
    assert _heading_north(approach) == 0.0  # the route's own direction, when clear
    assert approach.touchdown == (*SITE, 100.0)
    length = flat_distance_m(*approach.start[:2], *SITE)
    slope = (approach.start[2] - 100.0) / length
    assert math.degrees(math.atan(slope)) == pytest.approx(GLIDE_DEG, abs=0.01)
    lead = flat_distance_m(*approach.circle, *approach.start[:2])
    assert lead == pytest.approx(LEAD_RADII * FLIGHT.loiter_radius_m, rel=1e-3)


def test_aiming_below_our_ground_glides_to_that_height():
    approach = plane_approach(_dem(None), SITE, FLIGHT, required_m=30.0, arriving_deg=0.0,
                              aim_m=95.8)
    assert approach.touchdown == (*SITE, 95.8)
    length = flat_distance_m(*approach.start[:2], *SITE)
    assert approach.start[2] == pytest.approx(95.8 + length * math.tan(math.radians(GLIDE_DEG)),
                                              abs=0.01)


def test_a_bank_before_the_touchdown_window_refuses_only_a_landing_that_aims_low():
    # the bank is 130 m south: outside the 100 m window before the point, but inside it
    # once the plane aims 4.2 m low (it would meet our ground 4.2 / tan 4 deg = 60 m early)
    dem = _dem(130.0)
    assert ROLLOUT_BEFORE_M < 130.0 < ROLLOUT_BEFORE_M + 4.2 / math.tan(math.radians(GLIDE_DEG))
    plain = plane_approach(dem, SITE, FLIGHT, required_m=30.0, arriving_deg=0.0)
    assert plain.touchdown[2] == 100.0
    # from the south it would roll onto the bank: only other headings are flat
    low = plane_approach(dem, SITE, FLIGHT, required_m=30.0, arriving_deg=0.0, aim_m=95.8)
    assert 45.0 <= _heading_north(low) <= 315.0 and low.touchdown[2] == 95.8


def _bowl(floor_radius_m: float) -> Dem:
    """Flat ground at 100 m, with a bank 5 m high all round from ``floor_radius_m`` to
    200 m from the site."""
    rows, cols = np.mgrid[0:501, 0:501]
    _, east = local_radii_m(SITE[0])
    north = (LAT0 - rows * STEP - SITE[0]) * math.pi / 180.0 * NORTH_M
    east_m = (LON0 + cols * STEP - SITE[1]) * math.pi / 180.0 * east
    r = np.hypot(north, east_m)
    bank = (r > floor_radius_m) & (r < 200.0)
    return Dem(np.where(bank, 105.0, 100.0), LAT0, LON0, STEP, STEP)


@pytest.mark.parametrize("aim_m", [95.8, 107.0])  # 60 m early, 100 m late
def test_a_floor_big_enough_for_our_ground_is_too_small_when_it_aims_off_it(aim_m):
    dem = _bowl(130.0)
    assert plane_approach(dem, SITE, FLIGHT, required_m=30.0, arriving_deg=0.0
                          ).touchdown[2] == 100.0
    with pytest.raises(InputError, match="not flat") as err:
        plane_approach(dem, SITE, FLIGHT, required_m=30.0, arriving_deg=0.0, aim_m=aim_m)
    assert err.value.field == "route.goal"
