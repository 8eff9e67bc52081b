""".plan (QGroundControl JSON): exact round trips, QGC schema keys, bad input by JSON path."""

from __future__ import annotations

import contextlib
import json
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mission_samples import assert_missions_equal, sample_mission
from shared_data import MAVLINK_EXAMPLES as EXAMPLES
from test_mission_waypoints import _mission_strategy

from gcs_planner.errors import InputError
from gcs_planner.mission import Finish, Firmware
from gcs_planner.mission.plan import (
    format_plan,
    load_plan,
    parse_plan,
    plan_to_dict,
    save_plan,
)
from gcs_planner.mission.waypoints import format_waypoints, load_waypoints, parse_waypoints


@pytest.mark.parametrize("firmware", list(Firmware))
@pytest.mark.parametrize("finish", list(Finish))
def test_mission_file_mission_is_exact(tmp_path, firmware, finish):
    mission = sample_mission(firmware, finish)
    path = tmp_path / "m.plan"
    save_plan(mission, path)
    back = load_plan(path)
    assert_missions_equal(mission, back)  # NaN survives as null


def test_plan_has_the_keys_qgc_requires():
    data = plan_to_dict(sample_mission(Firmware.PX4))
    assert (data["fileType"], data["version"]) == ("Plan", 1)
    m = data["mission"]
    assert (m["version"], m["firmwareType"], m["vehicleType"]) == (2, 12, 2)
    assert m["cruiseSpeed"] == 8.5 and m["hoverSpeed"] == 8.5
    assert m["plannedHomePosition"] == [46.518, 6.566, 412.0]
    wp = m["items"][2]
    assert wp["type"] == "SimpleItem" and wp["params"][3] is None
    assert (wp["AltitudeMode"], wp["Altitude"], wp["AMSLAltAboveTerrain"]) == (2, 450.0, None)
    assert "AltitudeMode" not in m["items"][1]  # DO_CHANGE_SPEED has no altitude
    text = format_plan(sample_mission())
    assert "NaN" not in text and json.loads(text)


def test_waypoints_to_plan_to_waypoints_is_exact(tmp_path):
    path = EXAMPLES / "example.waypoints"
    if not path.exists():
        pytest.skip(f"shared example missing: {path}")
    first = load_waypoints(path)
    again = parse_waypoints(format_waypoints(parse_plan(format_plan(first))))
    assert_missions_equal(first, again)
    assert format_waypoints(again) == format_waypoints(first)


def test_example_plan_matches_example_waypoints_except_nan_yaw():
    plan, wps = EXAMPLES / "example.plan", EXAMPLES / "example.waypoints"
    if not plan.exists() or not wps.exists():
        pytest.skip(f"shared examples missing in {EXAMPLES}")
    a, b = load_plan(plan), load_waypoints(wps)
    assert_missions_equal(a, b, nan_as_zero=True, header=False)
    assert math.isnan(a.items[0].param4) and a.cruise_speed_m_s == 15


def _plan(**mission_changes: object) -> dict:
    data = plan_to_dict(sample_mission())
    data["mission"].update(mission_changes)
    return data


def _bad(data: dict) -> InputError:
    with pytest.raises(InputError) as info:
        parse_plan(json.dumps(data), path="bad.plan")
    assert "\n" not in str(info.value) and str(info.value).startswith("bad.plan: field '")
    return info.value


def test_missing_planned_home_position_names_the_json_path():
    data = _plan()
    del data["mission"]["plannedHomePosition"]
    err = _bad(data)
    assert err.field == "mission.plannedHomePosition" and "missing" in str(err)


def test_bad_fields_name_their_json_path():
    data = _plan()
    data["mission"]["items"][3]["params"][4] = 95.0
    assert _bad(data).field == "mission.items[3].params[4]"
    data = _plan()
    data["mission"]["items"][2]["command"] = "16"
    assert _bad(data).field == "mission.items[2].command"
    data = _plan()
    data["mission"]["items"][2]["frame"] = 7
    assert _bad(data).field == "mission.items[2].frame"
    assert _bad({**_plan(), "fileType": "Mission"}).field == "fileType"
    assert _bad(_plan(firmwareType=4)).field == "mission.firmwareType"
    data = _plan()
    data["mission"]["items"][1] = {"type": "ComplexItem", "complexItemType": "survey"}
    assert "has no TransectStyleComplexItem.Items" in str(_bad(data))


def test_nan_tokens_and_broken_json_are_input_errors():
    with pytest.raises(InputError, match="NaN is not JSON"):
        parse_plan('{"fileType": NaN}', path="x.plan")
    with pytest.raises(InputError, match="x.plan:2: not valid JSON"):
        parse_plan('{\n"fileType": }', path="x.plan")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mission=_mission_strategy(nan=True))
def test_random_missions_round_trip(mission):
    assert_missions_equal(mission, parse_plan(format_plan(mission)))


_VALID = format_plan(sample_mission())


@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_random_corruptions_raise_only_input_error(data):
    text = _VALID
    for _ in range(data.draw(st.integers(1, 3))):
        pos = data.draw(st.integers(0, len(text)))
        junk = data.draw(st.text(st.sampled_from('0123456789.-e{}[]",: ntruefalsl'),
                                 min_size=1, max_size=4))
        cut = data.draw(st.integers(0, 4))
        text = text[:pos] + junk + text[pos + cut:]
    try:
        parse_plan(text)
    except InputError as err:
        assert "\n" not in str(err)


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_random_structural_edits_raise_only_input_error(data):
    doc = plan_to_dict(sample_mission())
    items = doc["mission"]["items"]
    i = data.draw(st.integers(0, len(items) - 1))
    key = data.draw(st.sampled_from(sorted(items[i])))
    value = data.draw(st.one_of(st.none(), st.booleans(), st.integers(-2**40, 2**40),
                                st.floats(), st.text(max_size=3), st.just([]), st.just({})))
    items[i][key] = value
    if data.draw(st.booleans()):
        doc["mission"]["plannedHomePosition"][data.draw(st.integers(0, 2))] = value
    with contextlib.suppress(InputError):
        parse_plan(json.dumps(doc))


@pytest.mark.parametrize(("where", "value", "field", "text"), [
    ((3, 0), 1e39, "mission.items[3].params[0]", "param1 1e+39 does not fit the wire's float32"),
    ((3, 3), -1e300, "mission.items[3].params[3]", "param4 -1e+300 does not fit"),
    ((3, 6), 1e39, "mission.items[3].params[6]", "z 1e+39 does not fit the wire's float32"),
    ((3, 4), 1e300, "mission.items[3].params[4]", "latitude 1e+300 outside [-90, 90]"),
    ((3, 5), 180.5, "mission.items[3].params[5]", "longitude 180.5 outside [-180, 180]"),
    ((1, 4), 3e9, "mission.items[1].params[4]", "x 3e+09 outside int32"),
    ((1, 5), -1e300, "mission.items[1].params[5]", "y -1e+300 outside int32"),
    ((1, 4), 10**400, "mission.items[1].params[4]", "number too large (401 digits)"),
    ((3, 1), 10**400, "mission.items[3].params[1]", "number too large (401 digits)"),
])
def test_numbers_the_wire_cannot_carry_name_their_json_path(where, value, field, text):
    data = _plan()
    index, param = where
    data["mission"]["items"][index]["params"][param] = value
    err = _bad(data)
    assert err.field == field and text in str(err)


def test_command_and_frame_outside_their_wire_types_are_refused():
    data = _plan()
    data["mission"]["items"][3]["command"] = 65536
    assert "command 65536 outside [0, 65535]" in str(_bad(data))
    data = _plan()
    data["mission"]["items"][3]["frame"] = 256
    assert _bad(data).field == "mission.items[3].frame"


@pytest.mark.parametrize(("k", "value", "text"), [
    (0, 91.0, "latitude 91.0 outside [-90, 90]"),
    (1, -1e300, "longitude -1e+300 outside [-180, 180]"),
    (2, 1e39, "altitude 1e+39 does not fit the wire's float32"),
])
def test_a_home_the_wire_cannot_carry_names_the_element(k, value, text):
    data = _plan()
    data["mission"]["plannedHomePosition"][k] = value
    err = _bad(data)
    assert err.field == f"mission.plannedHomePosition[{k}]" and text in str(err)


def test_a_short_planned_home_position_says_what_is_expected():
    err = _bad(_plan(plannedHomePosition=[46.5, 6.5]))
    assert str(err) == ("bad.plan: field 'mission.plannedHomePosition': expected 3 values "
                        "(latitude, longitude, altitude AMSL), got 2")


def test_geojson_and_deep_nesting_are_refused_in_one_line():
    from gcs_planner.mission.geojson import format_geojson

    with pytest.raises(InputError) as info:
        parse_plan(format_geojson(sample_mission()), path="m.json")
    assert str(info.value) == "m.json: GeoJSON is export-only: convert from .waypoints or .plan"
    with pytest.raises(InputError) as info:
        parse_plan("[" * 100_000 + "]" * 100_000, path="deep.plan")
    assert str(info.value) == "deep.plan: not valid JSON: nested too deeply"
