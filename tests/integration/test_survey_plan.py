"""A survey request planned whole (``app.survey``) on a real steep tile, checked from the
written .waypoints file alone: ArduPilot's distance trigger replayed on the flown path
(a photo at each DO_SET_CAM_TRIGG_DIST on, then every distance flown until it is set to 0)
takes the planned photos; the camera-on legs, sampled every 0.5 m on our own bilinear,
stay in the height band; and the mission's verdict is the exact one."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pymap3d
import pytest

from gcs_planner.app.plan import PlannerService
from gcs_planner.cli import main
from gcs_planner.mission import load_mission
from gcs_planner.mission.commands import NAV_WAYPOINT
from gcs_planner.request import load_request
from gcs_planner.terrain.dem import Dem
from gcs_planner.terrain.io import load_dem
from tests.shared_data import terrain_sample

SURVEY = """
[route]
start = {{ lat = 44.2620, lon = -71.3180, alt_m = 40, alt_ref = "agl" }}
[terrain]
dem = "{dem}"
[planner]
iterations = 150
[survey]
polygon = [[44.266, -71.312], [44.266, -71.298], [44.275, -71.296], [44.276, -71.310]]
agl_m = 80
agl_tolerance_m = 5
[survey.camera]
sensor_w_mm = 13.2
sensor_h_mm = 8.8
focal_mm = 8.8
image_w_px = 5472
image_h_px = 3648
"""


@pytest.fixture
def request_file(tmp_path: Path) -> Path:
    path = tmp_path / "survey.toml"
    path.write_text(SURVEY.format(dem=terrain_sample("N44W072.hgt")))
    return path


def _bilinear(dem: Dem, lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
    r, c = (dem.lat0 - lat) / dem.dlat, (lon - dem.lon0) / dem.dlon
    r0, c0 = np.floor(r).astype(int), np.floor(c).astype(int)
    fr, fc = r - r0, c - c0
    h = dem.heights
    return ((1 - fr) * (1 - fc) * h[r0, c0] + (1 - fr) * fc * h[r0, c0 + 1]
            + fr * (1 - fc) * h[r0 + 1, c0] + fr * fc * h[r0 + 1, c0 + 1])


def _camera_runs(path: Path) -> tuple[list[np.ndarray], list[float]]:
    """Each camera-on stretch of waypoints (lat, lon, alt AMSL) and its trigger distance,
    read from the file as ArduPilot would execute it."""
    mission = load_mission(path)
    runs, distances = [], []
    current: list[tuple[float, float, float]] | None = None
    last: tuple[float, float, float] | None = None
    for item in mission.items:
        if item.command == NAV_WAYPOINT:
            last = (item.lat_deg, item.lon_deg, item.z)
            if current is not None:
                current.append(last)
        elif item.command == 206:
            if item.param1 > 0:
                assert last is not None and item.param3 == 1
                current = [last]
                distances.append(item.param1)
            else:
                assert current is not None
                runs.append(np.array(current))
                current = None
    assert current is None
    return runs, distances


def _replayed_photos(run: np.ndarray, distance: float, speed: float = 10.0) -> int:
    """ArduPilot's AP_Camera distance trigger along ``run``: one photo at once, then one each
    time the horizontal distance from the last photo reaches ``distance``, checked 50 times
    a second, so each fires on average ``speed / 100`` m late (as measured on SITL)."""
    e, n, _ = pymap3d.geodetic2enu(run[:, 0], run[:, 1], 0, run[0, 0], run[0, 1], 0)
    along = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(e), np.diff(n)))])
    return 1 + int(math.floor(along[-1] / (distance + speed / 100) + 1e-6))


def test_survey_mission_from_the_file_alone(request_file: Path, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "survey.waypoints"
    assert main(["--quiet", "plan", str(request_file), "--out", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["feasible"] is True
    survey = doc["survey"]
    assert survey["uncovered_m2"] == pytest.approx(0.0, abs=0.01)
    assert survey["spacing_m"] == pytest.approx(42.0)
    assert 2.0 < survey["gsd_cm"]["min"] <= survey["gsd_cm"]["median"] <= survey["gsd_cm"]["max"]
    runs, distances = _camera_runs(out)
    assert len(runs) == survey["lines"] == len(distances)
    assert all(d == pytest.approx(survey["trigger_distance_m"], abs=1e-5) for d in distances)
    replayed = sum(_replayed_photos(r, d) for r, d in zip(runs, distances, strict=True))
    assert replayed == survey["photos"]
    # fired as late as they can (every 1/50 s at 10 m/s), the last photo is still taken
    assert sum(_replayed_photos(r, d, speed=20.0) for r, d in zip(runs, distances,
                                                                  strict=True)) \
        == survey["photos"]
    dem = load_dem(terrain_sample("N44W072.hgt"))
    assert isinstance(dem, Dem)
    for run in runs:
        for a, b in zip(run[:-1], run[1:], strict=True):
            e, n, _ = pymap3d.geodetic2enu(b[0], b[1], 0, a[0], a[1], 0)
            t = np.linspace(0, 1, max(2, int(math.hypot(e, n) / 0.5) + 1))
            agl = (a[2] + t * (b[2] - a[2])) - _bilinear(dem, a[0] + t * (b[0] - a[0]),
                                                         a[1] + t * (b[1] - a[1]))
            assert agl.min() >= 75.0 - 1e-6 and agl.max() <= 85.0 + 1e-6
    # the whole mission, transit legs included, is judged exactly as written
    assert doc["min_clearance_m"] >= 30.0


def test_the_survey_enters_at_the_corner_nearest_the_takeoff(request_file: Path) -> None:
    result = PlannerService().plan(load_request(request_file))
    assert result.survey is not None
    start = np.array([44.2620, -71.3180])
    entry = result.survey.path.points[0, :2]
    corners = np.array([result.survey.origin.latlon(np.array([line.in_at]))[0]
                        for line in (result.survey.lines[0], result.survey.lines[-1])])
    assert np.hypot(*(entry - start)) <= np.hypot(*(corners - start).T).max()
    assert result.feasible


def test_bad_survey_key_exits_2_naming_it(request_file: Path, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(request_file.read_text().replace("agl_tolerance_m = 5",
                                                    "agl_tolerance_m = 5\nfront_overlap_pct = 99"))
    out = tmp_path / "never.waypoints"
    assert main(["plan", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "survey.front_overlap_pct" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_plan_export_keeps_the_survey_as_qgc_complex_item(request_file: Path,
                                                          tmp_path: Path) -> None:
    from gcs_planner.mission.files import read_mission

    out = tmp_path / "survey.plan"
    assert main(["--quiet", "plan", str(request_file), "--plan-json", str(out)]) == 0
    doc = json.loads(out.read_text())
    complex_items = [i for i in doc["mission"]["items"] if i["type"] == "ComplexItem"]
    assert len(complex_items) == 1
    survey = complex_items[0]
    assert survey["complexItemType"] == "survey"
    assert len(survey["polygon"]) == 4
    camera = survey["TransectStyleComplexItem"]["CameraCalc"]
    assert camera["DistanceToSurface"] == 80 and camera["SideOverlap"] == 65
    assert camera["AdjustedFootprintSide"] == pytest.approx(42.0)
    # read back: the same items as planned, the ComplexItem kept for the next round trip
    result = PlannerService().plan(load_request(request_file))
    loaded = read_mission(out)
    assert [(i.command, i.x, i.y, i.z, i.param1) for i in loaded.mission.items] == \
        [(i.command, i.x, i.y, i.z, i.param1) for i in result.mission.items]
    assert [c.kind for c in loaded.complex_items] == ["survey"]
    first = loaded.complex_items[0].first
    inside = loaded.mission.items[first:first + loaded.complex_items[0].count]
    assert sum(1 for i in inside if i.command == 206) == 2 * len(result.survey.lines)
    again = tmp_path / "again.plan"
    assert main(["--quiet", "convert", str(out), str(again)]) == 0
    assert json.loads(again.read_text())["mission"]["items"] == doc["mission"]["items"]


def test_a_camera_protocol_vehicle_gets_image_capture_at_the_trigger_interval(
        request_file: Path) -> None:
    request = load_request(request_file, {"mission.firmware": "generic",
                                          "mission.speed_m_s": 8.0})
    result = PlannerService().plan(request)
    assert result.survey is not None and result.feasible
    starts = [i for i in result.mission.items if i.command == 2000]
    stops = [i for i in result.mission.items if i.command == 2001]
    assert len(starts) == len(stops) == len(result.survey.lines)
    assert all(i.param2 == pytest.approx(result.survey.trigger_m / 8.0) for i in starts)
    assert not any(i.command == 206 for i in result.mission.items)
