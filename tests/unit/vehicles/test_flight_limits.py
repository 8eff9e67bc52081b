"""A plane's limits from its profile's parameter defaults (ArduPlane, plane.parm)."""

from __future__ import annotations

import math

import pytest

from gcs_planner.vehicles import ARDUPLANE
from gcs_planner.vehicles.flight_limits import plane_limits


def test_arduplane_climbs_tecs_clmb_max_at_airspeed_cruise_times_tas_factor():
    limits = plane_limits(ARDUPLANE)
    assert (limits.airspeed.name, limits.airspeed.value) == ("AIRSPEED_CRUISE", 22.0)
    assert limits.climb_deg == pytest.approx(math.degrees(math.atan(5.0 / (22.0 * 1.193))))
    assert round(limits.climb_deg, 2) == 10.79
    assert [p.name for p in limits.climb_source.params] == ["TECS_CLMB_MAX", "AIRSPEED_CRUISE"]
