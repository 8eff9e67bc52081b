"""QGC .plan complex items and older SimpleItem formats (issue 27, point 2).

The survey and corridor-scan objects follow what QGC writes (``SurveyComplexItem::save``,
``CorridorScanComplexItem::save``, ``TransectStyleComplexItem::save``: the uploaded items in
``TransectStyleComplexItem.Items``, each as ``MissionItem::save`` writes a SimpleItem).
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
from mission_samples import assert_missions_equal

from gcs_planner.errors import InputError
from gcs_planner.mission.complex_items import pattern_json
from gcs_planner.mission.files import load_mission, read_mission, save_mission
from gcs_planner.mission.plan import parse_plan, plan_to_dict

CORPUS = Path(__file__).resolve().parents[2] / "data" / "ecosystem"


def _simple(seq: int, command: int, frame: int, params: list) -> dict:
    return {"type": "SimpleItem", "doJumpId": seq, "command": command, "frame": frame,
            "autoContinue": True, "params": params}


SURVEY_ITEMS = [
    _simple(2, 16, 3, [0, 0, 0, None, 46.5010, 6.5010, 60]),
    _simple(3, 206, 2, [25, 0, 1, 0, 0, 0, 0]),
    _simple(4, 16, 3, [0, 0, 0, None, 46.5010, 6.5030, 60]),
    _simple(5, 16, 3, [0, 0, 0, None, 46.5015, 6.5030, 60]),
    _simple(6, 16, 3, [0, 0, 0, None, 46.5015, 6.5010, 60]),
    _simple(7, 206, 2, [0, 0, 1, 0, 0, 0, 0]),
]
SURVEY = {
    "type": "ComplexItem", "complexItemType": "survey", "version": 5, "angle": 90,
    "entryLocation": 0, "flyAlternateTransects": False, "splitConcavePolygons": False,
    "polygon": [[46.5009, 6.5009], [46.5009, 6.5031], [46.5016, 6.5031], [46.5016, 6.5009]],
    "TransectStyleComplexItem": {
        "version": 2, "TurnAroundDistance": 10, "CameraTriggerInTurnAround": True,
        "HoverAndCapture": False, "Refly90Degrees": False, "CameraShots": 8,
        "CameraCalc": {"version": 1, "CameraName": "Manual (no camera specs)",
                       "DistanceToSurface": 60, "DistanceMode": 1,
                       "AdjustedFootprintFrontal": 25, "AdjustedFootprintSide": 25},
        "VisualTransectPoints": [[46.5010, 6.5010], [46.5010, 6.5030], [46.5015, 6.5030],
                                 [46.5015, 6.5010]],
        "Items": SURVEY_ITEMS,
    },
}


def _plan(*middle: dict) -> dict:
    items = [_simple(1, 22, 3, [0, 0, 0, None, 46.5, 6.5, 30]), *middle]
    items.append(_simple(len(items) + (len(SURVEY_ITEMS) - 1) * sum(
        1 for m in middle if m.get("type") == "ComplexItem") + 1, 20, 2, [0] * 7))
    return {"fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
            "mission": {"version": 2, "firmwareType": 3, "vehicleType": 2, "cruiseSpeed": 15,
                        "hoverSpeed": 5, "plannedHomePosition": [46.5, 6.5, 400],
                        "items": items},
            "geoFence": {"version": 2, "circles": [], "polygons": []},
            "rallyPoints": {"version": 2, "points": []}}


def _write(tmp_path: Path, data: dict, name: str = "survey.plan") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(data, indent=4))
    return path


def test_a_survey_flies_the_items_qgc_uploads(tmp_path):
    loaded = read_mission(_write(tmp_path, _plan(SURVEY)))
    items = loaded.mission.items
    assert [item.command for item in items] == [22, 16, 206, 16, 16, 16, 206, 20]
    assert [round(item.lat_deg, 4) for item in items[1:6:2]] == [46.501, 46.501, 46.5015]
    assert items[2].param1 == 25.0 and items[6].param1 == 0.0
    (group,) = loaded.complex_items
    assert (group.kind, group.first, group.count) == ("survey", 1, 6)


def test_the_pattern_is_kept_in_json_and_in_the_plan_round_trip(tmp_path):
    loaded = read_mission(_write(tmp_path, _plan(SURVEY)))
    (shown,) = pattern_json(loaded.complex_items, seq_offset=1)
    assert (shown["first_seq"], shown["last_seq"], shown["count"]) == (2, 7, 6)
    assert shown["pattern"]["polygon"] == SURVEY["polygon"]
    assert "Items" not in shown["pattern"]["TransectStyleComplexItem"]
    out = tmp_path / "back.plan"
    save_mission(loaded.mission, out, complex_items=loaded.complex_items)
    written = json.loads(out.read_text())["mission"]["items"]
    assert [item["type"] for item in written] == ["SimpleItem", "ComplexItem", "SimpleItem"]
    survey = written[1]
    assert survey["polygon"] == SURVEY["polygon"] and survey["angle"] == 90
    assert [i["command"] for i in survey["TransectStyleComplexItem"]["Items"]] == [
        16, 206, 16, 16, 16, 206]
    again = read_mission(out)
    assert again.mission.items == loaded.mission.items
    assert [(c.kind, c.first, c.count) for c in again.complex_items] == [("survey", 1, 6)]


def test_a_waypoints_export_flattens_the_survey(tmp_path):
    loaded = read_mission(_write(tmp_path, _plan(SURVEY)))
    out = tmp_path / "flat.waypoints"
    save_mission(loaded.mission, out, complex_items=loaded.complex_items)
    assert_missions_equal(loaded.mission, load_mission(out), nan_as_zero=True, header=False)


def test_a_corridor_scan_is_flattened_too():
    corridor = copy.deepcopy(SURVEY)
    corridor.update(complexItemType="CorridorScan", CorridorWidth=50, EntryPoint=0,
                    polyline=[[46.501, 6.501], [46.501, 6.503]])
    for key in ("polygon", "angle", "entryLocation"):
        corridor.pop(key)
    complex_out: list = []
    mission = parse_plan(json.dumps(_plan(corridor)), complex_out=complex_out)
    assert len(mission.items) == 8 and complex_out[0].kind == "CorridorScan"


def test_a_jump_into_a_survey_targets_its_items():
    data = _plan(SURVEY)
    data["mission"]["items"].insert(2, _simple(20, 177, 2, [4, 1, 0, 0, 0, 0, 0]))
    mission = parse_plan(json.dumps(data))
    jump = mission.items[7]
    assert jump.command == 177 and jump.param1 == 3.0  # doJumpId 4 is the survey's 3rd item


def test_a_structure_scan_is_refused_in_one_line_naming_the_item():
    scan = {"type": "ComplexItem", "complexItemType": "StructureScan", "version": 3,
            "polygon": [[46.5, 6.5], [46.5, 6.501], [46.501, 6.501]], "Layers": 1}
    with pytest.raises(InputError) as info:
        parse_plan(json.dumps(_plan(scan)), path="scan.plan")
    assert info.value.field == "mission.items[1].complexItemType"
    assert "\n" not in str(info.value) and "structure scan" in str(info.value)


def test_a_complex_item_without_items_names_the_missing_list():
    broken = copy.deepcopy(SURVEY)
    del broken["TransectStyleComplexItem"]["Items"]
    with pytest.raises(InputError) as info:
        parse_plan(json.dumps(_plan(broken)), path="bad.plan")
    assert info.value.field == "mission.items[1].TransectStyleComplexItem.Items"


def test_a_bad_item_inside_a_survey_names_its_json_path():
    broken = copy.deepcopy(SURVEY)
    broken["TransectStyleComplexItem"]["Items"][2]["params"][4] = 95.0
    with pytest.raises(InputError) as info:
        parse_plan(json.dumps(_plan(broken)), path="bad.plan")
    assert info.value.field == "mission.items[1].TransectStyleComplexItem.Items[2].params[4]"


def test_simple_items_of_qgc_formats_v1_and_v2_read_as_v3():
    v3 = _simple(1, 16, 3, [1.5, 2, 0, None, 46.501, 6.502, 50])
    v2 = {k: v for k, v in v3.items() if k != "params"}
    v2.update(params=[1.5, 2, 0, None], coordinate=[46.501, 6.502, 50])
    v1 = {k: v for k, v in v2.items() if k != "params"}
    v1.update(type="missionItem", param1=1.5, param2=2, param3=0, param4=0)
    read = [parse_plan(json.dumps(_plan(item))).items[1] for item in (v3, v2, v1)]
    assert read[0] == read[1]
    assert read[2].params == (1.5, 2.0, 0.0, 0.0) and read[2].x == read[0].x
    bad = dict(v2, coordinate=[46.5, 6.5])
    with pytest.raises(InputError) as info:
        parse_plan(json.dumps(_plan(bad)), path="old.plan")
    assert info.value.field == "mission.items[1].coordinate"


def test_qgc_files_in_the_corpus_load_with_their_old_item_formats():
    section = load_mission(CORPUS / "qgc_SectionTest.plan")  # V2 items in a .plan
    assert [item.command for item in section.items] == [22, 16, 16, 205, 16]
    assert section.firmware.name == "PX4"
    old = load_mission(CORPUS / "qgc_OldFileFormat.mission")  # a .mission file, no fileType
    assert [item.command for item in old.items] == [22, 18, 18, 16, 16, 21]
    assert old.home is not None and round(old.home.lat_deg, 6) == 47.660138


def test_a_plan_without_complex_items_writes_simple_items_only():
    mission = parse_plan(json.dumps(_plan()))
    assert all(item["type"] == "SimpleItem"
               for item in plan_to_dict(mission)["mission"]["items"])
