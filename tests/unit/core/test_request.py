"""Mission requests in TOML: defaults, overrides, and one-line errors naming the key."""

from pathlib import Path

import pytest

from gcs_planner.errors import InputError
from gcs_planner.mission import AltitudeFrame, Finish, Firmware
from gcs_planner.planning.options import Optimizer
from gcs_planner.request import load_request, parse_request

ROUTE = """
[route]
start = { lat = 46.05, lon = -29.95 }
goal = { lat = 46.10, lon = -29.90, alt_m = 120, alt_ref = "amsl" }
"""


def write(tmp_path, text, name="req.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_every_key_is_optional_with_documented_defaults(tmp_path):
    request = load_request(write(tmp_path, ROUTE))
    assert request.name == "req" and request.dem is None and request.paper is None
    assert request.goal.alt_m == 120.0 and request.goal.alt_ref == "amsl"
    assert request.start.alt_m == 50.0 and request.start.alt_ref == "agl"
    assert request.clearance_m == 30.0
    assert request.planner.algorithm is Optimizer.CGSA and request.planner.seed == 0
    assert request.mission.frame is AltitudeFrame.AMSL
    assert request.mission.firmware is Firmware.ARDUPILOT


def test_paths_are_relative_to_the_request_file(tmp_path):
    text = ROUTE + '[terrain]\ndem = "tiles"\n[output]\nplan = "out/x.plan"\n'
    request = load_request(write(tmp_path, text))
    assert request.dem == tmp_path / "tiles" and request.outputs.plan == tmp_path / "out/x.plan"


def test_cli_overrides_win_over_the_file(tmp_path):
    text = ROUTE + "[planner]\nseed = 4\niterations = 100\n"
    request = load_request(write(tmp_path, text), {"planner.seed": 9, "mission.finish": "rtl",
                                                   "planner.agents": None})
    assert request.planner.seed == 9 and request.planner.iterations == 100
    assert request.mission.finish is Finish.RTL and request.planner.agents == 50


def test_paper_map_needs_no_route_and_has_its_own_defaults():
    request = parse_request({"terrain": {"paper": "complex"}})
    assert request.start is None and request.clearance_m == 5.0


@pytest.mark.parametrize("text, field", [
    (ROUTE + "[planner]\nsed = 3\n", "planner.sed"),
    (ROUTE + "[weather]\nwind = 3\n", "weather"),
    (ROUTE + "[planner]\nagents = 'many'\n", "planner.agents"),
    (ROUTE + "[planner]\nagents = 1\n", "planner.agents"),
    (ROUTE + "[mission]\nfinish = 'crash'\n", "mission.finish"),
    (ROUTE + "[mission]\nfirmware = 'px4'\nframe = 'terrain'\n", "mission.frame"),
    ("[route]\nstart = { lat = 46.0 }\ngoal = { lat = 46.1, lon = -29.9 }\n", "route.start"),
    ("[route]\nstart = { lat = 46.0, lon = -29.9, height = 3 }\n", "route.start.height"),
    ("[route]\nstart = { lat = 46.0, lon = -29.9 }\n", "route"),
    (ROUTE + "[terrain]\ndem = 'a.hgt'\npaper = 'simple'\n", "terrain"),
    ("[terrain]\npaper = 'simple'\n[route]\nstart = { lat = 1, lon = 2 }\n", "route.start"),
    (ROUTE + "[constraints]\nclearance_m = nan\n", "constraints.clearance_m"),
    (ROUTE + "[terrain]\nvertical_error_m = -1\n", "terrain.vertical_error_m"),
    (ROUTE + "[terrain]\nvertical_error_m = 1e6\n", "terrain.vertical_error_m"),
    (ROUTE + "[terrain]\nvertical_error_m = 'srtm'\n", "terrain.vertical_error_m"),
])
def test_bad_requests_name_the_file_and_the_key(tmp_path, text, field):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_request(path)
    assert info.value.field == field and info.value.path == str(path)
    assert len(str(info.value).splitlines()) == 1


def test_invalid_toml_and_missing_file_are_bad_input(tmp_path):
    with pytest.raises(InputError, match="line 1"):
        load_request(write(tmp_path, "[route\n"))
    with pytest.raises(InputError, match="cannot read"):
        load_request(Path(tmp_path / "absent.toml"))


def test_dem_vertical_error_adds_to_the_required_clearance(tmp_path):
    request = load_request(write(tmp_path, ROUTE + "[terrain]\nvertical_error_m = 16\n"
                                 "[constraints]\nclearance_m = 30\n"))
    assert request.vertical_error_m == 16.0 and request.required_clearance_m == 46.0
    assert load_request(write(tmp_path, ROUTE)).required_clearance_m == 30.0


@pytest.mark.parametrize("nested", ["[" * 100_000 + "]" * 100_000,
                                    "{ b = " * 100_000 + "1" + " }" * 100_000])
def test_deeply_nested_toml_is_bad_input_naming_the_file(tmp_path, nested):
    path = write(tmp_path, ROUTE + "[planner]\n" + "a = " + nested + "\n")
    with pytest.raises(InputError) as info:
        load_request(path)
    assert str(info.value) == f"{path}: not valid TOML: nested too deeply"


@pytest.mark.parametrize("text, field, message", [
    (ROUTE + "[mission]\ntakeoff_alt_m = 1e39\n", "mission.takeoff_alt_m",
     "takeoff_alt_m 1e+39 does not fit the wire's float32"),
    (ROUTE + "[mission]\nspeed_m_s = 1e300\n", "mission.speed_m_s",
     "speed_m_s 1e+300 does not fit the wire's float32"),
    (ROUTE + "[mission]\nacceptance_radius_m = 4e38\n", "mission.acceptance_radius_m",
     "acceptance_radius_m 4e+38 does not fit"),
    ("[route]\nstart = { lat = 46.05, lon = -29.95, alt_m = -1e39 }\n"
     "goal = { lat = 46.10, lon = -29.90 }\n", "route.start.alt_m", "alt_m -1e+39 does not fit"),
])
def test_mission_numbers_the_wire_cannot_carry_are_refused_at_the_door(tmp_path, text, field,
                                                                        message):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_request(path)
    assert info.value.field == field and message in str(info.value)
    assert str(info.value).startswith(f"{path}: field '{field}': ")
