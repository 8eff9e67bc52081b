"""GeoJSON export: track LineString with AMSL/AGL per vertex, items as Points, strict JSON."""

from __future__ import annotations

import json

import pytest
from mission_samples import ridge_dem, ridge_mission, sample_mission

from gcs_planner.mission.geojson import format_geojson, mission_to_geojson, save_geojson


def test_track_and_items_with_agl_from_the_dem():
    data = mission_to_geojson(ridge_mission(), ridge_dem())
    assert data["type"] == "FeatureCollection"
    line, *points = data["features"]
    assert line["geometry"]["type"] == "LineString"
    assert line["geometry"]["coordinates"][1] == [6.5, 46.5]  # RFC 7946 order: lon, lat
    assert line["properties"]["alt_amsl_m"][1] == 500.0
    assert line["properties"]["agl_m"][1] == pytest.approx(100.0, abs=0.01)
    assert all(p["geometry"]["type"] == "Point" for p in points)
    names = [p["properties"]["command_name"] for p in points]
    assert names == ["NAV_WAYPOINT", "NAV_WAYPOINT"]  # takeoff at 0/0 has no own position
    assert points[1]["properties"]["agl_m"] == pytest.approx(100.0, abs=0.01)


def test_without_dem_agl_is_null_and_output_is_strict_json(tmp_path):
    path = tmp_path / "m.geojson"
    save_geojson(sample_mission(), path)
    data = json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(c))
    assert all(v is None for v in data["features"][0]["properties"]["agl_m"])
    assert data["features"][1]["properties"]["params"][3] is None  # NaN yaw as null
    assert format_geojson(sample_mission()) == path.read_text()


def test_positions_are_2d_and_heights_amsl_agl_are_properties():
    # RFC 7946: a third coordinate would be height above the ellipsoid; ours are AMSL.
    data = mission_to_geojson(ridge_mission(), ridge_dem())
    line, *points = data["features"]
    assert all(len(pos) == 2 for pos in line["geometry"]["coordinates"])
    assert all(len(p["geometry"]["coordinates"]) == 2 for p in points)
    n = len(line["geometry"]["coordinates"])
    assert len(line["properties"]["alt_amsl_m"]) == len(line["properties"]["agl_m"]) == n
    first = points[0]["properties"]
    assert first["alt_amsl_m"] == 500.0 and first["agl_m"] == pytest.approx(100.0, abs=0.01)
    assert first["command_name"] == "NAV_WAYPOINT" and first["frame"] == 0


def test_seq_is_the_wire_seq():
    data = mission_to_geojson(ridge_mission())  # takeoff, speed, waypoint, waypoint, RTL
    line, *points = data["features"]
    assert line["properties"]["seq"] == [1, 3, 4, 5]
    assert [p["properties"]["seq"] for p in points] == [3, 4]
    assert all(p["properties"]["agl_m"] is None for p in points)
