""".plan geoFence and rallyPoints: QGC's own JSON read into Mission.fence/rally and written
back exactly, older forms handled as QGC does (without dropping a fence unseen), and bad
content refused naming the file and the JSON key path."""

from __future__ import annotations

import copy
import json

import pytest
from mission_samples import sample_mission

from gcs_planner.airspace.model import Circle, Keep, Polygon, Zone
from gcs_planner.errors import InputError
from gcs_planner.mission.fence import RallyPoint
from gcs_planner.mission.plan import load_plan, parse_plan, plan_to_dict, save_plan

# As QGroundControl saves a plan (QJsonDocument: keys sorted, 4-space indent): an inclusion
# polygon, an exclusion polygon, an exclusion and an inclusion circle, two rally points.
QGC_PLAN = """{
    "fileType": "Plan",
    "geoFence": {
        "circles": [
            {
                "circle": {
                    "center": [
                        47.3962,
                        8.5481
                    ],
                    "radius": 45.5
                },
                "inclusion": false,
                "version": 1
            },
            {
                "circle": {
                    "center": [
                        47.3975,
                        8.5452
                    ],
                    "radius": 600
                },
                "inclusion": true,
                "version": 1
            }
        ],
        "polygons": [
            {
                "inclusion": true,
                "polygon": [
                    [
                        47.39894213,
                        8.54130553
                    ],
                    [
                        47.39894213,
                        8.55089723
                    ],
                    [
                        47.39443412,
                        8.55089723
                    ],
                    [
                        47.39443412,
                        8.54130553
                    ]
                ],
                "version": 1
            },
            {
                "inclusion": false,
                "polygon": [
                    [
                        47.3971,
                        8.5431
                    ],
                    [
                        47.3968,
                        8.5449
                    ],
                    [
                        47.3958,
                        8.5440
                    ]
                ],
                "version": 1
            }
        ],
        "version": 2
    },
    "groundStation": "QGroundControl",
    "mission": {
        "cruiseSpeed": 15,
        "firmwareType": 3,
        "globalPlanAltitudeMode": 1,
        "hoverSpeed": 5,
        "items": [
            {
                "AMSLAltAboveTerrain": null,
                "Altitude": 30,
                "AltitudeMode": 1,
                "autoContinue": true,
                "command": 22,
                "doJumpId": 1,
                "frame": 3,
                "params": [0, 0, 0, null, 47.3977, 8.5456, 30],
                "type": "SimpleItem"
            }
        ],
        "plannedHomePosition": [
            47.3977419,
            8.5455941,
            488
        ],
        "vehicleType": 2,
        "version": 2
    },
    "rallyPoints": {
        "points": [
            [
                47.3969,
                8.5466,
                50
            ],
            [
                47.3947,
                8.5421,
                35.5
            ]
        ],
        "version": 2
    },
    "version": 1
}
"""
ZONES = (
    Zone("fence 1", Keep.IN, Polygon(((47.39894213, 8.54130553), (47.39894213, 8.55089723),
                                      (47.39443412, 8.55089723), (47.39443412, 8.54130553)))),
    Zone("fence 2", Keep.OUT, Polygon(((47.3971, 8.5431), (47.3968, 8.5449),
                                       (47.3958, 8.5440)))),
    Zone("fence 3", Keep.OUT, Circle(47.3962, 8.5481, 45.5)),
    Zone("fence 4", Keep.IN, Circle(47.3975, 8.5452, 600.0)),
)
RALLY = (RallyPoint(47.3969, 8.5466, 50.0), RallyPoint(47.3947, 8.5421, 35.5))


def test_qgc_geofence_and_rally_read_into_the_mission():
    mission = parse_plan(QGC_PLAN, path="qgc.plan")
    assert mission.fence == ZONES
    assert mission.rally == RALLY


def test_qgc_plan_round_trips_geofence_and_rally_exactly(tmp_path):
    source = tmp_path / "qgc.plan"
    source.write_text(QGC_PLAN)
    out = tmp_path / "out.plan"
    save_plan(load_plan(source), out)
    original, written = json.loads(QGC_PLAN), json.loads(out.read_text())
    assert written["geoFence"] == original["geoFence"]
    assert written["rallyPoints"] == original["rallyPoints"]
    assert load_plan(out).fence == ZONES and load_plan(out).rally == RALLY
    again = tmp_path / "again.plan"
    save_plan(load_plan(out), again)
    assert again.read_text() == out.read_text()


def test_a_mission_without_fence_writes_the_empty_sections_qgc_expects():
    data = plan_to_dict(sample_mission())
    assert data["geoFence"] == {"version": 2, "polygons": [], "circles": []}
    assert data["rallyPoints"] == {"version": 2, "points": []}


def test_version_1_sections_qgc_ignores_are_ignored_when_empty():
    # QGC's own unit-test plan (SectionTest.plan) carries these old empty sections
    data = json.loads(QGC_PLAN)
    data["geoFence"] = {"polygon": [], "version": 1}
    data["rallyPoints"] = {"points": [], "version": 1}
    mission = parse_plan(json.dumps(data))
    assert mission.fence == () and mission.rally == ()
    del data["geoFence"], data["rallyPoints"]
    assert parse_plan(json.dumps(data)).fence == ()


def test_a_breach_return_point_is_checked_and_not_kept():
    data = json.loads(QGC_PLAN)
    data["geoFence"]["breachReturn"] = [47.3970, 8.5460, 40]
    assert parse_plan(json.dumps(data)).fence == ZONES
    data["geoFence"]["breachReturn"] = [47.3970, 8.5460]
    assert _bad(data).field == "geoFence.breachReturn"


def _bad(data: dict) -> InputError:
    with pytest.raises(InputError) as info:
        parse_plan(json.dumps(data), path="bad.plan")
    assert "\n" not in str(info.value) and str(info.value).startswith("bad.plan: field '")
    return info.value


def _edit(path: tuple[str | int, ...], value: object) -> dict:
    data = copy.deepcopy(json.loads(QGC_PLAN))
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


POLY = ("geoFence", "polygons")
CIRC = ("geoFence", "circles")
BOWTIE = [[47.398, 8.541], [47.394, 8.550], [47.398, 8.550], [47.394, 8.541]]


@pytest.mark.parametrize(("path", "value", "field", "words"), [
    ((*POLY, 1, "polygon"), BOWTIE, "geoFence.polygons[1].polygon",
     "crosses itself: edges 0-1 and 2-3 meet"),
    ((*POLY, 1, "polygon"), BOWTIE[:2], "geoFence.polygons[1].polygon",
     "at least 3 vertices, got 2"),
    ((*POLY, 0, "polygon", 2), [97.0, 8.55], "geoFence.polygons[0].polygon[2][0]",
     "latitude 97.0 outside"),
    ((*POLY, 0, "polygon", 2), [47.39], "geoFence.polygons[0].polygon[2]",
     "expected 2 or 3 values (latitude, longitude), got 1 values"),
    ((*POLY, 0, "polygon", 2), [47.39894213, 8.55089723], "geoFence.polygons[0].polygon[2]",
     "repeats vertex 1"),
    ((*POLY, 0, "polygon", 3), [47.39894213, 8.55089723], "geoFence.polygons[0].polygon",
     "crosses itself"),
    ((*POLY, 0, "polygon", 1, 1), None, "geoFence.polygons[0].polygon[1][1]",
     "expected a number, got None"),
    ((*POLY, 0, "inclusion"), 1, "geoFence.polygons[0].inclusion", "expected bool"),
    ((*POLY, 0, "inclusion"), KeyError, "geoFence.polygons[0].inclusion", "missing"),
    ((*POLY, 1, "version"), 2, "geoFence.polygons[1].version", "expected 1, got 2"),
    ((*POLY, 1), [1, 2], "geoFence.polygons[1]", "expected an object"),
    ((*CIRC, 0, "circle", "radius"), 0, "geoFence.circles[0].circle.radius",
     "must be a finite radius > 0 metres, got 0.0"),
    ((*CIRC, 1, "circle", "center"), KeyError, "geoFence.circles[1].circle.center",
     "missing"),
    ((*CIRC, 0, "circle", "center", 1), 181, "geoFence.circles[0].circle.center[1]",
     "longitude 181.0 outside"),
    ((*CIRC, 0, "circle"), [], "geoFence.circles[0].circle", "expected dict"),
    (("geoFence", "version"), 3, "geoFence.version", "expected 2, got 3"),
    (("geoFence", "circles"), KeyError, "geoFence.circles", "missing"),
    (("geoFence",), [], "geoFence", "expected an object"),
    (("geoFence", "version"), 1, "geoFence.version", "version 1 (QGC before 3.2) is not"),
    (("rallyPoints", "points", 1), [47.39, 8.54], "rallyPoints.points[1]",
     "expected 3 values (latitude, longitude, altitude), got 2 values"),
    (("rallyPoints", "points", 0, 2), 1e39, "rallyPoints.points[0][2]",
     "altitude 1e+39 does not fit"),
    (("rallyPoints", "points", 0, 0), "47.3", "rallyPoints.points[0][0]",
     "expected a number"),
    (("rallyPoints", "points"), {}, "rallyPoints.points", "expected list"),
    (("rallyPoints", "version"), True, "rallyPoints.version", "expected 2, got True"),
    (("rallyPoints", "version"), 1, "rallyPoints.version", "version 1 (QGC before 3.2)"),
])
def test_bad_geofence_and_rally_name_their_json_path(path, value, field, words):
    err = _bad(_edit(path, value))
    assert err.field == field and words in str(err)


def test_a_radius_beyond_any_double_is_refused():
    with pytest.raises(InputError) as info:
        parse_plan(QGC_PLAN.replace('"radius": 600', '"radius": 1e400'), path="bad.plan")
    assert info.value.field == "geoFence.circles[1].circle.radius"
    assert "must be a finite radius > 0 metres, got inf" in str(info.value)


def test_an_amsl_rally_point_is_refused_on_save_and_nothing_written(tmp_path):
    mission = parse_plan(QGC_PLAN)
    amsl = type(mission)(mission.items, mission.home, mission.firmware,
                         rally=(RallyPoint(47.39, 8.54, 520.0, relative=False),))
    with pytest.raises(InputError) as info:
        save_plan(amsl, tmp_path / "m.plan")
    assert str(info.value).startswith(f"{tmp_path / 'm.plan'}: field 'rallyPoints.points[0]'")
    assert not (tmp_path / "m.plan").exists()


def test_zone_heights_and_names_are_not_in_a_plan_fence():
    mission = parse_plan(QGC_PLAN)
    tall = Zone("airfield", Keep.OUT, Circle(47.3962, 8.5481, 45.5), 0.0, 400.0)
    out = plan_to_dict(type(mission)(mission.items, mission.home, fence=(tall,)))
    assert out["geoFence"]["circles"] == [{"version": 1, "inclusion": False, "circle": {
        "center": [47.3962, 8.5481], "radius": 45.5}}]
