"""``[mission] vehicle``: copter by default, a plane planned with ArduPlane's limits."""

from __future__ import annotations

import math

import pytest

from gcs_planner.errors import InputError
from gcs_planner.planning.limits import ParamValue, RequestKey, VehicleParams
from gcs_planner.request import parse_request
from gcs_planner.vehicles.airframes import Airframe

ROUTE = {"start": {"lat": 46.05, "lon": -29.9}, "goal": {"lat": 46.06, "lon": -29.88}}
# TECS_CLMB_MAX over AIRSPEED_CRUISE times TAS_FACTOR (1.193)
PLANE_CLIMB_DEG = math.degrees(math.atan(5.0 / (22.0 * 1.193)))
CLIMB_SOURCE = VehicleParams("plane", (ParamValue("TECS_CLMB_MAX", 5.0, "m/s"),
                                       ParamValue("AIRSPEED_CRUISE", 22.0, "m/s")))


def _request(mission=None, constraints=None):
    data = {"route": ROUTE, "mission": mission or {}, "constraints": constraints or {}}
    return parse_request(data)


def test_the_default_vehicle_is_a_copter_with_the_request_defaults():
    request = _request()
    assert request.airframe is Airframe.COPTER
    assert request.mission.vehicle_type == 2
    assert request.mission.cruise_speed_m_s == 10.0
    assert request.limits.max_climb_deg == 45.0
    assert request.limits.origins == ()
    assert request.limits.source("max_climb_deg") == RequestKey("constraints.max_climb_deg")
    assert request.speed_source == RequestKey("mission.speed_m_s")
    assert _request({"vehicle": "copter"}) == request


def test_a_plane_flies_at_airspeed_cruise_and_climbs_what_tecs_clmb_max_holds_there():
    request = _request({"vehicle": "plane"})
    assert request.airframe is Airframe.PLANE
    assert request.mission.vehicle_type == 1
    assert request.mission.cruise_speed_m_s == 22.0
    assert request.speed_source == VehicleParams(
        "plane", (ParamValue("AIRSPEED_CRUISE", 22.0, "m/s"),))
    assert request.limits.max_climb_deg == pytest.approx(10.7859, abs=1e-4)
    assert request.limits.max_climb_deg == pytest.approx(PLANE_CLIMB_DEG)
    assert request.limits.source("max_climb_deg") == CLIMB_SOURCE
    assert CLIMB_SOURCE.text == "TECS_CLMB_MAX 5 m/s at AIRSPEED_CRUISE 22 m/s"


def test_a_plane_keeps_a_stricter_request_climb_and_its_own_speed():
    request = _request({"vehicle": "plane", "speed_m_s": 18}, {"max_climb_deg": 8})
    assert request.limits.max_climb_deg == 8.0
    assert request.limits.source("max_climb_deg") == RequestKey("constraints.max_climb_deg")
    assert request.mission.cruise_speed_m_s == 18.0
    assert request.speed_source == RequestKey("mission.speed_m_s")
    looser = _request({"vehicle": "plane"}, {"max_climb_deg": 30})
    assert looser.limits.max_climb_deg == pytest.approx(PLANE_CLIMB_DEG)


@pytest.mark.parametrize("value", ["boat", "Plane", 1])
def test_an_unknown_vehicle_is_refused_naming_the_key(value):
    with pytest.raises(InputError) as err:
        _request({"vehicle": value})
    assert err.value.field == "mission.vehicle"
    assert str(err.value).startswith("field 'mission.vehicle': must be ")


def test_a_plane_may_be_given_its_takeoff_heading_and_nothing_else_may():
    route = {"start": {"lat": 46.1, "lon": -29.9, "heading_deg": 64.0},
             "goal": {"lat": 46.11, "lon": -29.91}}
    request = parse_request({"route": route, "mission": {"vehicle": "plane"}})
    assert request.start.heading_deg == 64.0
    with pytest.raises(InputError) as err:  # a copter climbs where it stands
        parse_request({"route": route})
    assert err.value.field == "route.start.heading_deg"
    for where, heading in (("start", 360.0), ("goal", 10.0)):
        bad = {**route, where: {**route[where], "heading_deg": heading}}
        with pytest.raises(InputError) as err:
            parse_request({"route": bad, "mission": {"vehicle": "plane"}})
        assert err.value.field == f"route.{where}.heading_deg"


def test_a_plane_on_another_firmware_than_ardupilot_is_refused_naming_the_key():
    with pytest.raises(InputError) as err:
        parse_request({"route": {"start": {"lat": 46.1, "lon": -29.9},
                                 "goal": {"lat": 46.11, "lon": -29.91}},
                       "mission": {"vehicle": "plane", "firmware": "px4"}})
    assert err.value.field == "mission.firmware" and "ArduPlane only" in err.value.message
