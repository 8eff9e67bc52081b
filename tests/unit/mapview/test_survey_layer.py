"""A survey's map page: its data block draws the footprints the camera formula gives at each
photo's height, the photos on the camera-on stretches of the lines, and the figures of
``plan --json``'s survey block; a route's page carries none of it."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pymap3d
import pytest
import shapely

from gcs_planner.app import PlannerService, load_request
from gcs_planner.app.map import page_html, plan_view
from gcs_planner.app.plan import demo_request_path
from gcs_planner.app.serialize import plan_json

SURVEY_TOML = Path(__file__).resolve().parents[3] / "missions" / "survey.toml"


def embedded(page: str) -> dict:
    found = re.search(r"<script type='application/json' id='map-data'>(.*?)</script>", page,
                      re.DOTALL)
    assert found is not None
    return json.loads(found.group(1).replace("<\\/", "</"))


@pytest.fixture(scope="module")
def planned():
    result = PlannerService().plan(load_request(SURVEY_TOML))
    assert result.survey is not None and result.feasible
    page = page_html(plan_view(result))
    return result, page, embedded(page)


def _enu(survey, lat, lon):
    e, n, _ = pymap3d.geodetic2enu(np.asarray(lat), np.asarray(lon), 0.0, survey.origin.lat,
                                   survey.origin.lon, 0.0)
    return np.column_stack([e, n])


def test_each_footprint_is_the_cameras_rectangle_at_its_photos_height(planned):
    result, _, data = planned
    survey, cam = result.survey, result.survey.spec.camera
    corners = np.array(data["survey"]["footprints"])
    photos = survey.photos
    assert corners.shape == (len(photos.xy), 8) and len(photos.xy) == 305
    # QGC's CameraCalc: GSD from the sensor's width; image width across the track
    gsd_m = cam.sensor_w_mm * photos.agl_m / (cam.image_w_px * cam.focal_mm)
    across, along = cam.image_w_px * gsd_m, cam.image_h_px * gsd_m
    # 80 +- 5 m: 120 m x 80 m at 80 m, within 112.5..127.5 m across
    assert 112.5 <= across.min() and across.max() <= 127.5
    assert np.allclose(along / across, 3648 / 5472)
    u = photos.direction
    v = np.column_stack([u[:, 1], -u[:, 0]])
    for k in range(len(photos.xy)):
        want = np.array([photos.xy[k] + a * along[k] / 2 * u[k] + c * across[k] / 2 * v[k]
                         for a, c in ((1, 1), (1, -1), (-1, -1), (-1, 1))])
        lat, lon, _ = pymap3d.enu2geodetic(want[:, 0], want[:, 1], 0.0, survey.origin.lat,
                                           survey.origin.lon, 0.0)
        got = corners[k].reshape(4, 2)
        # the page's corners are these four (in any order), to its rounding of 1e-7 deg
        gap = np.abs(got[:, None, :] - np.column_stack([lat, lon])[None, :, :]).max(axis=2)
        nearest = gap.argmin(axis=1)
        assert sorted(nearest) == [0, 1, 2, 3] and gap.min(axis=1).max() <= 0.6e-7
    # and as drawn they cover the area, as the proof says (0 m2 uncovered)
    rings = [shapely.Polygon(_enu(survey, c[0::2], c[1::2])) for c in corners]
    area = shapely.Polygon(_enu(survey, *np.array(data["survey"]["area"][0]).T))
    assert area.difference(shapely.union_all(rings)).area < 1.0
    assert abs(area.area - result.survey.coverage.polygon_m2) < 1.0


def test_photos_lie_on_the_camera_on_stretch_of_their_line(planned):
    result, _, data = planned
    block = data["survey"]
    assert len(block["lines"]) == len(result.survey.lines) == 12
    photos = block["photos"]
    assert len(photos["lat"]) == result.survey.photo_count
    xy = _enu(result.survey, photos["lat"], photos["lon"])
    stretches = [shapely.LineString(_enu(result.survey, *np.array(line).T))
                 for line in block["lines"]]
    for k, (x, y) in enumerate(xy):
        own = stretches[photos["line"][k]]
        assert own.distance(shapely.Point(x, y)) < 0.05  # on its own line, to the cm
    held = result.survey.path.points
    for line, on, off in zip(block["lines"], result.survey.camera_on,
                             result.survey.camera_off, strict=True):
        assert line[0] == pytest.approx(held[on, :2].tolist(), abs=1e-7)
        assert line[-1] == pytest.approx(held[off, :2].tolist(), abs=1e-7)
    assert min(photos["agl"]) >= 75.0 - 0.01 and max(photos["agl"]) <= 85.0 + 0.01


def test_the_figures_on_the_page_are_plan_jsons_survey_block(planned):
    result, page, data = planned
    figures = json.loads(json.dumps(plan_json(result)))["survey"]
    assert data["survey"]["figures"] == figures
    shown = dict(re.findall(r"id='(survey-[a-z-]+)' data-value='([^']*)'", page))
    assert int(shown["survey-lines"]) == figures["lines"] == 12
    assert int(shown["survey-photos"]) == figures["photos"] == 305
    assert float(shown["survey-spacing"]) == figures["spacing_m"]
    assert float(shown["survey-trigger"]) == figures["trigger_distance_m"]
    assert float(shown["survey-uncovered"]) == figures["uncovered_m2"] == 0.0
    assert float(shown["survey-front-overlap"]) == figures["least_front_overlap_pct"]
    assert float(shown["survey-side-overlap"]) == figures["least_side_overlap_pct"]
    for which in ("min", "median", "max"):
        assert float(shown[f"survey-gsd-{which}"]) == figures["gsd_cm"][which]
    assert re.search(r"id='survey-gsd-median' data-value='[^']*'>2\.23<", page)
    assert "survey-footprints" in page  # its script is inlined


def test_a_routes_page_carries_no_survey():
    result = PlannerService().plan(load_request(demo_request_path()))
    page = page_html(plan_view(result))
    assert embedded(page)["survey"] is None
    assert "id='survey'" not in page and "survey-footprints" not in page
    assert "#survey" not in page  # nor its style


def test_a_thousand_photos_keep_the_page_small():
    from gcs_planner.app.map import page_html as build
    from gcs_planner.request import parse_request

    lat, lon, side = 46.080, -29.950, 1000.0  # bench/survey_planning.py's 1 km2
    dlat, dlon = side / 111_132.0, side / (111_320.0 * np.cos(np.radians(lat)))
    request = parse_request({"survey": {
        "polygon": [[lat, lon], [lat, lon + dlon], [lat + dlat, lon + dlon * 1.05],
                    [lat + dlat, lon]], "agl_m": 80,
        "camera": {"sensor_w_mm": 13.2, "sensor_h_mm": 8.8, "focal_mm": 8.8,
                   "image_w_px": 5472, "image_h_px": 3648}}})
    result = PlannerService().plan(request)
    assert result.survey is not None and result.survey.photo_count > 1000
    page = build(plan_view(result))
    assert len(embedded(page)["survey"]["footprints"]) == result.survey.photo_count
    assert len(page.encode()) < 5e6


def test_a_corridors_page_outlines_its_area_and_draws_each_line():
    from gcs_planner.mapview import page_data
    from gcs_planner.request import parse_request

    request = parse_request({"survey": {
        "corridor": [[46.100, -29.900], [46.104, -29.897], [46.106, -29.890]], "width_m": 120,
        "agl_m": 80, "camera": {"sensor_w_mm": 13.2, "sensor_h_mm": 8.8, "focal_mm": 8.8,
                                "image_w_px": 5472, "image_h_px": 3648}}})
    result = PlannerService().plan(request)
    block = page_data(plan_view(result))["survey"]
    assert block["kind"] == "corridor" and block["figures"]["angle_deg"] is None
    outline = shapely.Polygon(_enu(result.survey, *np.array(block["area"][0]).T))
    assert outline.hausdorff_distance(result.survey.area) < 0.02  # the corridor's area, to 2 cm
    assert len(block["lines"]) == len(result.survey.lines) == 3
    assert len(block["footprints"]) == result.survey.photo_count > 100
