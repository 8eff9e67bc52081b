"""One leg report and one verdict: kinds, the exact lowest point, the judgment, the JSON form.

The ground is flat at 100 m with one ridge post column at 300 m (20.010 E): its bilinear
surface is a tent whose crest is that column, so a level leg across it has its lowest
clearance exactly there, ``alt - 300`` m, and nowhere lower.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gcs_planner.mission import BuildOptions, Finish, Home, build_mission
from gcs_planner.mission.legs import (
    ClearanceLimit,
    LegKind,
    LegStatus,
    VerdictStatus,
    judge,
    path_legs,
)
from gcs_planner.mission.track import mission_clearance, mission_legs
from gcs_planner.planning.limits import Limits
from gcs_planner.terrain.clearance import leg_clearance
from gcs_planner.terrain.dem import Dem

STEP = 0.001
RIDGE_LON = 20.010
LAT = 10.005
WEST, EAST = 20.002, 20.018  # the crest lies half way
HOME = Home.from_deg(LAT, WEST, 100.0)

PLAN_KEYS = {"leg", "from_seq", "to_seq", "kind", "length_m", "min_clearance_m", "min_lat",
             "min_lon", "max_agl_m", "climb_deg", "turn_deg", "unknown"}
CHECK_KEYS = {"leg", "from_seq", "to_seq", "min_clearance_m", "at_lat", "at_lon",
              "at_fraction", "max_agl_m", "length_m", "terminal", "jump", "status"}


def ridge() -> Dem:
    heights = np.full((11, 21), 100.0)
    heights[:, 10] = 300.0  # the column at lon0 + 10 * STEP = 20.010
    return Dem(heights, lat0=10.01, lon0=20.0, dlat=STEP, dlon=STEP, source="tent.npz")


def out_and_home(alt_m: float):
    """Takeoff to 200 m over home, level east across the crest at ``alt_m``, RTL home."""
    nodes = np.array([[LAT, WEST, alt_m], [LAT, EAST, alt_m]])
    return build_mission(nodes, HOME, BuildOptions(takeoff_alt_m=100.0, finish=Finish.RTL))


def test_a_mission_leg_across_the_crest_is_lowest_exactly_on_it():
    legs = mission_legs(out_and_home(250.0), ridge())
    assert [leg.kind for leg in legs] == [LegKind.TAKEOFF, LegKind.ROUTE, LegKind.RETURN]
    assert [(leg.from_seq, leg.to_seq) for leg in legs] == [(1, 3), (3, 4), (4, 5)]
    takeoff, out, back = legs
    assert takeoff.terminal and takeoff.min_clearance_m == pytest.approx(100.0, abs=1e-9)
    for leg in (out, back):
        assert leg.min_clearance_m == pytest.approx(-50.0, abs=1e-9)
        assert (leg.min_lat, leg.min_lon) == pytest.approx((LAT, RIDGE_LON), abs=1e-9)
        assert leg.min_fraction == pytest.approx(0.5, abs=1e-9)
        assert leg.min_along_m == pytest.approx(0.5 * leg.horizontal_m, abs=1e-6)
        assert leg.ground_m == pytest.approx(300.0, abs=1e-9)
        assert leg.max_agl_m == pytest.approx(150.0, abs=1e-9)  # over the flat ground
        assert leg.climb_deg == 0.0 and leg.turn_deg == 0.0
    # 0.016 deg of longitude at 10 N: about 1753 m
    assert out.horizontal_m == pytest.approx(0.016 * 111_320 * math.cos(math.radians(LAT)),
                                             rel=5e-3)


def test_the_verdict_names_the_offending_legs_and_the_lowest():
    verdict = judge(mission_legs(out_and_home(250.0), ridge()), ClearanceLimit(30.0))
    assert verdict.status is VerdictStatus.UNSAFE and not verdict.feasible
    assert [leg.index for leg in verdict.offending] == [1, 2]
    assert verdict.lowest is not None and verdict.lowest.index == 1
    assert verdict.min_clearance_m == pytest.approx(-50.0, abs=1e-9)
    assert [leg.status(30.0) for leg in verdict.legs] == [LegStatus.VERTICAL, LegStatus.LOW,
                                                          LegStatus.LOW]
    assert verdict.reason == (f"leg 1 (seq 3->4) near ({LAT:.7f}, {RIDGE_LON:.7f}): clearance "
                              "-50.00 m is below the required 30 m")
    safe = judge(mission_legs(out_and_home(400.0), ridge()), ClearanceLimit(30.0, 16.0))
    assert safe.status is VerdictStatus.SAFE and safe.reason == "ok" and not safe.offending
    assert safe.min_clearance_m == pytest.approx(100.0, abs=1e-9) and safe.required_m == 46.0


def test_the_verdict_agrees_with_the_clearance_arrays():
    mission, dem = out_and_home(250.0), ridge()
    _, clearance = mission_clearance(mission, dem)
    assert clearance is not None
    verdict = judge(mission_legs(mission, dem), ClearanceLimit(30.0))
    bad = clearance.violations(30.0)
    assert [leg.index for leg in verdict.offending] == list(np.flatnonzero(bad))
    assert verdict.min_clearance_m == clearance.min_clearance
    assert verdict.lowest is not None and verdict.lowest.index == clearance.lowest_leg


def test_the_one_json_form_carries_both_schemas_with_real_values():
    verdict = judge(mission_legs(out_and_home(250.0), ridge()), ClearanceLimit(30.0))
    data = json.loads(json.dumps(verdict.to_json(), allow_nan=False))  # plain JSON
    assert data["verdict"] == "unsafe" and data["feasible"] is False
    assert (data["required_clearance_m"], data["clearance_m"], data["vertical_error_m"]) == (
        30.0, 30.0, 0.0)
    assert data["min_clearance_m"] == pytest.approx(-50.0, abs=1e-9)
    assert data["lowest_leg"] == 1
    assert [row["leg"] for row in data["offending_legs"]] == [1, 2]
    rows = data["legs"]
    for row in rows:
        assert PLAN_KEYS | CHECK_KEYS <= set(row)
    takeoff, out, back = rows
    assert (takeoff["kind"], takeoff["terminal"], takeoff["status"]) == ("takeoff", True,
                                                                          "VERTICAL")
    assert (takeoff["required_clearance_m"], takeoff["ok"]) == (0.0, True)
    assert (out["kind"], out["from_seq"], out["to_seq"], out["jump"]) == ("route", 3, 4, False)
    assert (back["kind"], back["status"], back["ok"]) == ("return", "LOW", False)
    assert out["min_clearance_m"] == pytest.approx(-50.0, abs=1e-9)
    assert out["min_lat"] == out["at_lat"] == pytest.approx(LAT, abs=1e-9)
    assert out["min_lon"] == out["at_lon"] == pytest.approx(RIDGE_LON, abs=1e-9)
    assert out["at_fraction"] == pytest.approx(0.5, abs=1e-9)
    assert out["at_distance_m"] == pytest.approx(0.5 * out["horizontal_m"], abs=1e-6)
    assert (out["ground_m"], out["max_agl_m"], out["max_amsl_m"]) == pytest.approx(
        (300.0, 150.0, 250.0), abs=1e-9)


def test_unknown_ground_is_null_in_json_and_never_ok():
    dem = ridge()
    heights = dem.heights.copy()
    heights[:, 14:] = np.nan
    void = Dem(heights, lat0=dem.lat0, lon0=dem.lon0, dlat=STEP, dlon=STEP, source="void")
    points = np.array([[LAT, WEST, 400.0], [LAT, 20.025, 400.0]])  # ends past the DEM
    verdict = judge(path_legs(points, leg_clearance(points, void)), ClearanceLimit(30.0))
    (row,) = verdict.to_json()["legs"]
    assert row["unknown"] is True and row["status"] == "NO DATA" and row["ok"] is False
    assert row["min_clearance_m"] == pytest.approx(100.0, abs=1e-9)  # over the known part
    assert "crosses a DEM void or leaves the DEM" in verdict.reason
    off = np.array([[LAT, 21.5, 400.0], [LAT, 21.6, 400.0]])
    (row,) = judge(path_legs(off, leg_clearance(off, void)), ClearanceLimit(30.0)).legs_json()
    assert row["min_clearance_m"] is None and row["at_lat"] is None and row["max_agl_m"] is None


def test_planner_limits_are_judged_after_the_clearance():
    legs = mission_legs(out_and_home(400.0), ridge())
    verdict = judge(legs, Limits(30.0, ceiling_agl_m=250.0))
    assert verdict.status is VerdictStatus.UNSAFE and not verdict.offending
    # the takeoff climb counts too: it reaches 300 m above the flat ground first
    assert verdict.reason == ("takeoff leg 0 (seq 1->3): height above ground 300.0 m exceeds "
                              "250 m")
    ceiling = judge(legs, Limits(30.0, ceiling_amsl_m=350.0))
    assert ceiling.reason == ("takeoff leg 0 (seq 1->3): 400.00 m AMSL is above the ceiling "
                              "350 m")


def test_no_legs_is_its_own_verdict():
    verdict = judge((), ClearanceLimit(30.0))
    assert verdict.status is VerdictStatus.NO_LEGS and verdict.feasible
    data = verdict.to_json()
    assert (data["verdict"], data["legs"], data["offending_legs"], data["min_clearance_m"]) == (
        "no legs", [], [], None)


# --- the planner's path, judged by the same verdict ---------------------------------------

PATH_LIMITS = Limits(clearance_m=30.0, max_turn_deg=60.0, max_climb_deg=45.0)


def planned(alts, dem=None):
    """Legs of a planned path along a parallel over the planning tests' ridge (``path_legs``
    of ``segment_geometry``, numbered by node)."""
    from route_samples import ridge_dem

    from gcs_planner.geo import RouteFrame, geodetic_to_route
    from gcs_planner.planning.report import segment_geometry

    dem = ridge_dem() if dem is None else dem
    geodetic = np.column_stack([(10.0,) * 3, (20.035, 20.05, 20.065), alts]).astype(float)
    frame = RouteFrame.from_endpoints(10.0, 20.035, 10.0, 20.065)
    route = np.column_stack(geodetic_to_route(*geodetic.T, frame))
    turns, climbs, clear = segment_geometry(route, geodetic, dem)
    return path_legs(geodetic, clear, turn_deg=turns, climb_deg=climbs)


def test_a_high_planned_path_is_ok_and_its_legs_are_route_legs_by_node():
    legs = planned([700.0, 700.0, 700.0])
    verdict = judge(legs, PATH_LIMITS)
    assert verdict.feasible and verdict.reason == "ok"
    assert all(leg.kind is LegKind.ROUTE for leg in legs)
    assert [(leg.from_seq, leg.to_seq) for leg in legs] == [(0, 1), (1, 2)]
    assert legs[0].max_agl_m > legs[0].min_clearance_m


def test_a_planned_path_through_the_ridge_is_infeasible_and_says_where():
    verdict = judge(planned([200.0, 300.0, 200.0]), PATH_LIMITS)
    assert not verdict.feasible
    assert "clearance" in verdict.reason and "below the required 30 m" in verdict.reason
    assert "leg 0 (seq 0->1)" in verdict.reason


def test_a_planned_steep_climb_and_the_ceilings_are_reported():
    legs = planned([700.0, 2900.0, 700.0])
    assert "climb angle" in judge(legs, Limits(30.0, 60.0, 45.0)).reason
    assert "above the ceiling 2000 m" in judge(
        legs, Limits(30.0, 60.0, 89.0, ceiling_amsl_m=2000.0)).reason
    assert "height above ground" in judge(
        legs, Limits(30.0, 60.0, 89.0, ceiling_agl_m=1000.0)).reason


def test_a_planned_leg_over_a_void_is_never_ok():
    from route_samples import ridge_dem

    dem = ridge_dem(voids=((slice(58, 62), slice(58, 62)),))
    verdict = judge(planned([900.0, 900.0, 900.0], dem), PATH_LIMITS)
    assert not verdict.feasible and "void" in verdict.reason


def test_the_dem_vertical_error_is_added_to_the_required_clearance():
    legs = planned([700.0, 700.0, 700.0])
    low = min(leg.min_clearance_m for leg in legs)
    assert judge(legs, Limits(low - 1.0, 60.0, 45.0)).feasible
    verdict = judge(legs, Limits(low - 1.0, 60.0, 45.0, vertical_error_m=2.0))
    assert not verdict.feasible and "m DEM error" in verdict.reason


def test_a_vertical_first_leg_of_a_path_is_a_takeoff_that_must_stay_above_ground():
    from route_samples import ridge_dem

    dem = ridge_dem()
    ground = float(dem.height(10.0, 20.035))
    points = np.array([(10.0, 20.035, ground - 0.5), (10.0, 20.035, ground + 700.0),
                       (10.0, 20.065, ground + 700.0)])
    legs = path_legs(points, leg_clearance(points, dem))
    assert [leg.kind for leg in legs] == [LegKind.TAKEOFF, LegKind.ROUTE]
    assert "takeoff leg is 0.50 m below ground" in judge(legs, PATH_LIMITS).reason
    points[0, 2] = ground + 5.0
    assert judge(path_legs(points, leg_clearance(points, dem)), PATH_LIMITS).feasible
