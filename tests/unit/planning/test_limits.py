"""One set of limits: one range table, errors naming the request key."""

import pytest

from gcs_planner.errors import InputError
from gcs_planner.planning.limits import LIMIT_RANGES, PAPER_LIMITS, Limits


def test_defaults_are_the_dem_defaults_and_the_paper_has_its_own():
    assert Limits() == Limits(30.0, 60.0, 45.0, None, None, 0.0)
    assert (PAPER_LIMITS.clearance_m, PAPER_LIMITS.ceiling_amsl_m) == (5.0, 200.0)
    assert Limits(30.0, vertical_error_m=16.0).required_m == 46.0


@pytest.mark.parametrize("field, value, message", [
    ("clearance_m", -1.0, "must be >= 0, got -1"),
    ("max_turn_deg", 0.0, r"must be in \(0, 180\], got 0"),
    ("max_climb_deg", 90.0, r"must be in \(0, 89\], got 90"),
    ("ceiling_agl_m", 0.0, "must be > 0, got 0"),
    ("ceiling_amsl_m", float("nan"), "must be a finite number, got nan"),
    ("vertical_error_m", 501.0, r"must be in \[0, 500\], got 501"),
])
def test_values_outside_the_range_table_name_the_request_key(field, value, message):
    with pytest.raises(InputError, match=message) as info:
        Limits(**{field: value})
    assert info.value.field == LIMIT_RANGES[field][0]


def test_the_edges_of_the_ranges_are_allowed():
    Limits(clearance_m=0.0, max_turn_deg=180.0, max_climb_deg=89.0, vertical_error_m=500.0,
           ceiling_amsl_m=-10.0)
