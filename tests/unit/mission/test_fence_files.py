"""Fence and rally files: MAVProxy/Mission Planner/QGC samples typed from their writers'
formats, exact round trips, pymavlink's loaders as the reference for what is accepted, and
every bad input refused in one line naming the file and line or key."""

from __future__ import annotations

import json
import os

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavwp  # noqa: E402

from gcs_planner.airspace.model import AltRef, Circle, Keep, Polygon, Zone  # noqa: E402
from gcs_planner.airspace.parse import parse_airspace  # noqa: E402
from gcs_planner.errors import InputError  # noqa: E402
from gcs_planner.mission.fence import RallyPoint  # noqa: E402
from gcs_planner.mission.fence_files import (  # noqa: E402
    load_fence,
    load_rally,
    save_fence,
    save_rally,
)
from gcs_planner.mission.geojson import save_geojson  # noqa: E402
from gcs_planner.mission.model import Mission  # noqa: E402

# MAVProxy `fence save` (MissionItemProtocol.save: "%u\t%u\t%u\t%u\t%f ... %u"), as ArduPilot
# SITL at CMAC sends its fence: return point, a keep-in square, a keep-out triangle, a circle.
MAVPROXY_FENCE = """QGC WPL 110
0\t0\t0\t5000\t0.000000\t0.000000\t0.000000\t0.000000\t-35.363261\t149.165230\t0.000000\t1
1\t0\t0\t5001\t4.000000\t0.000000\t0.000000\t0.000000\t-35.360000\t149.160000\t0.000000\t1
2\t0\t0\t5001\t4.000000\t0.000000\t0.000000\t0.000000\t-35.360000\t149.170000\t0.000000\t1
3\t0\t0\t5001\t4.000000\t0.000000\t0.000000\t0.000000\t-35.370000\t149.170000\t0.000000\t1
4\t0\t0\t5001\t4.000000\t0.000000\t0.000000\t0.000000\t-35.370000\t149.160000\t0.000000\t1
5\t0\t0\t5002\t3.000000\t0.000000\t0.000000\t0.000000\t-35.364000\t149.163000\t0.000000\t1
6\t0\t0\t5002\t3.000000\t0.000000\t0.000000\t0.000000\t-35.364000\t149.165000\t0.000000\t1
7\t0\t0\t5002\t3.000000\t0.000000\t0.000000\t0.000000\t-35.366000\t149.164000\t0.000000\t1
8\t0\t0\t5004\t80.000000\t0.000000\t0.000000\t0.000000\t-35.362000\t149.168000\t0.000000\t1
"""
SQUARE = ((-35.36, 149.16), (-35.36, 149.17), (-35.37, 149.17), (-35.37, 149.16))
TRIANGLE = ((-35.364, 149.163), (-35.364, 149.165), (-35.366, 149.164))
MAVPROXY_ZONES = (Zone("fence 1", Keep.IN, Polygon(SQUARE)),
                  Zone("fence 2", Keep.OUT, Polygon(TRIANGLE)),
                  Zone("fence 3", Keep.OUT, Circle(-35.362, 149.168, 80.0)))

# MAVFenceLoader.save ("%f\t%f\n"): return point, vertices, the first vertex again.
OLD_FENCE = ("-35.363261\t149.165230\n-35.360000\t149.160000\n-35.360000\t149.170000\n"
             "-35.370000\t149.170000\n-35.370000\t149.160000\n-35.360000\t149.160000\n")
# Mission Planner's geofence save: a comment, spaces, CRLF (and here a BOM).
MP_FENCE = ("\ufeff#saved by Mission Planner 1.3.82\r\n-35.363261 149.165230\r\n\r\n"
            "-35.36 149.16\r\n-35.36 149.17\r\n-35.37 149.17\r\n-35.37 149.16\r\n"
            "-35.36 149.16\r\n")
# MAVRallyLoader.save ("RALLY %f\t%f\t%f\t%f\t%f\t%d\n"): alt, break_alt, land_dir, flags.
OLD_RALLY = ("RALLY -35.367000\t149.162000\t60.000000\t40.000000\t0.000000\t0\n"
             "RALLY -35.361500\t149.168500\t45.000000\t30.000000\t9000.000000\t2\n")
MAVPROXY_RALLY = """QGC WPL 110
0\t0\t3\t5100\t0.000000\t0.000000\t0.000000\t0.000000\t-35.367000\t149.162000\t60.000000\t0
1\t0\t3\t5100\t0.000000\t0.000000\t0.000000\t0.000000\t-35.361500\t149.168500\t45.000000\t0
"""
RALLY = (RallyPoint(-35.367, 149.162, 60.0), RallyPoint(-35.3615, 149.1685, 45.0))


def _write(tmp_path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8"))
    return str(path)


def _refused(load, path: str) -> InputError:
    with pytest.raises(InputError) as info:
        load(path)
    assert "\n" not in str(info.value) and str(info.value).startswith(path)
    return info.value


def test_mavproxy_fence_save_reads_as_its_zones_without_the_return_point(tmp_path):
    assert load_fence(_write(tmp_path, "fence.txt", MAVPROXY_FENCE)) == MAVPROXY_ZONES


@pytest.mark.parametrize("name", ["fence.txt", "fence.waypoints", "fence.fence"])
def test_wpl_fence_written_and_read_back_is_exact(tmp_path, name):
    path = tmp_path / name
    save_fence(MAVPROXY_ZONES, path)
    assert load_fence(path) == MAVPROXY_ZONES
    text = path.read_text()
    save_fence(load_fence(path), path)
    assert path.read_text() == text
    assert text.splitlines()[1].split("\t")[:4] == ["0", "0", "0", "5001"]  # no home row


def test_pymavlink_reads_our_fence_file_as_the_same_items(tmp_path):
    path = tmp_path / "fence.txt"
    save_fence(MAVPROXY_ZONES, path)
    loader = mavwp.MissionItemProtocol_Fence()
    loader.load(str(path))
    got = [(w.command, w.param1, round(w.x * 1e7), round(w.y * 1e7))
           for w in (loader.item(i) for i in range(loader.count()))]
    assert got[:4] == [(5001, 4.0, round(lat * 1e7), round(lon * 1e7)) for lat, lon in SQUARE]
    assert got[-1] == (5004, 80.0, -353620000, 1491680000)


@pytest.mark.parametrize("text", [OLD_FENCE, MP_FENCE], ids=["mavproxy", "mission-planner"])
def test_old_fence_format_is_one_keep_in_polygon(tmp_path, text):
    path = _write(tmp_path, "old.fen", text)
    assert load_fence(path) == (Zone("fence 1", Keep.IN, Polygon(SQUARE)),)


def test_pymavlink_reads_the_old_fence_as_the_same_vertices(tmp_path):
    loader = mavwp.MissionItemProtocol_Fence()
    loader.load(_write(tmp_path, "old.fen", OLD_FENCE))
    assert loader.item(0).command == 5000  # the return point, which we drop
    vertices = [(loader.item(i).x, loader.item(i).y) for i in range(1, loader.count())]
    # pymavlink truncates with int(); the vertices agree to 1e-7 degrees
    ours = load_fence(tmp_path / "old.fen")[0].shape.vertices
    assert all(abs(x - lat * 1e7) <= 1 and abs(y - lon * 1e7) <= 1
               for (x, y), (lat, lon) in zip(vertices, ours, strict=True))


def test_mavproxy_rally_formats_read_as_the_same_points(tmp_path):
    assert load_rally(_write(tmp_path, "rally.txt", MAVPROXY_RALLY)) == RALLY
    old = _write(tmp_path, "rally_old.txt", "# rally points\r\n" + OLD_RALLY)
    assert load_rally(old) == RALLY
    reference = mavwp.MAVRallyLoader()
    assert reference.load(_write(tmp_path, "r.txt", OLD_RALLY)) == 2


@pytest.mark.parametrize("name", ["rally.txt", "rally.rally", "rally.plan"])
def test_rally_written_and_read_back_is_exact(tmp_path, name):
    path = tmp_path / name
    save_rally(RALLY, path)
    assert load_rally(path) == RALLY
    text = path.read_text()
    save_rally(load_rally(path), path)
    assert path.read_text() == text


def test_amsl_rally_points_keep_their_frame_in_wpl_and_are_refused_by_plan(tmp_path):
    amsl = (RallyPoint(-35.367, 149.162, 640.0, relative=False),)
    save_rally(amsl, tmp_path / "r.txt")
    assert (tmp_path / "r.txt").read_text().splitlines()[1].split("\t")[2] == "0"
    assert load_rally(tmp_path / "r.txt") == amsl
    with pytest.raises(InputError, match=r"r\.plan: field 'rallyPoints.points\[0\]': .*AMSL"):
        save_rally(amsl, tmp_path / "r.plan")
    assert not (tmp_path / "r.plan").exists()


def test_fence_plan_round_trip_is_exact(tmp_path):
    path = tmp_path / "fence.plan"
    save_fence(MAVPROXY_ZONES, path)
    assert load_fence(path) == MAVPROXY_ZONES
    fence = json.loads(path.read_text())["geoFence"]
    assert fence["circles"] == [{"version": 1, "inclusion": False,
                                 "circle": {"center": [-35.362, 149.168], "radius": 80.0}}]


def test_geojson_zones_file_round_trips_and_parse_airspace_reads_it(tmp_path):
    zones = (Zone("airfield", Keep.OUT, Circle(46.1, -29.9, 600.0), None, 400.0),
             Zone("site", Keep.IN, Polygon(((46.0, -30.0), (46.2, -30.0), (46.2, -29.8))),
                  10.0, 300.0, AltRef.AGL))
    path = tmp_path / "zones.geojson"
    save_fence(zones, path)
    assert load_fence(path) == zones
    read = parse_airspace({"airspace": {"geojson": "zones.geojson"}}, base=tmp_path,
                          where="req.toml")
    assert read.zones == zones


def test_a_mission_geojson_export_gives_its_fence_zones_back(tmp_path):
    path = tmp_path / "m.geojson"
    save_geojson(Mission((), fence=MAVPROXY_ZONES, rally=RALLY), path)
    kinds = [f["properties"]["kind"] for f in json.loads(path.read_text())["features"]]
    assert kinds == ["zone", "zone", "zone", "rally", "rally"]
    assert load_fence(path) == MAVPROXY_ZONES
    with pytest.raises(InputError, match="GeoJSON holds zones, not rally points"):
        load_rally(path)


def test_a_request_reads_the_zones_of_a_mission_export_past_its_track_and_items(tmp_path):
    from gcs_planner.mission.items import MissionItem, lat_to_e7, lon_to_e7

    items = tuple(MissionItem(i, 0, 16, x=lat_to_e7(-35.36 + 0.001 * i),
                              y=lon_to_e7(149.16), z=50.0) for i in range(3))
    save_geojson(Mission(items, fence=MAVPROXY_ZONES, rally=RALLY), tmp_path / "m.geojson")
    kinds = {f["properties"]["kind"]
             for f in json.loads((tmp_path / "m.geojson").read_text())["features"]}
    assert {"track", "item", "zone", "rally"} <= kinds
    read = parse_airspace({"airspace": {"geojson": "m.geojson"}}, base=tmp_path,
                          where="req.toml")
    assert tuple(z.shape for z in read.zones) == tuple(z.shape for z in MAVPROXY_ZONES)


def test_unknown_suffix_is_refused_and_nothing_written(tmp_path):
    with pytest.raises(InputError, match=r"unknown fence file format '\.kml'"):
        save_fence(MAVPROXY_ZONES, tmp_path / "f.kml")
    with pytest.raises(InputError, match=r"unknown rally file format '\.geojson'"):
        save_rally(RALLY, tmp_path / "r.geojson")
    assert list(tmp_path.iterdir()) == []


def _row(seq: int, command: int, p1: float, lat: float, lon: float, frame: int = 0) -> str:
    return (f"{seq}\t0\t{frame}\t{command}\t{p1:f}\t0\t0\t0\t{lat:f}\t{lon:f}\t0\t1")


def _wpl(*rows: str) -> str:
    return "QGC WPL 110\n" + "\n".join(rows) + "\n"


BOWTIE = ((-35.36, 149.16), (-35.37, 149.17), (-35.36, 149.17), (-35.37, 149.16))


@pytest.mark.parametrize(("text", "line", "words"), [
    (_wpl(_row(0, 5001, 4, -35.36, 149.16), _row(1, 5001, 4, -35.36, 149.17),
          _row(2, 5001, 4, -35.37, 149.17)), 2, "cut short"),
    (_wpl(_row(0, 5003, 50, -35.36, 149.16), _row(1, 16, 0, -35.36, 149.17)), 3,
     "command 16 is not a fence item"),
    (_wpl(_row(0, 5003, 0, -35.36, 149.16)), 2, "radius 0 must be > 0"),
    (_wpl(_row(0, 5003, 50, 95.0, 149.16)), 2, "field 'latitude': latitude 95.0 outside"),
    (_wpl(_row(0, 5003, 50, -35.36, 149.16, frame=2)), 2, "field 'frame': frame 2 (MISSION)"),
    (_wpl("0\t0\t0\t5003\t50\t0\t0\t0\t-35.36\t149.16\t0"), 2, "expected 12 fields, got 11"),
    (_wpl(*(_row(i, 5001, 4, *v) for i, v in enumerate(BOWTIE))), 2, "crosses itself"),
    (_wpl(_row(0, 5003, 50, -35.36, 149.16), *(_row(i + 1, 5002, 3, *v) for i, v in
          enumerate(((-35.36, 149.16), (-35.36, 149.16), (-35.37, 149.17))))), 4,
     "field 'vertex 1': repeats vertex 0"),
    ("# only a comment\n\n", 1, "empty fence file"),
    ("fence 1 2 3\n", 1, "not a fence file"),
    (OLD_FENCE.replace("-35.360000\t149.160000\n", "-35.360000\t149.160001\n", 2)
     .replace("-35.360000\t149.160001\n", "-35.360000\t149.160000\n", 1), 6, "not closed"),
    (OLD_FENCE.replace("-35.370000\t149.170000\n", "-35.37 149.17 0\n"), 4,
     "expected 'latitude longitude', got 3 fields"),
    (OLD_FENCE.replace("-35.370000\t149.170000\n", "-35,37 149.17\n"), 4,
     "field 'latitude': not a number: '-35,37' (decimal comma? use '.')"),
    (OLD_FENCE.replace("-35.363261\t149.165230\n", "-35.363261\t189.1\n"), 1,
     "longitude 189.1 outside"),
    ("-35.36 149.16\n-35.36 149.16\n-35.36 149.17\n-35.36 149.16\n", 4, "4 points"),
    ("-35.3 149.1\n" + "".join(f"{a} {b}\n" for a, b in (*BOWTIE, BOWTIE[0])), 2,
     "crosses itself"),
])
def test_bad_fence_files_name_the_file_and_line(tmp_path, text, line, words):
    path = _write(tmp_path, "bad.txt", text)
    err = _refused(load_fence, path)
    assert err.line == line and words in str(err)


@pytest.mark.parametrize(("text", "line", "words"), [
    (OLD_RALLY + "LAND -35.3 149.1 0 0 0 0\n", 3, "unknown record 'LAND'"),
    ("RALLY -35.367 149.162 60 40 0\n", 1, "expected 7 fields"),
    ("RALLY -35.367 149.162 6O 40 0 0\n", 1, "field 'altitude': not a number: '6O'"),
    ("RALLY -35.367 149.162 60 40 0 1.5\n", 1, "flags must be an integer"),
    ("RALLY -95.367 149.162 60 40 0 0\n", 1, "latitude -95.367 outside"),
    ("RALLY -35.367 149.162 1e39 40 0 0\n", 1, "altitude 1e+39 does not fit"),
    (_wpl(_row(0, 5100, 0, -35.36, 149.16, frame=3), _row(1, 5100, 0, -35.36, 149.16,
                                                          frame=10)), 3,
     "frame 10 is not a rally point"),
    (_wpl(_row(0, 5001, 4, -35.36, 149.16)), 2, "command 5001 frame 0 is not a rally point"),
    ("-35.36 149.16\n", 1, "not a rally file"),
])
def test_bad_rally_files_name_the_file_and_line(tmp_path, text, line, words):
    err = _refused(load_rally, _write(tmp_path, "bad.rally", text))
    assert err.line == line and words in str(err)


def test_bad_json_and_geojson_fences_name_the_key(tmp_path):
    err = _refused(load_fence, _write(tmp_path, "f.plan", '{"fileType": "Plan",\n}'))
    assert err.line == 2 and "not valid JSON" in str(err)
    doc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"kind": "track"},
         "geometry": {"type": "LineString", "coordinates": [[0, 0], [1, 1]]}},
        {"type": "Feature", "properties": {"kind": "zone", "name": "a"},
         "geometry": {"type": "Point", "coordinates": [6.5, 46.5]}}]}
    err = _refused(load_fence, _write(tmp_path, "z.geojson", json.dumps(doc)))
    assert err.field == "features[1].properties.radius_m"
    err = _refused(load_fence, _write(tmp_path, "n.geojson", '{"type": "FeatureCollection"}'))
    assert err.field == "features"
    err = _refused(load_fence, str(tmp_path / "missing.txt"))
    assert "cannot read" in str(err)


def test_every_feature_of_a_mission_export_says_its_kind(tmp_path):
    from mission_samples import sample_mission

    mission = sample_mission()
    path = tmp_path / "m.geojson"
    save_geojson(Mission(mission.items, mission.home, mission.firmware, fence=MAVPROXY_ZONES,
                         rally=RALLY), path)
    features = json.loads(path.read_text())["features"]
    kinds = [f["properties"]["kind"] for f in features]
    assert kinds[0] == "track" and set(kinds[1:-5]) == {"item"}
    assert kinds[-5:] == ["zone"] * 3 + ["rally"] * 2
    assert features[-1]["properties"] == {"kind": "rally", "name": "rally 2", "alt_m": 45.0,
                                          "relative": True}
    assert features[-1]["geometry"]["coordinates"] == [149.1685, -35.3615]
    ring = features[-5]["geometry"]["coordinates"][0]
    assert ring[0] == ring[-1] == [149.16, -35.36] and len(ring) == 5  # closed, RFC 7946
    assert load_fence(path) == MAVPROXY_ZONES


def test_a_qgc_plan_with_a_survey_still_gives_its_fence_and_rally(tmp_path):
    path = tmp_path / "survey.plan"
    save_fence(MAVPROXY_ZONES, path)
    data = json.loads(path.read_text())
    data["mission"]["items"] = [{"type": "ComplexItem", "complexItemType": "survey"}]
    data["rallyPoints"]["points"] = [[-35.367, 149.162, 60]]
    path.write_text(json.dumps(data))
    assert load_fence(path) == MAVPROXY_ZONES
    assert load_rally(path) == RALLY[:1]
    path.write_text(json.dumps({**data, "fileType": "Mission"}))
    assert _refused(load_fence, str(path)).field == "fileType"
