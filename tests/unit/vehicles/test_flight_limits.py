"""A plane's limits from its profile's parameter defaults (ArduPlane, plane.parm)."""

from __future__ import annotations

import math

import pytest

from gcs_planner.vehicles import ARDUPLANE
from gcs_planner.vehicles.flight_limits import plane_limits


def test_arduplane_climbs_asin_of_tecs_clmb_max_over_airspeed_cruise():
    limits = plane_limits(ARDUPLANE)
    assert (limits.airspeed.name, limits.airspeed.value) == ("AIRSPEED_CRUISE", 22.0)
    assert limits.climb_deg == pytest.approx(math.degrees(math.asin(5.0 / 22.0)))
    assert round(limits.climb_deg, 2) == 13.14
    assert [p.name for p in limits.climb_source.params] == ["TECS_CLMB_MAX", "AIRSPEED_CRUISE"]
