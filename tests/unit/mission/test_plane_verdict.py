"""The verdict's words for a climb limit derived from a plane's parameters; a copter's stay."""

from __future__ import annotations

from gcs_planner.mission.legs import LegKind, LegReport, judge
from gcs_planner.planning.limits import LimitOrigin, Limits, ParamValue, VehicleParams

SOURCE = VehicleParams("plane", (ParamValue("TECS_CLMB_MAX", 5.0, "m/s"),
                                 ParamValue("AIRSPEED_CRUISE", 22.0, "m/s")))
PLANE = Limits(max_climb_deg=13.136, origins=(LimitOrigin("max_climb_deg", SOURCE),))


def _leg(climb_deg: float, clearance_m: float = 100.0, ground_m: float = 200.0) -> LegReport:
    """Leg 3 from 250 m to 400 m AMSL over 480 m, lowest halfway over ``ground_m``."""
    return LegReport(3, LegKind.ROUTE, 4, 5, 500.0, 480.0, clearance_m, 46.0, -29.9, 0.5,
                     ground_m, 300.0, 250.0, 400.0, False, 0.0, climb_deg)


def test_a_plane_leg_climbing_too_steeply_names_the_limit_and_its_parameters():
    verdict = judge([_leg(21.4)], PLANE)
    assert verdict.fault == ("leg 3 (seq 4->5) climbs 21.4 deg, above the plane's 13.1 deg "
                             "(TECS_CLMB_MAX 5 m/s at AIRSPEED_CRUISE 22 m/s)")


def test_a_copter_leg_keeps_its_words():
    verdict = judge([_leg(50.0)], Limits())
    assert verdict.fault == "leg 3 (seq 4->5): climb angle 50.0 deg exceeds 45 deg"


def test_a_plane_leg_too_low_to_climb_clear_names_the_climb_it_needs():
    # 400 m ground + 30 m clearance, 180 m above the start 240 m ahead: 36.9 deg
    verdict = judge([_leg(10.0, clearance_m=-75.0, ground_m=400.0)], PLANE)
    assert verdict.fault is not None
    assert "keeping 30 m above the terrain needs a climb of 36.9 deg" in verdict.fault
    assert verdict.fault.endswith("above the plane's 13.1 deg (TECS_CLMB_MAX 5 m/s at "
                                  "AIRSPEED_CRUISE 22 m/s)")
    copter = judge([_leg(10.0, clearance_m=-75.0, ground_m=400.0)], Limits())
    assert "clearance -75.00 m is below the required 30 m" in (copter.fault or "")
