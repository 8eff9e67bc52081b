"""A plane's survey planned whole on the default tile, checked from its mission items
alone: consecutive lines at least two loiter radii apart, a straight run of the lead-in
before every line's first photo, and the height the plane flies on the lines (ArduPlane's
altitude rule replayed on the items' altitudes every metre) within the tolerance of
``agl_m`` over our DEM; requests it cannot meet are refused naming the key."""

from __future__ import annotations

import numpy as np
import pymap3d
import pytest
from survey_flight import PLANE_AREAS, PLANE_SHELF, camera_lines, plane_survey_request

from gcs_planner.app import PlannerService
from gcs_planner.app.plane_survey import PLANE_LEAD_M
from gcs_planner.errors import InputError
from gcs_planner.mission.commands import NAV_WAYPOINT
from gcs_planner.vehicles.plane_altitude import TECS_TIME_CONSTANT_S, flown_altitudes

LOITER_RADIUS_M = 80.0  # ArduPlane's WP_LOITER_RAD default
GENTLE, SLOPE, CORRIDOR = (PLANE_AREAS[k][0] for k in ("gentle", "slope", "corridor"))


def _request(area, tolerance: float, **route):
    return plane_survey_request(area, tolerance, iterations=60, route=route or None)


@pytest.fixture(scope="module")
def gentle():
    return PlannerService().plan(_request(GENTLE, 4.0))


def _lines(result) -> list[tuple[int, int]]:
    """(camera-on, camera-off) waypoints' item indices (wire seq - 1: home is seq 0)."""
    return [(on - 1, off - 1) for on, off in camera_lines(result)]


def _enu(mission, idx: list[int]) -> np.ndarray:
    home = mission.home
    pts = [mission.items[k] for k in idx]
    e, n, _ = pymap3d.geodetic2enu([p.lat_deg for p in pts], [p.lon_deg for p in pts], 0.0,
                                   home.lat_deg, home.lon_deg, 0.0)
    return np.column_stack([e, n])


def test_consecutive_lines_are_two_loiter_radii_apart(gentle) -> None:
    assert gentle.feasible, gentle.reason
    lines = _lines(gentle)
    assert len(lines) == len(gentle.survey.lines) == 9
    ends = [_enu(gentle.mission, [a, b]) for a, b in lines]
    u = (ends[0][1] - ends[0][0]) / np.linalg.norm(ends[0][1] - ends[0][0])
    across = np.array([-u[1], u[0]])
    offsets = np.array([float(e[0] @ across) for e in ends])
    spacing = np.diff(np.sort(offsets))
    assert spacing == pytest.approx(np.full(8, gentle.survey.spacing_m), abs=1.0)
    assert np.abs(np.diff(offsets)).min() >= 2.0 * LOITER_RADIUS_M - 1.0, offsets
    for a, b in zip(ends[:-1], ends[1:], strict=True):  # each flown against the last
        assert float((a[1] - a[0]) @ (b[1] - b[0])) < 0.0


def test_every_line_is_entered_from_a_straight_lead_in(gentle) -> None:
    mission = gentle.mission
    waypoints = [k for k, item in enumerate(mission.items) if item.command == NAV_WAYPOINT]
    for on, off in _lines(gentle):
        a, b = _enu(mission, [on, off])
        u = (b - a) / np.linalg.norm(b - a)
        before = [k for k in waypoints if k < on][::-1]
        pts = _enu(mission, before)
        back = (pts - a) @ -u
        cross = np.abs((pts - a) @ np.array([-u[1], u[0]]))
        straight = back[np.cumprod(cross < 1.0).astype(bool)]
        assert straight.size and straight.max() >= PLANE_LEAD_M - 1.0, (on, straight)


def test_the_height_flown_on_the_lines_stays_in_the_band(gentle) -> None:
    mission, dem, survey = gentle.mission, gentle.terrain, gentle.survey
    lines = _lines(gentle)
    first = min(k for k, item in enumerate(mission.items)
                if item.command == NAV_WAYPOINT and k >= lines[0][0] - 40)
    run = [k for k in range(first, lines[-1][1] + 1)
           if mission.items[k].command == NAV_WAYPOINT]
    xy = _enu(mission, run)
    s_wp = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    assert {mission.items[k].frame for k in run} == {0}  # MAV_FRAME_GLOBAL: AMSL
    z_wp = np.array([mission.items[k].z for k in run])
    speed = 22.0 * 1.06  # AIRSPEED_CRUISE, as a true airspeed ~580 m up
    lag = TECS_TIME_CONSTANT_S * speed
    worst = 0.0
    for on, off in lines:
        s = np.arange(s_wp[run.index(on)], s_wp[run.index(off)], 1.0)
        y = flown_altitudes(s_wp, z_wp, lag, s)
        e, n = (np.interp(s, s_wp, xy[:, k]) for k in (0, 1))
        lat, lon, _ = pymap3d.enu2geodetic(e, n, 0.0, mission.home.lat_deg,
                                           mission.home.lon_deg, 0.0)
        agl = y - dem.height(lat, lon)
        worst = max(worst, float(np.abs(agl - survey.agl_m).max()))
    assert worst <= 4.0 - 3.0 + 0.5, worst  # the band less the 3 m kept for model error


@pytest.mark.parametrize(("area", "tolerance", "field", "words"), [
    (GENTLE, 3.0, "survey.agl_tolerance_m", "within 3 m"),
    (SLOPE, 6.0, "survey.agl_tolerance_m", "lags its commands"),
])
def test_a_tolerance_the_plane_cannot_hold_is_refused(area, tolerance, field, words) -> None:
    with pytest.raises(InputError) as err:
        PlannerService().plan(_request(area, tolerance))
    assert err.value.field == field and words in err.value.message, str(err.value)


def test_a_plane_survey_without_a_start_is_refused() -> None:
    shelf = {"lat": PLANE_SHELF[0], "lon": PLANE_SHELF[1], "alt_m": 40, "alt_ref": "agl"}
    request = _request(GENTLE, 4.0, goal=shelf)
    with pytest.raises(InputError) as err:
        PlannerService().plan(request)
    assert err.value.field == "route.start", str(err.value)


def test_a_corridor_is_proven_for_the_sway_at_its_sharpest_bend() -> None:
    corridor = CORRIDOR["corridor"]
    request = _request(CORRIDOR, 5.0)
    result = PlannerService().plan(request)
    assert result.feasible, result.reason
    e, n, _ = pymap3d.geodetic2enu([p[0] for p in corridor], [p[1] for p in corridor], 0.0,
                                   corridor[0][0], corridor[0][1], 0.0)
    headings = np.degrees(np.arctan2(np.diff(e), np.diff(n)))
    bend = abs((headings[1] - headings[0] + 180.0) % 360.0 - 180.0)
    assert 45.0 < bend < 60.0
    assert result.survey.cross_track_m == pytest.approx(10.0 + 20.0 * bend / 90.0, abs=0.01)
    assert result.survey.coverage.uncovered_m2 <= 0.01
    lo, hi = result.survey.flown_agl_m
    assert 100.0 - 2.0 <= lo <= hi <= 100.0 + 2.0
