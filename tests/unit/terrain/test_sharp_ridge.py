"""Regression: a one-post-wide ridge that the old half-post sampler let the optimizer cut.

The planner used to judge legs at points half a DEM post apart and its optimizer lowered the
path until it touched the clearance exactly there, so a knife-edge crest between two samples
was never seen (exported legs 17 m over a ridge planned for 30 m). Planned through the
library and through ``gcs-planner plan``, the exported mission must clear it exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

from gcs_planner.cli import main
from gcs_planner.mission.files import load_mission
from gcs_planner.mission.legs import judge, planned_legs
from gcs_planner.mission.track import flight_track, mission_clearance
from gcs_planner.planning.limits import Limits
from gcs_planner.planning.planner import plan_route
from gcs_planner.planning.route import Endpoint, RouteRequest
from gcs_planner.terrain.clearance import leg_clearance, sample_legs
from gcs_planner.terrain.dem import Dem
from gcs_planner.terrain.io import load_dem

STEP = 1.0 / 1200.0  # SRTM3 posts, ~91 m x 82 m at 25 N
CLEARANCE_M = 30.0


def knife_ridge() -> Dem:
    """A 200 m plain with knife-edge ridges (120 m high, one post wide) every 15 posts,
    running NNE so that a route meets them between posts."""
    n = 121
    rows, cols = np.mgrid[0:n, 0:n]
    crest = ((cols + rows // 4) % 15) == 7
    h = np.where(crest, 320.0, 200.0)
    return Dem(h, lat0=25.1, lon0=30.0, dlat=STEP, dlon=STEP, source="knife.npz",
               vertical_datum="EGM96 (EPSG:5773)")


START, GOAL = Endpoint(25.03, 30.012), Endpoint(25.045, 30.085)


def _dense_min(points: np.ndarray, dem: Dem) -> float:
    """Lowest clearance of ``points``' legs sampled every 25 cm: an independent check."""
    s = sample_legs(points, step_m=0.25)
    return float((s.alt_amsl_m - dem.height(s.lat, s.lon)).min())


def test_library_plan_clears_the_knife_edges_exactly():
    dem = knife_ridge()
    plan = plan_route(RouteRequest(START, GOAL, dem, Limits(CLEARANCE_M)),
                      rng=np.random.default_rng(3))
    verdict = judge(planned_legs(plan), plan.limits)
    assert verdict.feasible, verdict.reason
    assert plan.min_clearance_m >= CLEARANCE_M
    assert _dense_min(plan.geodetic, dem) >= CLEARANCE_M  # the old planner: 12.4 m


def test_cli_plan_exports_a_mission_that_clears_the_knife_edges(tmp_path):
    dem_path = tmp_path / "knife.npz"
    dem = knife_ridge()
    np.savez(dem_path, heights=dem.heights, lat0=dem.lat0, lon0=dem.lon0, dlat=dem.dlat,
             dlon=dem.dlon)
    request = tmp_path / "knife.toml"
    request.write_text(
        f"[route]\nstart = {{ lat = {START.lat}, lon = {START.lon} }}\n"
        f"goal = {{ lat = {GOAL.lat}, lon = {GOAL.lon} }}\n"
        f'[terrain]\ndem = "knife.npz"\n[constraints]\nclearance_m = {CLEARANCE_M}\n')
    out = tmp_path / "knife.waypoints"
    assert main(["--quiet", "plan", str(request), "--out", str(out)]) == 0
    mission = load_mission(out)
    terrain = load_dem(dem_path)
    _, clear = mission_clearance(mission, terrain)
    assert not clear.violations(CLEARANCE_M).any()
    assert clear.min_clearance >= CLEARANCE_M
    points = np.array([(p.lat_deg, p.lon_deg, p.alt_amsl_m)
                       for p in flight_track(mission, terrain)])
    assert _dense_min(points[1:], terrain) >= CLEARANCE_M  # after the takeoff climb; old: 18.8 m
    assert main(["--quiet", "check", str(out), "--dem", str(dem_path), "--clearance",
                 str(CLEARANCE_M)]) == 0


@pytest.mark.parametrize("offset", [0.3, 0.5, 0.7])
def test_a_crest_between_samples_is_seen_by_the_exact_check(offset):
    dem = knife_ridge()
    lat = 25.1 - 60 * STEP  # row 60: crest posts at columns 7 - 15 + 15k
    # a level leg whose half-post samples straddle a crest post
    lon_a = 30.0 + (offset + 1) * STEP
    points = np.array([(lat, lon_a, 350.0), (lat, lon_a + 20 * STEP, 350.0)])
    exact = leg_clearance(points, dem).min_clearance_m[0]
    assert exact == pytest.approx(30.0, abs=1e-9)
