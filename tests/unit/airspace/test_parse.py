"""[airspace] and [[zones]] (and a GeoJSON file of zones) into the model; every refusal
one InputError naming the request, the zone's key and what is wrong."""

import json
import tomllib

import pytest

from gcs_planner.airspace.model import Airspace, AltRef, Circle, Keep, Polygon, Zone
from gcs_planner.airspace.parse import DEFAULT_MARGIN_M, parse_airspace
from gcs_planner.errors import InputError

WHERE = "missions/req.toml"
AIRFIELD = """
[[zones]]
name = "airfield"
circle = { lat = 46.10, lon = -29.90, radius_m = 600 }
floor_m = 0
ceiling_m = 400
"""
# a square keep-in zone, (lat, lon) corners counter-clockwise seen from above
AREA = """
[[zones]]
name = "area"
keep = "in"
polygon = [[46.0, -30.0], [46.0, -29.8], [46.2, -29.8], [46.2, -30.0]]
alt_ref = "agl"
ceiling_m = 120.5
"""


def parse(text, base=None):
    return parse_airspace(tomllib.loads(text), base=base, where=WHERE)


def refusal(text, base=None):
    with pytest.raises(InputError) as caught:
        parse(text, base)
    return caught.value


def test_no_tables_is_an_empty_airspace_with_the_default_margin():
    assert parse("") == Airspace((), 25.0) and DEFAULT_MARGIN_M == 25.0
    assert parse("[airspace]\nmargin_m = 0\n").margin_m == 0.0


def test_circle_and_polygon_round_trip_into_the_model():
    airspace = parse("[airspace]\nmargin_m = 40\n" + AIRFIELD + AREA)
    assert airspace == Airspace((
        Zone("airfield", Keep.OUT, Circle(46.10, -29.90, 600.0), 0.0, 400.0, AltRef.AMSL),
        Zone("area", Keep.IN, Polygon(((46.0, -30.0), (46.0, -29.8), (46.2, -29.8),
                                       (46.2, -30.0))), None, 120.5, AltRef.AGL)), 40.0)
    circle = airspace.zones[0].shape
    assert all(type(v) is float for v in (circle.lat, circle.lon, circle.radius_m,
                                          airspace.zones[0].floor_m, airspace.margin_m))
    assert all(type(c) is float for v in airspace.zones[1].shape.vertices for c in v)
    assert airspace.keep_in is airspace.zones[1] and airspace.zones[1].vertical


def test_a_closed_ring_is_accepted_without_its_repeated_vertex():
    ring = AREA.replace("[46.2, -30.0]]", "[46.2, -30.0], [46.0, -30.0]]")
    assert parse(ring).zones[0].shape == parse(AREA).zones[0].shape
    assert len(parse(ring).zones[0].shape.vertices) == 4


def test_a_bow_tie_is_refused_naming_where_it_crosses():
    # edges 1-2 and 3-0 are the diagonals of the square: they cross at its centre
    bow_tie = AREA.replace("[46.2, -29.8], [46.2, -30.0]", "[46.2, -30.0], [46.2, -29.8]")
    err = refusal(bow_tie)
    assert err.path == WHERE and err.field == "zones[area].polygon"
    assert "crosses itself" in err.message and "edges 1-2 and 3-0" in err.message
    assert "lat 46.100000, lon -29.900000" in err.message


def test_a_vertex_touching_an_edge_is_refused_too():
    # vertex 4 sits on edge 1-2 (lon -29.8): the ring touches itself there
    touching = AREA.replace("[46.2, -30.0]]", "[46.2, -30.0], [46.1, -29.8]]")
    err = refusal(touching)
    assert err.field == "zones[area].polygon" and "lat 46.100000, lon -29.800000" in err.message


@pytest.mark.parametrize("text, field, word", [
    ("[airspace]\nmargin_m = -1\n", "airspace.margin_m", ">= 0"),
    ("[airspace]\nmargin_m = 'wide'\n", "airspace.margin_m", "a number"),
    ("[airspace]\nmargin = 3\n", "airspace.margin", "unknown key"),
    ("airspace = 3\n", "airspace", "table"),
    ("zones = 3\n", "zones", "[[zones]]"),
    (AIRFIELD + "colour = 'red'\n", "zones[airfield].colour", "unknown key"),
    (AIRFIELD.replace("radius_m", "diameter_m"), "zones[airfield].circle.diameter_m",
     "unknown key"),
    (AIRFIELD.replace('name = "airfield"', ""), "zones[0].name", "needs a name"),
    (AIRFIELD.replace('"airfield"', '""'), "zones[0].name", "needs a name"),
    (AIRFIELD.replace('"airfield"', "7"), "zones[0].name", "a string"),
    (AIRFIELD + AREA.replace('"area"', '"airfield"'), "zones[1].name", "used twice"),
    (AIRFIELD + "polygon = [[1, 2], [1, 3], [2, 3]]\n", "zones[airfield]", "exactly one"),
    ('[[zones]]\nname = "x"\n', "zones[x]", "exactly one"),
    (AIRFIELD.replace("radius_m = 600", "radius_m = 0"), "zones[airfield].circle.radius_m",
     "> 0"),
    (AIRFIELD.replace("radius_m = 600", "radius_m = -5"), "zones[airfield].circle.radius_m",
     "> 0"),
    (AIRFIELD.replace(", radius_m = 600", ""), "zones[airfield].circle.radius_m", "missing"),
    (AIRFIELD.replace("lat = 46.10", "lat = 91"), "zones[airfield].circle.lat", "latitude"),
    (AIRFIELD.replace("lon = -29.90", "lon = -180.5"), "zones[airfield].circle.lon",
     "longitude"),
    (AIRFIELD.replace("lat = 46.10", "lat = '46.1'"), "zones[airfield].circle.lat",
     "a number"),
    ('[[zones]]\nname = "a"\ncircle = [46.1, -29.9, 600]\n', "zones[a].circle", "table"),
    (AIRFIELD.replace("floor_m = 0", "floor_m = 400"), "zones[airfield].floor_m", "below"),
    (AIRFIELD.replace("floor_m = 0", "floor_m = 500"), "zones[airfield].floor_m", "below"),
    (AIRFIELD.replace("ceiling_m = 400", "ceiling_m = true"), "zones[airfield].ceiling_m",
     "a number"),
    (AIRFIELD + 'keep = "sideways"\n', "zones[airfield].keep", "one of out, in"),
    (AIRFIELD + 'alt_ref = "agl_m"\n', "zones[airfield].alt_ref", "one of amsl, agl"),
    (AREA + AREA.replace('"area"', '"second"'), "zones[second].keep", "one keep-in"),
    (AREA.replace("[46.2, -29.8], [46.2, -30.0]", ""), "zones[area].polygon", "at least 3"),
    (AREA.replace("[46.2, -29.8], [46.2, -30.0]", "[46.0, -30.0]"), "zones[area].polygon",
     "at least 3"),
    (AREA.replace("[46.2, -29.8]", "[95, -29.8]"), "zones[area].polygon[2]", "latitude"),
    (AREA.replace("[46.2, -29.8]", "[46.2, 200]"), "zones[area].polygon[2]", "longitude"),
    (AREA.replace("[46.2, -29.8]", "['n', -29.8]"), "zones[area].polygon[2]", "numbers"),
    (AREA.replace("[46.2, -29.8]", "[46.2, -29.8, 5]"), "zones[area].polygon[2]",
     "[lat, lon]"),
    (AREA.replace("[46.2, -29.8]", "[46.0, -29.8]"), "zones[area].polygon[2]", "repeats"),
    (AREA.replace("[46.2, -29.8], [46.2, -30.0]", "[46.0, -29.7]"), "zones[area].polygon",
     "no area"),
    (AREA.replace("polygon = [", "polygon = 3 #"), "zones[area].polygon", "array"),
])
def test_each_refusal_names_the_zone_and_key(text, field, word):
    err = refusal(text)
    assert (err.path, err.field) == (WHERE, field)
    assert word in err.message, err.message


def geojson(tmp_path, features, name="zones.geojson"):
    (tmp_path / name).write_text(json.dumps({"type": "FeatureCollection",
                                             "features": features}))
    return f'[airspace]\ngeojson = "{name}"\n'


def feature(geometry_type, coordinates, **properties):
    return {"type": "Feature", "properties": properties,
            "geometry": {"type": geometry_type, "coordinates": coordinates}}


# closed rings of [lon, lat] positions, as GeoJSON writes them
SQUARE = [[[-30.0, 46.0], [-29.8, 46.0], [-29.8, 46.2], [-30.0, 46.2], [-30.0, 46.0]]]
TRIANGLE = [[[-29.5, 46.3], [-29.4, 46.3], [-29.45, 46.4, 12.0], [-29.5, 46.3]]]
RIDGE = [[[-29.2, 46.0], [-29.1, 46.0], [-29.1, 46.05]]]  # not closed: accepted too


def test_geojson_polygon_multipolygon_and_point_become_four_zones(tmp_path):
    text = AIRFIELD + geojson(tmp_path, [
        feature("Polygon", SQUARE, keep="in", ceiling_m=150, alt_ref="agl", stroke="#f00"),
        feature("MultiPolygon", [TRIANGLE, RIDGE], name="ridges", floor_m=300),
        feature("Point", [-29.7, 46.15], radius_m=250.5)])
    zones = parse(text, base=tmp_path).zones
    assert [z.name for z in zones] == ["airfield", "zones-0", "ridges-0", "ridges-1", "zones-2"]
    assert zones[1] == Zone("zones-0", Keep.IN, Polygon(
        ((46.0, -30.0), (46.0, -29.8), (46.2, -29.8), (46.2, -30.0))), None, 150.0, AltRef.AGL)
    assert zones[2].shape == Polygon(((46.3, -29.5), (46.3, -29.4), (46.4, -29.45)))
    assert zones[3].shape == Polygon(((46.0, -29.2), (46.0, -29.1), (46.05, -29.1)))
    assert zones[2].floor_m == zones[3].floor_m == 300.0 and zones[3].keep is Keep.OUT
    assert zones[4] == Zone("zones-2", Keep.OUT, Circle(46.15, -29.7, 250.5))


def test_geojson_refusals_name_the_file_and_the_feature(tmp_path):
    path = str(tmp_path / "zones.geojson")
    cases = [
        ([feature("LineString", [[-30, 46], [-29, 46]])], "features[0].geometry.type",
         "unknown geometry type"),
        ([feature("Point", [-29.7, 46.1]), ], "features[0].properties.radius_m", "needs"),
        ([feature("Point", [-29.7, 46.1], radius_m=-1)], "features[0].properties.radius_m",
         "> 0"),
        ([feature("Polygon", SQUARE, radius_m=5)], "features[0].properties.radius_m", "Point"),
        ([feature("Point", [46.1, -95.0], radius_m=9)], "features[0].geometry.coordinates",
         "latitude"),
        ([feature("Polygon", SQUARE), feature("Polygon", [SQUARE[0], TRIANGLE[0]])],
         "features[1].geometry.coordinates[1]", "holes"),
        ([feature("MultiPolygon", [TRIANGLE, [SQUARE[0], TRIANGLE[0]]])],
         "features[0].geometry.coordinates[1][1]", "holes"),
        ([feature("Polygon", [[[-30, 46], [-29, 46]]])], "features[0].geometry.coordinates[0]",
         "at least 3"),
        ([feature("Polygon", SQUARE, name="airfield")], "features[0].properties.name",
         "used twice"),
        ([feature("Polygon", SQUARE, keep="in"), feature("Polygon", TRIANGLE, keep="in")],
         "features[1].properties.keep", "one keep-in"),
        ([feature("Polygon", SQUARE, floor_m=50, ceiling_m=10)],
         "features[0].properties.floor_m", "below"),
        ([{"type": "Feature", "properties": None, "geometry": None}], "features[0].geometry",
         "needs a geometry"),
    ]
    for features, field, word in cases:
        text = AIRFIELD + geojson(tmp_path, features)
        with pytest.raises(InputError) as caught:
            parse(text, base=tmp_path)
        err = caught.value
        assert (err.path, err.field) == (path, field), (field, err)
        assert word in err.message, err.message


def test_geojson_bow_tie_names_the_crossing(tmp_path):
    bow_tie = [[[-30.0, 46.0], [-29.8, 46.0], [-30.0, 46.2], [-29.8, 46.2], [-30.0, 46.0]]]
    with pytest.raises(InputError) as caught:
        parse(geojson(tmp_path, [feature("Polygon", bow_tie)]), base=tmp_path)
    assert caught.value.field == "features[0].geometry.coordinates[0]"
    assert "edges 1-2 and 3-0 meet at lat 46.100000, lon -29.900000" in caught.value.message


def test_unreadable_or_invalid_geojson_files_are_named(tmp_path):
    missing = refusal('[airspace]\ngeojson = "nowhere.geojson"\n', base=tmp_path)
    assert missing.path == str(tmp_path / "nowhere.geojson") and "cannot read" in str(missing)
    (tmp_path / "bad.geojson").write_text('{"type": "FeatureCollection",\n "features": [,]}')
    bad = refusal('[airspace]\ngeojson = "bad.geojson"\n', base=tmp_path)
    assert (bad.path, bad.line) == (str(tmp_path / "bad.geojson"), 2)
    assert "not valid JSON" in bad.message
    (tmp_path / "one.geojson").write_text(json.dumps(feature("Point", [0, 0], radius_m=1)))
    one = refusal('[airspace]\ngeojson = "one.geojson"\n', base=tmp_path)
    assert one.field == "type" and "FeatureCollection" in one.message
