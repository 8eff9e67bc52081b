"""A plane's plan is judged again with the vehicle's own parameters and heading before
anything is sent: a slower climb (TECS_CLMB_MAX) or a plane lined up into the hillside is
refused naming the leg, the limit and the parameters; the defaults and the planned heading
pass."""

from __future__ import annotations

import pytest

from gcs_planner.app import PlannerService
from gcs_planner.app.plane_checks import judge_on_vehicle
from gcs_planner.request import parse_request

DEFAULTS = {"AIRSPEED_CRUISE": 22.0, "TECS_CLMB_MAX": 5.0, "TECS_SINK_MAX": 5.0,
            "WP_LOITER_RAD": 80.0, "RTL_ALTITUDE": 100.0, "ROLL_LIMIT_DEG": 65.0,
            "ALT_SLOPE_MIN": 15.0}


@pytest.fixture(scope="module")
def valley():
    """A plane up a valley of the default tile, climbing first on a circle."""
    return PlannerService().plan(parse_request({
        "route": {"start": {"lat": 46.117, "lon": -29.93373, "alt_m": 40},
                  "goal": {"lat": 46.11256, "lon": -29.91541, "alt_m": 60}},
        "planner": {"seed": 1}, "mission": {"vehicle": "plane"}}))


def test_the_plan_holds_with_the_defaults_and_the_planned_heading(valley):
    assert valley.feasible, valley.reason
    assert judge_on_vehicle(valley, DEFAULTS, valley.mission.takeoff_heading_deg) is None
    assert judge_on_vehicle(valley, DEFAULTS, None) is None


def test_a_slower_climbing_vehicle_is_refused_naming_its_parameters(valley):
    why = judge_on_vehicle(valley, {**DEFAULTS, "TECS_CLMB_MAX": 1.0}, None)
    assert why is not None
    assert why.startswith("with the vehicle's parameters (AIRSPEED_CRUISE 22, TECS_CLMB_MAX 1,")
    assert "ROLL_LIMIT_DEG 65" in why
    assert "leg" in why and "TECS_CLMB_MAX 1 m/s at AIRSPEED_CRUISE 22 m/s" in why


def test_a_plane_lined_up_into_the_hill_is_refused_and_told_where_to_point(valley):
    planned = valley.mission.takeoff_heading_deg
    verdicts = {h: judge_on_vehicle(valley, DEFAULTS, (planned + h) % 360)
                for h in range(0, 360, 30)}
    assert verdicts[0] is None
    refused = [why for why in verdicts.values() if why is not None]
    assert refused, "some heading on this slope must climb out into the ground"
    assert all(f"the plan's takeoff heading is {planned:.0f} deg: line it up" in why
               for why in refused)


def test_a_plane_that_cannot_turn_its_circles_is_refused(valley):
    # ROLL_LIMIT_DEG 5: at 26.2 m/s the tightest circle is 803 m, wider than the 80 m ones
    why = judge_on_vehicle(valley, {**DEFAULTS, "ROLL_LIMIT_DEG": 5.0}, None)
    assert why is not None and "tighter than the plane turns (803 m at ROLL_LIMIT_DEG 5" in why
